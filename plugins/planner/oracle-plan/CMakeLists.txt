mic_plugin(oracle_plan.cpp LIBS mic::reverie)
