// Per-viewpoint view features (e.g. CLIP image embeddings of the 36
// discretised views), from either published layout:
// - a CLIP-ViL / R2R-style TSV: tab-separated rows `scanId, viewpointId,
//   image_w, image_h, vfov, features` with `features` = base64 of float32
//   [36 x D], row-major. The file is indexed once (byte offsets) and rows are
//   read on demand, so a multi-GB file costs no memory;
// - a folder of `{scan}_{viewpoint}.npy` matrices [36 x D].
// Thread-safe: every read opens its own stream.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>

#include "mic/formats/npy.hpp"

namespace mic_support {

inline constexpr int kViewsPerViewpoint = 36;  // 12 headings x 3 elevations

class ViewFeatures {
 public:
  // A .tsv file or a folder of .npy files; InputError if neither.
  static ViewFeatures open(const std::string& path);

  // The [36 x D] features of a viewpoint. InputError when the viewpoint is
  // missing or its row is malformed (wrong view count, bad base64).
  MatrixRF read(const std::string& scan, const std::string& viewpoint) const;
  bool contains(const std::string& scan, const std::string& viewpoint) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  bool is_tsv_ = false;
  std::unordered_map<std::string, std::uint64_t> tsv_offsets_;  // "{scan}_{viewpoint}" -> line start
};

// Standard base64 (RFC 4648, '=' padding, white space ignored); InputError
// naming `where` on a bad character.
std::string decode_base64(const std::string& text, const std::string& where);

}  // namespace mic_support
