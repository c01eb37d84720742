// GPT-2's byte-level BPE tokenizer (encoder.json + vocab.bpe), as in
// openai/gpt-2 encoder.py: every byte string round-trips exactly.
//
// The pre-tokenizer implements GPT-2's regex
//   's|'t|'re|'ve|'m|'ll|'d| ?\p{L}+| ?\p{N}+| ?[^\s\p{L}\p{N}]+|\s+(?!\S)|\s+
// by hand (std::regex has no \p{L}). Unicode categories are exact for ASCII
// and Latin-1; above that a code point is a letter unless it is white space,
// a digit of the common scripts, or in a punctuation / symbol / combining-
// mark / emoji block (see is_letter() in bpe.cpp). Text in letters of any
// script, digits and common punctuation tokenizes exactly as GPT-2 does;
// rare symbols outside those blocks may split differently (still lossless).
// Bytes that are not valid UTF-8 count as punctuation.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace mic_support {

// GPT-2's pre-tokenizer: the pieces concatenate back to `text`.
std::vector<std::string> gpt2_pretokenize(const std::string& text);

class Gpt2Tokenizer {
 public:
  // Reads encoder.json (token -> id) and vocab.bpe (merges, best first).
  // Throws std::runtime_error naming the file and line on bad input.
  Gpt2Tokenizer(const std::string& encoder_json, const std::string& vocab_bpe);

  std::vector<int> encode(const std::string& text) const;  // thread-safe
  // The bytes of the ids (a cut inside a UTF-8 sequence stays as is).
  std::string decode(const std::vector<int>& ids) const;
  const std::string& token_bytes(int id) const;
  int vocab_size() const { return static_cast<int>(id_bytes_.size()); }
  int eos_id() const { return eos_id_; }  // "<|endoftext|>", -1 when absent

 private:
  std::vector<int> bpe(const std::string& piece) const;

  std::unordered_map<std::string, int> encoder_;     // byte-to-unicode token text -> id
  std::unordered_map<std::string, int> merge_rank_;  // "a b" -> rank
  std::vector<std::string> id_bytes_;                // id -> raw bytes
  std::string byte_symbol_[256];                     // byte -> its unicode symbol (UTF-8)
  int eos_id_ = -1;
  mutable std::mutex cache_mutex_;
  mutable std::unordered_map<std::string, std::vector<int>> cache_;  // piece -> ids
};

}  // namespace mic_support

namespace mic_support {
// `text` with every invalid UTF-8 sequence replaced by U+FFFD, as Hugging
// Face's decode(errors="replace") does: model output can end inside a
// character, and JSON writers need valid UTF-8.
std::string valid_utf8(const std::string& text);
}  // namespace mic_support
