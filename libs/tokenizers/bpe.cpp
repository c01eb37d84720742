#include "mic/tokenizers/bpe.hpp"

#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "mic/base/io.hpp"

namespace mic_support {
namespace {

// One code point with its byte span in the text.
struct CodePoint {
  std::uint32_t cp;
  std::size_t begin, end;
  bool valid;
};

std::vector<CodePoint> decode_utf8(const std::string& s) {
  std::vector<CodePoint> out;
  out.reserve(s.size());
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    int len = b < 0x80 ? 1 : (b >> 5) == 6 ? 2 : (b >> 4) == 14 ? 3 : (b >> 3) == 30 ? 4 : 0;
    std::uint32_t cp = len == 1 ? b : len == 2 ? (b & 0x1f) : len == 3 ? (b & 0x0f) : (b & 0x07);
    bool ok = len > 0 && i + len <= s.size();
    for (int k = 1; ok && k < len; ++k) {
      const auto c = static_cast<unsigned char>(s[i + k]);
      ok = (c >> 6) == 2;
      cp = (cp << 6) | (c & 0x3f);
    }
    // Overlong forms, surrogates and values past U+10FFFF are not UTF-8 either.
    static const std::uint32_t kMin[5] = {0, 0, 0x80, 0x800, 0x10000};
    ok = ok && cp >= kMin[len] && (cp < 0xd800 || cp > 0xdfff) && cp <= 0x10ffff;
    if (!ok) {  // a stray byte: one unit of its own
      out.push_back({b, i, i + 1, false});
      ++i;
      continue;
    }
    out.push_back({cp, i, i + len, true});
    i += len;
  }
  return out;
}

bool is_space(std::uint32_t c) {
  return (c >= 0x09 && c <= 0x0d) || c == 0x20 || (c >= 0x1c && c <= 0x1f) || c == 0x85 || c == 0xa0 ||
         c == 0x1680 || (c >= 0x2000 && c <= 0x200a) || c == 0x2028 || c == 0x2029 || c == 0x202f ||
         c == 0x205f || c == 0x3000;
}

bool is_number(std::uint32_t c) {
  if (c < 0x80) return c >= '0' && c <= '9';
  return c == 0xb2 || c == 0xb3 || c == 0xb9 || (c >= 0xbc && c <= 0xbe) ||  // ² ³ ¹ ¼ ½ ¾
         (c >= 0x660 && c <= 0x669) || (c >= 0x6f0 && c <= 0x6f9) ||           // Arabic-Indic
         (c >= 0x966 && c <= 0x96f) ||                                          // Devanagari
         (c >= 0x2070 && c <= 0x2079 && c != 0x2071 && c != 0x2072 && c != 0x2073) ||
         (c >= 0x2080 && c <= 0x2089) || (c >= 0x2150 && c <= 0x2189) ||        // sub/superscripts, fractions, roman
         (c >= 0x2460 && c <= 0x249b) || (c >= 0x2776 && c <= 0x2793) ||        // circled numbers
         (c >= 0x3007 && c <= 0x3007) || (c >= 0x3021 && c <= 0x3029) || (c >= 0xff10 && c <= 0xff19);
}

bool is_letter(std::uint32_t c) {
  if (c < 0x80) return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
  if (c < 0x100) return c == 0xaa || c == 0xb5 || c == 0xba || (c >= 0xc0 && c != 0xd7 && c != 0xf7);
  if (is_space(c) || is_number(c)) return false;
  // Not letters: combining marks, punctuation and symbol blocks, emoji,
  // private use, variation selectors, specials.
  const std::pair<std::uint32_t, std::uint32_t> not_letters[] = {
      {0x02c2, 0x02c5}, {0x02d2, 0x02df}, {0x0300, 0x036f}, {0x0483, 0x0489}, {0x055a, 0x055f},
      {0x0589, 0x058a}, {0x0591, 0x05c7}, {0x060c, 0x060d}, {0x061b, 0x061f}, {0x064b, 0x065f},
      {0x066a, 0x066d}, {0x06d4, 0x06d4}, {0x0964, 0x0965}, {0x0e3f, 0x0e3f}, {0x2010, 0x2027},
      {0x2030, 0x205e}, {0x2060, 0x206f}, {0x207a, 0x207e}, {0x208a, 0x208e}, {0x20a0, 0x20ff},
      {0x2100, 0x2101}, {0x2103, 0x2106}, {0x2108, 0x2109}, {0x2116, 0x2118}, {0x211e, 0x2123},
      {0x2125, 0x2125}, {0x2127, 0x2127}, {0x2129, 0x2129}, {0x212e, 0x212e}, {0x2190, 0x245f},
      {0x249c, 0x24e9}, {0x2500, 0x2775}, {0x2794, 0x2bff}, {0x2e00, 0x2e7f}, {0x3001, 0x3006},
      {0x3008, 0x3020}, {0x3030, 0x3030}, {0x303d, 0x303f}, {0x3099, 0x309c}, {0x30a0, 0x30a0},
      {0x30fb, 0x30fb}, {0xd800, 0xf8ff}, {0xfe00, 0xfe6f}, {0xfeff, 0xfeff}, {0xff01, 0xff0f},
      {0xff1a, 0xff20}, {0xff3b, 0xff40}, {0xff5b, 0xff65}, {0xffe0, 0xffff}, {0x1d100, 0x1d1ff},
      {0x1f000, 0x1faff}, {0xe0000, 0x10ffff}};
  for (const auto& [lo, hi] : not_letters) {
    if (c >= lo && c <= hi) return false;
  }
  return true;
}

enum class Cls { Letter, Number, Space, Other };

Cls classify(const CodePoint& p) {
  if (!p.valid) return Cls::Other;
  if (is_space(p.cp)) return Cls::Space;
  if (is_letter(p.cp)) return Cls::Letter;
  if (is_number(p.cp)) return Cls::Number;
  return Cls::Other;
}

// GPT-2's byte <-> unicode table: printable bytes stand for themselves, the
// others for 256 + n, so that tokens are readable strings without spaces.
std::string utf8_of(std::uint32_t cp) {
  std::string s;
  if (cp < 0x80) {
    s += static_cast<char>(cp);
  } else if (cp < 0x800) {
    s += static_cast<char>(0xc0 | (cp >> 6));
    s += static_cast<char>(0x80 | (cp & 0x3f));
  } else {
    s += static_cast<char>(0xe0 | (cp >> 12));
    s += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    s += static_cast<char>(0x80 | (cp & 0x3f));
  }
  return s;
}

}  // namespace

