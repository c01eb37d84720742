#include "mic/tokenizers/wordpiece.hpp"

#include <sstream>

#include "mic/base/io.hpp"
#include "mic/text/utf8.hpp"

namespace mic_support {

using mic::base::InputError;
using mic::base::read_text;

namespace {

bool is_whitespace(char32_t c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == 0xA0 || c == 0x3000 || (c >= 0x2000 && c <= 0x200A);
}
bool is_control(char32_t c) { return (c < 0x20 || (c >= 0x7F && c < 0xA0)) && !is_whitespace(c); }
bool is_punctuation(char32_t c) {
  // BERT treats all non-letter/number ASCII as punctuation, plus Unicode P*.
  if ((c >= 33 && c <= 47) || (c >= 58 && c <= 64) || (c >= 91 && c <= 96) || (c >= 123 && c <= 126)) return true;
  return (c >= 0x2010 && c <= 0x2027) || (c >= 0x2030 && c <= 0x205E) || (c >= 0x3001 && c <= 0x3003) ||
         c == 0xA1 || c == 0xA7 || c == 0xAB || c == 0xB6 || c == 0xB7 || c == 0xBB || c == 0xBF;
}
bool is_cjk(char32_t c) {
  return (c >= 0x4E00 && c <= 0x9FFF) || (c >= 0x3400 && c <= 0x4DBF) || (c >= 0x20000 && c <= 0x2A6DF) ||
         (c >= 0xF900 && c <= 0xFAFF) || (c >= 0x2F800 && c <= 0x2FA1F);
}

// Lower case and accent stripping (BERT: lower(), NFD, drop marks) for ASCII,
// Latin-1 and Latin Extended-A; the table was generated with Python's
// unicodedata: NFD(chr(c).lower())[0] for c in U+00C0..U+017F.
char32_t fold(char32_t c) {
  if (c >= 'A' && c <= 'Z') return c + 32;
  static const char16_t latin[] = {
      0x061, 0x061, 0x061, 0x061, 0x061, 0x061, 0x0E6, 0x063, 0x065, 0x065, 0x065, 0x065, 0x069, 0x069, 0x069, 0x069,
      0x0F0, 0x06E, 0x06F, 0x06F, 0x06F, 0x06F, 0x06F, 0x0D7, 0x0F8, 0x075, 0x075, 0x075, 0x075, 0x079, 0x0FE, 0x0DF,
      0x061, 0x061, 0x061, 0x061, 0x061, 0x061, 0x0E6, 0x063, 0x065, 0x065, 0x065, 0x065, 0x069, 0x069, 0x069, 0x069,
      0x0F0, 0x06E, 0x06F, 0x06F, 0x06F, 0x06F, 0x06F, 0x0F7, 0x0F8, 0x075, 0x075, 0x075, 0x075, 0x079, 0x0FE, 0x079,
      0x061, 0x061, 0x061, 0x061, 0x061, 0x061, 0x063, 0x063, 0x063, 0x063, 0x063, 0x063, 0x063, 0x063, 0x064, 0x064,
      0x111, 0x111, 0x065, 0x065, 0x065, 0x065, 0x065, 0x065, 0x065, 0x065, 0x065, 0x065, 0x067, 0x067, 0x067, 0x067,
      0x067, 0x067, 0x067, 0x067, 0x068, 0x068, 0x127, 0x127, 0x069, 0x069, 0x069, 0x069, 0x069, 0x069, 0x069, 0x069,
      0x069, 0x131, 0x133, 0x133, 0x06A, 0x06A, 0x06B, 0x06B, 0x138, 0x06C, 0x06C, 0x06C, 0x06C, 0x06C, 0x06C, 0x140,
      0x140, 0x142, 0x142, 0x06E, 0x06E, 0x06E, 0x06E, 0x06E, 0x06E, 0x149, 0x14B, 0x14B, 0x06F, 0x06F, 0x06F, 0x06F,
      0x06F, 0x06F, 0x153, 0x153, 0x072, 0x072, 0x072, 0x072, 0x072, 0x072, 0x073, 0x073, 0x073, 0x073, 0x073, 0x073,
      0x073, 0x073, 0x074, 0x074, 0x074, 0x074, 0x167, 0x167, 0x075, 0x075, 0x075, 0x075, 0x075, 0x075, 0x075, 0x075,
      0x075, 0x075, 0x075, 0x075, 0x077, 0x077, 0x079, 0x079, 0x079, 0x07A, 0x07A, 0x07A, 0x07A, 0x07A, 0x07A, 0x17F,
  };
  if (c >= 0xC0 && c < 0x180) return latin[c - 0xC0];
  return c;
}

}  // namespace

WordPieceTokenizer WordPieceTokenizer::load(const std::string& vocab_file, bool lower_case) {
  std::istringstream in(read_text(vocab_file));
  WordPieceTokenizer t;
  t.lower_case_ = lower_case;
  std::string line;
  std::int64_t id = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    t.ids_.emplace(line, id++);  // the first occurrence of a repeated line wins, as in HF
  }
  auto special = [&](const char* name) {
    auto it = t.ids_.find(name);
    if (it == t.ids_.end()) throw InputError(vocab_file, name, "missing: a BERT vocab.txt needs [CLS] [SEP] [PAD] [UNK]");
    return it->second;
  };
  t.cls_ = special("[CLS]");
  t.sep_ = special("[SEP]");
  t.pad_ = special("[PAD]");
  t.unk_ = special("[UNK]");
  return t;
}

