#include "mic/formats/pyliteral.hpp"

#include <cctype>
#include <cstdlib>

#include "mic/base/io.hpp"
#include "mic/text/utf8.hpp"

namespace mic_support {

using mic::base::InputError;

namespace {

class LiteralParser {
 public:
  LiteralParser(const std::string& text, const std::string& where) : s_(text), where_(where) {}

  nlohmann::json parse_all() {
    nlohmann::json v = value();
    skip_space();
    if (i_ != s_.size()) fail("unexpected text after the literal");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(where_, "", "Python literal: " + what + " at offset " + std::to_string(i_));
  }
  void skip_space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool eat(char c) {
    skip_space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }

  nlohmann::json value() {
    skip_space();
    if (i_ >= s_.size()) fail("unexpected end");
    const char c = s_[i_];
    if (c == '[') return sequence('[', ']');
    if (c == '(') return sequence('(', ')');
    if (c == '{') return dict();
    if (c == '\'' || c == '"') return string();
    if (c == '-' || c == '+' || std::isdigit(static_cast<unsigned char>(c))) return number();
    for (const char* word : {"True", "False", "None"}) {
      const std::string w(word);
      if (s_.compare(i_, w.size(), w) == 0) {
        i_ += w.size();
        if (w == "None") return nullptr;
        return w == "True";
      }
    }
    fail(std::string("unexpected character '") + c + "'");
  }

  nlohmann::json sequence(char open, char close) {
    eat(open);
    nlohmann::json out = nlohmann::json::array();
    while (!eat(close)) {
      out.push_back(value());
      if (!eat(',')) {
        if (!eat(close)) fail(std::string("expected ',' or '") + close + "'");
        break;
      }
    }
    return out;
  }

  nlohmann::json dict() {
    eat('{');
    nlohmann::json out = nlohmann::json::object();
    while (!eat('}')) {
      skip_space();
      nlohmann::json key = value();
      if (!key.is_string()) fail("dict keys must be strings");
      if (!eat(':')) fail("expected ':'");
      out[key.get<std::string>()] = value();
      if (!eat(',')) {
        if (!eat('}')) fail("expected ',' or '}'");
        break;
      }
    }
    return out;
  }

  std::string string() {
    const char quote = s_[i_++];
    std::string out;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      const char c = s_[i_++];
      if (c == quote) break;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) fail("unterminated escape");
      const char e = s_[i_++];
      switch (e) {
        case 'n': out += '\n'; break;
        case 't': out += '\t'; break;
        case 'r': out += '\r'; break;
        case '0': out += '\0'; break;
        case '\\': case '\'': case '"': out += e; break;
        case 'x': case 'u': case 'U': {
          const std::size_t len = e == 'x' ? 2 : e == 'u' ? 4 : 8;
          if (i_ + len > s_.size()) fail("short \\" + std::string(1, e) + " escape");
          const std::string hex = s_.substr(i_, len);
          char* end = nullptr;
          const unsigned long cp = std::strtoul(hex.c_str(), &end, 16);
          if (end != hex.c_str() + len) fail("bad \\" + std::string(1, e) + " escape");
          append_utf8(out, static_cast<char32_t>(cp));
          i_ += len;
          break;
        }
        default: out += '\\'; out += e;  // Python keeps unknown escapes as written
      }
    }
    skip_space();  // adjacent literals concatenate, as in Python
    if (i_ < s_.size() && (s_[i_] == '\'' || s_[i_] == '"')) out += string();
    return out;
  }

  nlohmann::json number() {
    const std::size_t start = i_;
    if (s_[i_] == '-' || s_[i_] == '+') ++i_;
    bool is_float = false;
    while (i_ < s_.size()) {
      const char c = s_[i_];
      if (std::isdigit(static_cast<unsigned char>(c)) || c == '_') {
        ++i_;
      } else if (c == '.' || c == 'e' || c == 'E' ||
                 ((c == '-' || c == '+') && (s_[i_ - 1] == 'e' || s_[i_ - 1] == 'E'))) {
        is_float = true;
        ++i_;
      } else {
        break;
      }
    }
    std::string digits;
    for (std::size_t k = start; k < i_; ++k)
      if (s_[k] != '_') digits += s_[k];
    char* end = nullptr;
    if (is_float) {
      const double v = std::strtod(digits.c_str(), &end);
      if (end != digits.c_str() + digits.size()) fail("bad number '" + digits + "'");
      return v;
    }
    const long long v = std::strtoll(digits.c_str(), &end, 10);
    if (end != digits.c_str() + digits.size() || digits == "-" || digits == "+") fail("bad number '" + digits + "'");
    return v;
  }

  const std::string& s_;
  const std::string& where_;
  std::size_t i_ = 0;
};

}  // namespace

nlohmann::json parse_python_literal(const std::string& text, const std::string& where) {
  return LiteralParser(text, where).parse_all();
}

}  // namespace mic_support
