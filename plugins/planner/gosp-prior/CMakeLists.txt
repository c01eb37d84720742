mic_plugin(gosp_prior.cpp LIBS mic::base mic::reverie mic::text)
