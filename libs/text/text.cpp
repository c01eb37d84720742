#include "mic/text/text.hpp"

#include <cctype>

namespace mic_support {

std::string normalize_name(const std::string& name) {
  std::string out;
  bool space = false;
  for (unsigned char c : name) {
    if (c == '#' || c == '_' || std::isspace(c)) {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += static_cast<char>(std::tolower(c));
  }
  return out;
}

std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (unsigned char c : text) {
    if (std::isalnum(c)) {
      cur += static_cast<char>(std::tolower(c));
    } else if (!cur.empty()) {
      out.push_back(cur);
      cur.clear();
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

static bool ends_with(const std::string& s, const char* suffix) {
  std::string t(suffix);
  return s.size() > t.size() && s.compare(s.size() - t.size(), t.size(), t) == 0;
}

std::string singular(const std::string& w) {
  if (w.size() <= 3) return w;
  if (ends_with(w, "ves")) return w.substr(0, w.size() - 3) + "f";
  if (ends_with(w, "ies")) return w.substr(0, w.size() - 3) + "y";
  if (ends_with(w, "ches") || ends_with(w, "shes") || ends_with(w, "xes") || ends_with(w, "sses"))
    return w.substr(0, w.size() - 2);
  if (ends_with(w, "ss") || ends_with(w, "us") || ends_with(w, "is")) return w;
  if (w.back() == 's') return w.substr(0, w.size() - 1);
  return w;
}

}  // namespace mic_support
