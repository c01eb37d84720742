mic_test(test_common_io test_common_io.cpp LIBS mic::base)
