mic_plugin(learned.cpp TORCH SOURCES features.cpp decider.cpp batch.cpp model.cpp dataset.cpp agent.cpp trainer.cpp
           LIBS mic::base mic::features mic::formats mic::navigation mic::reverie mic::text)