std::vector<std::string> gpt2_pretokenize(const std::string& text) {
  const std::vector<CodePoint> cps = decode_utf8(text);
  std::vector<Cls> cls(cps.size());
  for (std::size_t i = 0; i < cps.size(); ++i) cls[i] = classify(cps[i]);
  const std::size_t n = cps.size();
  std::vector<std::string> pieces;
  auto run_of = [&](std::size_t from, Cls c) {
    std::size_t j = from;
    while (j < n && cls[j] == c) ++j;
    return j;
  };
  std::size_t i = 0;
  while (i < n) {
    std::size_t end = i;  // exclusive, in code points
    // 's|'t|'re|'ve|'m|'ll|'d
    if (cps[i].cp == '\'' && i + 1 < n) {
      const std::uint32_t a = cps[i + 1].cp;
      const std::uint32_t b = i + 2 < n ? cps[i + 2].cp : 0;
      if (a == 's' || a == 't' || a == 'm' || a == 'd') end = i + 2;
      else if ((a == 'r' && b == 'e') || (a == 'v' && b == 'e') || (a == 'l' && b == 'l')) end = i + 3;
    }
    // ' ?\p{L}+', ' ?\p{N}+', ' ?[^\s\p{L}\p{N}]+', in that order.
    for (Cls c : {Cls::Letter, Cls::Number, Cls::Other}) {
      if (end != i) break;
      if (cls[i] == c) end = run_of(i, c);
      else if (cps[i].cp == ' ' && i + 1 < n && cls[i + 1] == c) end = run_of(i + 1, c);
    }
    // '\s+(?!\S)' then '\s+': a run of white space leaves its last character
    // to the word that follows it.
    if (end == i) {
      const std::size_t j = run_of(i, Cls::Space);
      end = (j == n || j - i == 1) ? j : j - 1;
    }
    pieces.push_back(text.substr(cps[i].begin, cps[end - 1].end - cps[i].begin));
    i = end;
  }
  return pieces;
}

