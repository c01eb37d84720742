// BERT's tokenizer, as Sentence-BERT models use it: the basic tokenizer
// (clean control characters, split on white space and punctuation, CJK
// characters apart, lower case and strip common Latin accents when the model
// is uncased) then greedy longest-match-first WordPiece over the model's
// vocab.txt ("##" continuation pieces, [UNK] for a word it cannot cover).
// Accent stripping covers Latin-1 and Latin Extended-A (and already
// decomposed NFD marks), not all of Unicode: there is no ICU here, and
// English instructions never need more.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace mic_support {

class WordPieceTokenizer {
 public:
  // vocab.txt: one token a line, the line number (from 0) is its id. It must
  // hold [CLS], [SEP], [PAD] and [UNK]; InputError otherwise.
  static WordPieceTokenizer load(const std::string& vocab_file, bool lower_case = true);

  // Word pieces of `text`, without special tokens.
  std::vector<std::string> tokenize(const std::string& text) const;
  // [CLS] pieces [SEP] as ids, truncated to max_length (>= 2) keeping [SEP].
  std::vector<std::int64_t> encode(const std::string& text, std::size_t max_length) const;

  std::int64_t id(const std::string& token) const;  // [UNK]'s id if unknown
  std::int64_t pad_id() const { return pad_; }
  std::size_t vocab_size() const { return ids_.size(); }

 private:
  std::vector<std::string> basic_tokens(const std::string& text) const;
  void word_pieces(const std::string& word, std::vector<std::string>& out) const;

  std::unordered_map<std::string, std::int64_t> ids_;
  bool lower_case_ = true;
  std::int64_t cls_ = 0, sep_ = 0, pad_ = 0, unk_ = 0;
};

}  // namespace mic_support
