// REVERIE object annotations: which objects are visible from which viewpoint.
#pragma once

#include <filesystem>
#include <string>
#include <unordered_map>
#include <vector>

#include "mic/types.hpp"

namespace mic::core {

class ObjectIndex {
 public:
  // The per-viewpoint folder BBox/{scan}_{viewpoint}.json, as published.
  static ObjectIndex load_dir(const std::filesystem::path& dir);
  // One merged BBoxes.json of the same content (what DUET users have).
  static ObjectIndex load_merged(const std::filesystem::path& file);

  // Objects with non-empty visible_pos at (scan, viewpoint); empty when none.
  const std::vector<mic::VisibleObject>& visible(const std::string& scan, const std::string& viewpoint) const;
  bool is_visible(const std::string& scan, const std::string& viewpoint, int obj_id) const;
  size_t viewpoint_count() const { return by_key_.size(); }

  // For tests and loaders: add one viewpoint's objects.
  void add(const std::string& scan, const std::string& viewpoint, std::vector<mic::VisibleObject> objects);

 private:
  std::unordered_map<std::string, std::vector<mic::VisibleObject>> by_key_;  // "{scan}_{viewpoint}"
};

}  // namespace mic::core
