# libs/features: DUET's HDF5 view and object feature files, on files the tests write in DUET's layout.
mic_test(test_features test_duet_hdf5.cpp LIBS mic::features)
