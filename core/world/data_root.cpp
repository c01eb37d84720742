#include "world/data_root.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "mic/base/io.hpp"

namespace mic::core {

using base::InputError;

namespace fs = std::filesystem;

namespace {
// The layout of ../shared/data, which is the authors' releases unpacked as published.
const std::vector<std::pair<std::string, std::string>>& default_layout() {
  static const std::vector<std::pair<std::string, std::string>> layout = {
      {"connectivity", "connectivity"},
      {"episodes", "reverie/REVERIE_{split}.json"},
      {"bbox_dir", "reverie/BBox"},
      {"bbox_merged", "reverie/BBoxes.json"},
      {"roasp_room", "mic/ROASP/room-VitB32.json"},
      {"roasp_objects", "mic/ROASP/obj_type_top3-VitB32.json"},
      {"codebook", "mic/ROASP/reverie_label_name_clean.json"},
      {"demonstrations", "mic/Demonstration Set.json"},
      {"fgr2r", "fgr2r/FGR2R_val_seen.json"},
      {"r2r_train", "fgr2r/R2R_train.json"},
      {"glove_npy", "glove/train_glove.npy"},
      {"glove_vocab", "glove/train_vocab.txt"},
      {"gpt2_tokenizer", "tokenizers/gpt2"},
  };
  return layout;
}

std::string known_keys() {
  std::string out;
  for (const auto& k : DataPaths::keys()) out += (out.empty() ? "" : ", ") + k;
  return out;
}
}  // namespace

const std::vector<std::string>& DataPaths::keys() {
  static const std::vector<std::string> all = [] {
    std::vector<std::string> k;
    for (const auto& [key, _] : default_layout()) k.push_back(key);
    return k;
  }();
  return all;
}

DataPaths DataPaths::under(const fs::path& root) {
  DataPaths p;
  p.root = root;
  for (const auto& [key, value] : default_layout()) p.files[key] = value;
  return p;
}

fs::path DataPaths::default_root(const std::string& cli_value) {
  if (!cli_value.empty()) return fs::path(cli_value);
  if (const char* env = std::getenv("MIC_DATA"); env && *env) return fs::path(env);
  return (fs::path(MIC_SOURCE_DIR) / ".." / "shared" / "data").lexically_normal();
}

DataPaths DataPaths::from_cli(const std::string& cli_root, const std::string& config_file) {
  DataPaths p = under(default_root());
  if (!config_file.empty()) {
    YAML::Node doc;
    try {
      doc = YAML::LoadFile(config_file);
    } catch (const YAML::BadFile&) {
      throw InputError(config_file, "", "cannot open file");
    } catch (const YAML::Exception& e) {
      throw InputError(config_file, "", std::string("not valid YAML: ") + e.what());
    }
    if (doc.IsMap()) p.apply_yaml(doc["data"], config_file);
    else if (!doc.IsNull()) throw InputError(config_file, "$", "expected a mapping (with an optional `data:` section)");
  }
  if (!cli_root.empty()) p.root = cli_root;
  return p;
}

fs::path DataPaths::resolve(const std::string& path) const {
  fs::path p(path);
  return p.is_absolute() ? p : root / p;
}

fs::path DataPaths::get(const std::string& key) const {
  auto it = files.find(key);
  if (it == files.end()) throw std::invalid_argument("data paths: unknown key '" + key + "' (known: " + known_keys() + ")");
  return resolve(it->second);
}

fs::path DataPaths::episodes(const std::string& split) const {
  std::string pattern = files.count("episodes") ? files.at("episodes") : "reverie/REVERIE_{split}.json";
  auto at = pattern.find("{split}");
  if (at == std::string::npos) throw std::invalid_argument("data paths: 'episodes' must contain {split}: " + pattern);
  pattern.replace(at, 7, split);
  return resolve(pattern);
}

void DataPaths::set(const std::string& key, const std::string& value) {
  const auto& k = keys();
  if (std::find(k.begin(), k.end(), key) == k.end())
    throw std::invalid_argument("unknown data path '" + key + "' (known: root, " + known_keys() + ")");
  files[key] = value;
}

void DataPaths::apply_yaml(const YAML::Node& data, const std::string& file) {
  if (!data || data.IsNull()) return;
  if (!data.IsMap()) throw InputError(file, "data", "expected a mapping of data path keys to paths");
  for (const auto& item : data) {
    const std::string key = item.first.as<std::string>();
    if (!item.second.IsScalar()) throw InputError(file, "data." + key, "expected a path (a string)");
    const std::string value = item.second.as<std::string>();
    if (key == "root") {
      fs::path r(value);
      root = r.is_absolute() ? r : (fs::path(file).parent_path() / r).lexically_normal();
      continue;
    }
    try {
      set(key, value);
    } catch (const std::invalid_argument& e) {
      throw InputError(file, "data." + key, e.what());
    }
    if (key == "episodes" && value.find("{split}") == std::string::npos)
      throw InputError(file, "data.episodes", "expected a path pattern containing {split}");
  }
}

}  // namespace mic::core