Gpt2Tokenizer::Gpt2Tokenizer(const std::string& encoder_json, const std::string& vocab_bpe) {
  int next = 0;
  std::uint32_t inverse[512] = {};  // unicode symbol -> byte
  for (int b = 0; b < 256; ++b) {
    const bool printable = (b >= '!' && b <= '~') || (b >= 0xa1 && b <= 0xac) || (b >= 0xae && b <= 0xff);
    const std::uint32_t cp = printable ? static_cast<std::uint32_t>(b) : 256u + static_cast<std::uint32_t>(next++);
    byte_symbol_[b] = utf8_of(cp);
    inverse[cp] = static_cast<std::uint32_t>(b);
  }

  const nlohmann::json vocab = mic::base::read_json(encoder_json);
  if (!vocab.is_object() || vocab.empty()) {
    throw std::runtime_error(encoder_json + ": expected an object {token: id}");
  }
  id_bytes_.resize(vocab.size());
  for (auto it = vocab.begin(); it != vocab.end(); ++it) {
    if (!it.value().is_number_integer() || it.value().get<long long>() < 0 ||
        it.value().get<long long>() >= static_cast<long long>(vocab.size())) {
      throw std::runtime_error(encoder_json + ": token " + nlohmann::json(it.key()).dump() +
                               ": expected an id in [0, " + std::to_string(vocab.size()) + ")");
    }
    const int id = it.value().get<int>();
    encoder_[it.key()] = id;
    std::string bytes;
    for (const CodePoint& p : decode_utf8(it.key())) {
      bytes += p.cp < 512 ? static_cast<char>(inverse[p.cp]) : '?';
    }
    id_bytes_[id] = it.key() == "<|endoftext|>" ? it.key() : bytes;
  }
  if (auto e = encoder_.find("<|endoftext|>"); e != encoder_.end()) eos_id_ = e->second;

  std::ifstream vb(vocab_bpe);
  if (!vb) throw std::runtime_error(vocab_bpe + ": cannot open the GPT-2 merges (vocab.bpe)");
  std::string line;
  int line_no = 0, rank = 0;
  while (std::getline(vb, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || (line_no == 1 && line.rfind("#version", 0) == 0)) continue;
    const auto sp = line.find(' ');
    if (sp == std::string::npos || sp == 0 || sp + 1 >= line.size() || line.find(' ', sp + 1) != std::string::npos) {
      throw std::runtime_error(vocab_bpe + ":" + std::to_string(line_no) + ": expected a merge 'A B', got '" +
                               line + "'");
    }
    merge_rank_.emplace(line, rank++);
  }
  if (merge_rank_.empty()) throw std::runtime_error(vocab_bpe + ": no merges");
}

std::vector<int> Gpt2Tokenizer::bpe(const std::string& piece) const {
  std::vector<std::string> symbols;
  for (unsigned char b : piece) symbols.push_back(byte_symbol_[b]);
  // Merge the best-ranked adjacent pair, everywhere it occurs, until none is
  // in the table (encoder.py's loop).
  while (symbols.size() > 1) {
    int best = std::numeric_limits<int>::max();
    std::string best_pair;
    for (std::size_t k = 0; k + 1 < symbols.size(); ++k) {
      auto it = merge_rank_.find(symbols[k] + ' ' + symbols[k + 1]);
      if (it != merge_rank_.end() && it->second < best) {
        best = it->second;
        best_pair = it->first;
      }
    }
    if (best_pair.empty()) break;
    const std::size_t sp = best_pair.find(' ');
    const std::string first = best_pair.substr(0, sp), second = best_pair.substr(sp + 1);
    std::vector<std::string> merged;
    for (std::size_t k = 0; k < symbols.size(); ++k) {
      if (k + 1 < symbols.size() && symbols[k] == first && symbols[k + 1] == second) {
        merged.push_back(first + second);
        ++k;
      } else {
        merged.push_back(symbols[k]);
      }
    }
    symbols.swap(merged);
  }
  std::vector<int> ids;
  for (const auto& s : symbols) {
    auto it = encoder_.find(s);
    if (it == encoder_.end()) throw std::runtime_error("GPT-2 tokenizer: symbol '" + s + "' is not in the vocabulary");
    ids.push_back(it->second);
  }
  return ids;
}

std::vector<int> Gpt2Tokenizer::encode(const std::string& text) const {
  std::vector<int> out;
  for (const std::string& piece : gpt2_pretokenize(text)) {
    {
      std::lock_guard<std::mutex> lock(cache_mutex_);
      auto it = cache_.find(piece);
      if (it != cache_.end()) {
        out.insert(out.end(), it->second.begin(), it->second.end());
        continue;
      }
    }
    std::vector<int> ids = bpe(piece);
    out.insert(out.end(), ids.begin(), ids.end());
    std::lock_guard<std::mutex> lock(cache_mutex_);
    if (cache_.size() > 200000) cache_.clear();  // bounded: long runs see unbounded text
    cache_.emplace(piece, std::move(ids));
  }
  return out;
}

const std::string& Gpt2Tokenizer::token_bytes(int id) const {
  if (id < 0 || id >= vocab_size()) {
    throw std::out_of_range("GPT-2 tokenizer: id " + std::to_string(id) + " is outside the vocabulary of " +
                            std::to_string(vocab_size()));
  }
  return id_bytes_[id];
}

std::string Gpt2Tokenizer::decode(const std::vector<int>& ids) const {
  std::string out;
  for (int id : ids) out += token_bytes(id);
  return out;
}

}  // namespace mic_support

namespace mic_support {
std::string valid_utf8(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const CodePoint& p : decode_utf8(text)) {
    if (p.valid) out.append(text, p.begin, p.end - p.begin);
    else out += "\xef\xbf\xbd";
  }
  return out;
}
}  // namespace mic_support
