mic_plugin(learned.cpp TORCH SOURCES features.cpp model.cpp agent.cpp LIBS mic::base mic::formats mic::navigation mic::text)
