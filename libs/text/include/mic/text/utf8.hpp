// UTF-8 code points, for the tokenizers and literal readers.
#pragma once

#include <string>
#include <vector>

namespace mic_support {

// Appends the UTF-8 encoding of code point `cp`.
void append_utf8(std::string& out, char32_t cp);

// Code points of `s`; an invalid byte becomes U+FFFD.
std::vector<char32_t> decode_utf8(const std::string& s);

}  // namespace mic_support
