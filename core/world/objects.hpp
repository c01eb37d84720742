// REVERIE object annotations: which objects are visible from which viewpoint.
#pragma once

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "mic/plugin.hpp"

namespace mic::core {

// One annotated object: what observations carry (id, views, boxes) and its
// annotated name, which reaches plugins only through mic::Annotations.
struct AnnotatedObject {
  mic::VisibleObject object;
  std::string name;  // '#' replaced by ' '
};

// One BBox file's visible objects (those with non-empty visible_pos), by objId.
struct ViewpointObjects {
  std::string viewpoint;
  std::vector<AnnotatedObject> objects;
};

class ObjectIndex {
 public:
  // The BBox files of a per-viewpoint folder, grouped by scan (each sorted);
  // a name that is not {scan}_{viewpoint}.json is an InputError. With
  // only_scans non-empty, other scans are left out.
  static std::map<std::string, std::vector<std::filesystem::path>> list_dir(const std::filesystem::path& dir,
                                                                            const std::set<std::string>& only_scans = {});
  // Parses one BBox/{scan}_{viewpoint}.json file.
  static ViewpointObjects parse_file(const std::filesystem::path& file);
  // The per-viewpoint folder BBox/{scan}_{viewpoint}.json, as published:
  // {viewpoint: {objId: {name, visible_pos, bbox2d}}}. With only_scans
  // non-empty, files of other scans are skipped (not parsed).
  static ObjectIndex load_dir(const std::filesystem::path& dir, const std::set<std::string>& only_scans = {});
  // One merged BBoxes.json of the same content (what DUET users have):
  // {"{scan}_{viewpoint}": {objId: {...}}}.
  static ObjectIndex load_merged(const std::filesystem::path& file, const std::set<std::string>& only_scans = {});

  // Objects with non-empty visible_pos at (scan, viewpoint), by objId; empty when none.
  const std::vector<mic::VisibleObject>& visible(const std::string& scan, const std::string& viewpoint) const;
  bool is_visible(const std::string& scan, const std::string& viewpoint, int obj_id) const;
  // The annotated name of obj_id at (scan, viewpoint); "" when it is not visible there.
  const std::string& name(const std::string& scan, const std::string& viewpoint, int obj_id) const;
  // Viewpoints of `scan` from which obj_id is visible (sorted); empty when none.
  const std::vector<std::string>& viewpoints_seeing(const std::string& scan, int obj_id) const;
  // Annotated viewpoints (files, or entries of the merged file), with or without visible objects.
  size_t viewpoint_count() const { return by_key_.size(); }
  // Visible (viewpoint, object) pairs over the whole index.
  size_t visible_count() const;

  // For tests and loaders: add one viewpoint's objects (those with empty
  // view_indices are dropped, as they are not visible).
  void add(const std::string& scan, const std::string& viewpoint, std::vector<AnnotatedObject> objects);

 private:
  std::unordered_map<std::string, std::vector<mic::VisibleObject>> by_key_;  // "{scan}_{viewpoint}", by obj_id
  std::unordered_map<std::string, std::vector<std::string>> names_;         // parallel to by_key_
  std::unordered_map<std::string, std::vector<std::string>> seen_from_;     // "{scan}_{objId}" -> viewpoints
};

// The names of an ObjectIndex as the contract's mic::Annotations: what the
// core hands to plugins that declare kReadsAnnotations, and to no other.
class IndexAnnotations : public mic::Annotations {
 public:
  explicit IndexAnnotations(const ObjectIndex& index) : index_(index) {}
  std::string object_name(const std::string& scan, const std::string& viewpoint, int obj_id) const override {
    return index_.name(scan, viewpoint, obj_id);
  }

 private:
  const ObjectIndex& index_;
};

}  // namespace mic::core
