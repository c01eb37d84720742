// HTML text: escaping for text and attribute values, and fixed-point numbers,
// shared by the report pages (core/report) and the table report (core/runner).
#pragma once

#include <cstdio>
#include <string>

namespace mic::base {

inline std::string html_escape(const std::string& s) {
  if (s.find_first_of("&<>\"'") == std::string::npos) return s;
  std::string out;
  out.reserve(s.size() + 16);
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

inline std::string fixed(double v, int decimals = 2) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

}  // namespace mic::base
