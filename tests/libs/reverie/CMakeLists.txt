# libs/reverie (with formats and tokenizers): codebook, demonstration pools, GloVe, view features on the real data.
mic_test(test_reverie test_reverie.cpp LIBS mic::base mic::formats mic::tokenizers mic::reverie)