std::vector<std::string> WordPieceTokenizer::basic_tokens(const std::string& text) const {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] {
    if (!cur.empty()) out.push_back(std::move(cur));
    cur.clear();
  };
  for (char32_t c : decode_utf8(text)) {
    if (c == 0 || c == 0xFFFD || is_control(c)) continue;
    if (lower_case_) c = fold(c);
    if (c >= 0x300 && c <= 0x36F && lower_case_) continue;  // combining accents (NFD input)
    if (is_whitespace(c)) {
      flush();
    } else if (is_punctuation(c) || is_cjk(c)) {
      flush();
      append_utf8(cur, c);
      flush();
    } else {
      append_utf8(cur, c);
    }
  }
  flush();
  return out;
}

void WordPieceTokenizer::word_pieces(const std::string& word, std::vector<std::string>& out) const {
  const std::vector<char32_t> chars = decode_utf8(word);
  if (chars.size() > 100) {  // BERT's max_input_chars_per_word
    out.push_back("[UNK]");
    return;
  }
  // Byte offsets of each code point, so pieces never split a character.
  std::vector<std::size_t> at;
  std::size_t pos = 0;
  for (char32_t c : chars) {
    at.push_back(pos);
    std::string tmp;
    append_utf8(tmp, c);
    pos += tmp.size();
  }
  at.push_back(pos);
  std::vector<std::string> pieces;
  std::size_t start = 0;
  while (start < chars.size()) {
    std::size_t end = chars.size();
    std::string found;
    while (end > start) {
      std::string piece = word.substr(at[start], at[end] - at[start]);
      if (start > 0) piece = "##" + piece;
      if (ids_.count(piece)) {
        found = std::move(piece);
        break;
      }
      --end;
    }
    if (found.empty()) {
      out.push_back("[UNK]");
      return;
    }
    pieces.push_back(std::move(found));
    start = end;
  }
  out.insert(out.end(), pieces.begin(), pieces.end());
}

std::vector<std::string> WordPieceTokenizer::tokenize(const std::string& text) const {
  std::vector<std::string> out;
  for (const auto& word : basic_tokens(text)) word_pieces(word, out);
  return out;
}

std::vector<std::int64_t> WordPieceTokenizer::encode(const std::string& text, std::size_t max_length) const {
  if (max_length < 2) max_length = 2;
  std::vector<std::int64_t> ids{cls_};
  for (const auto& piece : tokenize(text)) {
    if (ids.size() + 1 >= max_length) break;
    ids.push_back(id(piece));
  }
  ids.push_back(sep_);
  return ids;
}

std::int64_t WordPieceTokenizer::id(const std::string& token) const {
  auto it = ids_.find(token);
  return it == ids_.end() ? unk_ : it->second;
}

}  // namespace mic_support
