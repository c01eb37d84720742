mic_plugin(roasp_clip.cpp LIBS mic::base mic::reverie)
