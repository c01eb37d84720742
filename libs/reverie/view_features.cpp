#include "mic/reverie/view_features.hpp"

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "mic/base/io.hpp"
#include "mic/reverie/codebook.hpp"

namespace mic_support {

using mic::base::InputError;

namespace {

// Splits a TSV line into at most `max_fields` fields.
std::vector<std::string> split_tabs(const std::string& line, std::size_t max_fields) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (out.size() + 1 < max_fields) {
    const auto tab = line.find('\t', start);
    if (tab == std::string::npos) break;
    out.push_back(line.substr(start, tab - start));
    start = tab + 1;
  }
  std::string last = line.substr(start);
  if (!last.empty() && last.back() == '\r') last.pop_back();
  out.push_back(std::move(last));
  return out;
}

}  // namespace

std::string decode_base64(const std::string& text, const std::string& where) {
  static const auto table = [] {
    std::array<int, 256> t{};
    t.fill(-1);
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (int i = 0; i < 64; ++i) t[static_cast<unsigned char>(alphabet[i])] = i;
    return t;
  }();
  std::string out;
  out.reserve(text.size() * 3 / 4);
  std::uint32_t acc = 0;
  int bits = 0;
  for (unsigned char c : text) {
    if (c == '=') break;
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    const int v = table[c];
    if (v < 0) throw InputError(where, "", std::string("bad base64 character '") + static_cast<char>(c) + "'");
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xFF);
    }
  }
  return out;
}

ViewFeatures ViewFeatures::open(const std::string& path) {
  namespace fs = std::filesystem;
  ViewFeatures f;
  f.path_ = path;
  if (fs::is_directory(path)) return f;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open (expected a feature .tsv or a folder of {scan}_{viewpoint}.npy)");
  f.is_tsv_ = true;
  std::string line;
  std::uint64_t offset = 0;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const std::uint64_t start = offset;
    offset += line.size() + 1;
    if (line.empty() || line == "\r") continue;
    // Only the first two fields are needed to index; the row is parsed on read.
    const auto tab1 = line.find('\t');
    const auto tab2 = tab1 == std::string::npos ? tab1 : line.find('\t', tab1 + 1);
    if (tab2 == std::string::npos)
      throw InputError(path, "line " + std::to_string(number),
                      "expected tab-separated scanId, viewpointId, image_w, image_h, vfov, features");
    f.tsv_offsets_[line.substr(0, tab1) + "_" + line.substr(tab1 + 1, tab2 - tab1 - 1)] = start;
  }
  if (f.tsv_offsets_.empty()) throw InputError(path, "", "no feature rows");
  return f;
}

bool ViewFeatures::contains(const std::string& scan, const std::string& viewpoint) const {
  if (is_tsv_) return tsv_offsets_.count(viewpoint_key(scan, viewpoint)) != 0;
  return std::filesystem::exists(std::filesystem::path(path_) / (viewpoint_key(scan, viewpoint) + ".npy"));
}

MatrixRF ViewFeatures::read(const std::string& scan, const std::string& viewpoint) const {
  const std::string key = viewpoint_key(scan, viewpoint);
  MatrixRF m;
  if (!is_tsv_) {
    const std::string file = (std::filesystem::path(path_) / (key + ".npy")).string();
    if (!std::filesystem::exists(file)) throw InputError(file, "", "no features for viewpoint " + key);
    m = read_npy_float(file);
    if (m.rows() != kViewsPerViewpoint)
      throw InputError(file, "shape", std::to_string(m.rows()) + " rows: expected 36 views");
    return m;
  }
  const auto it = tsv_offsets_.find(key);
  if (it == tsv_offsets_.end()) throw InputError(path_, key, "no feature row for this viewpoint");
  std::ifstream in(path_, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(it->second));
  std::string line;
  if (!std::getline(in, line)) throw InputError(path_, key, "cannot read the row");
  const auto fields = split_tabs(line, 6);
  if (fields.size() != 6)
    throw InputError(path_, key, std::to_string(fields.size()) + " fields: expected 6 (scanId .. features)");
  const std::string bytes = decode_base64(fields[5], path_ + ": " + key + ": features");
  const std::size_t floats = bytes.size() / sizeof(float);
  if (bytes.size() % sizeof(float) != 0 || floats == 0 || floats % kViewsPerViewpoint != 0)
    throw InputError(path_, key + ": features",
                    std::to_string(bytes.size()) + " bytes: expected float32 [36 x D]");
  m.resize(kViewsPerViewpoint, static_cast<Eigen::Index>(floats / kViewsPerViewpoint));
  std::memcpy(m.data(), bytes.data(), bytes.size());  // little-endian float32, as numpy writes on x86
  return m;
}

}  // namespace mic_support
