mic_plugin(torchscript.cpp TORCH SOURCES learned_graph.cpp
           LIBS mic::base mic::navigation mic::reverie mic::text mic::tokenizers mic::learned_inputs)
