mic_test(test_world_unit test_world_unit.cpp LIBS mic_world)
