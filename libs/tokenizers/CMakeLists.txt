# GPT-2's byte-level BPE and BERT's WordPiece.
mic_library(tokenizers DEPS mic_base mic_text nlohmann_json::nlohmann_json)
