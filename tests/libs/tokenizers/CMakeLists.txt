# libs/tokenizers: GPT-2 byte-level BPE against the reference cases (scripts/gpt2_bpe_reference.py).
mic_test(test_gpt2_tokenizer test_gpt2_bpe.cpp LIBS mic::tokenizers)
