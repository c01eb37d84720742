// ROASP vocabularies and per-viewpoint label tables, read from the MiC
// release (data-root-relative defaults below):
// - room classes: the distinct rooms in the authors' room-VitB32.json;
// - the object codebook C_obj: REVERIE label -> clean name;
// - label tables {"{scan}_{viewpoint}": [labels...]} (room and top-3 files);
// - class-name lists that sit beside an embedding matrix (.npy rows).
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

namespace mic_support {

inline constexpr const char* kRoomLabelsFile = "mic/ROASP/room-VitB32.json";
inline constexpr const char* kObjectLabelsFile = "mic/ROASP/obj_type_top3-VitB32.json";
inline constexpr const char* kObjectCodebookFile = "mic/ROASP/reverie_label_name_clean.json";

// "{scan}_{viewpoint}", the key of every per-viewpoint table in the release.
std::string viewpoint_key(const std::string& scan, const std::string& viewpoint);

// A per-viewpoint label table. Values may be a list of strings (as published)
// or one string. InputError names the file and key of a malformed entry.
using ViewpointLabels = std::unordered_map<std::string, std::vector<std::string>>;
ViewpointLabels read_viewpoint_labels(const std::string& file);

// The room classes of the MiC CLIP outputs: the distinct first labels of the
// room table, sorted. On the release (room-VitB32.json) these are 26 names
// ("bathroom", "bedroom", ..., "utilityroom"): the classes CLIP ever chose.
std::vector<std::string> room_classes(const ViewpointLabels& room_table);
std::vector<std::string> room_classes(const std::string& room_labels_file);

// The object codebook: REVERIE label (as annotated, '#' for spaces) -> the
// clean name the MiC prompts use.
class ObjectCodebook {
 public:
  static ObjectCodebook load(const std::string& file);

  // The clean name of an annotated label ("kitchen#cabinet" or "kitchen
  // cabinet"); a label missing from the codebook is returned normalised
  // (mic_support::normalize_name), so that unknown names still read well.
  std::string clean(const std::string& label) const;
  bool contains(const std::string& label) const;
  // The distinct clean names, in first-seen codebook order (1,272 on the release).
  const std::vector<std::string>& class_names() const { return class_names_; }
  std::size_t label_count() const { return clean_.size(); }  // distinct normalised labels

 private:
  std::unordered_map<std::string, std::string> clean_;  // normalised label -> clean name
  std::vector<std::string> class_names_;
};

// The class names beside an embedding matrix: a JSON list of strings, or a
// text file with one name a line (blank lines are an error: they would shift
// every row after them).
std::vector<std::string> read_class_names(const std::string& file);

}  // namespace mic_support
