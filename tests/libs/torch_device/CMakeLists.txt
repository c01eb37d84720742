mic_test(test_torch_device test_device.cpp LIBS mic::torch_device)
