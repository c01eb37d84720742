# libs/base: file errors, JSON reading, atomic writes, hashing, shortest paths, spreading, metrics JSON.
mic_test(test_base test_base.cpp LIBS mic::base)
