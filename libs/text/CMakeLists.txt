# Text: object-name normalisation, words, UTF-8, the LM-prompting helpers.
mic_library(text DEPS mic_interfaces)
