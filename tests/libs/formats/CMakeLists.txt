# libs/formats: safetensors writing of any dtype (write_safetensors_bytes).
mic_test(test_safetensors_bytes test_safetensors_bytes.cpp LIBS mic::formats)
