mic_plugin(roasp_clip_labels.cpp LIBS mic::reverie)
