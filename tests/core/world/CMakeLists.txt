mic_test(test_world_unit test_world_unit.cpp LIBS mic_world)
mic_test(test_world_real test_world_real.cpp LIBS mic_world)
mic_test(test_world_cli test_world_cli.cpp LIBS PkgConfig::HDF5)
add_dependencies(test_world_cli mic)
