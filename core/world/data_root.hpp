// Where the REVERIE data lives, and where each file sits under it. Defaults
// follow ../shared/data's layout (the authors' releases, unmodified); every
// sub-path can be overridden (YAML `data:` section, or set directly).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace mic::core {

struct DataPaths {
  std::filesystem::path root;
  // Keys: connectivity, episodes (a pattern with {split}), bbox_dir, bbox_merged,
  // roasp_room, roasp_objects, codebook, demonstrations, fgr2r, r2r_train,
  // glove_npy, glove_vocab, gpt2_tokenizer. Relative values are resolved against root.
  std::map<std::string, std::string> files;

  // The default layout under `root`.
  static DataPaths under(const std::filesystem::path& root);
  // --data if given, else $MIC_DATA, else ../shared/data beside the source checkout.
  static std::filesystem::path default_root(const std::string& cli_value = "");
  // What the CLI uses: the default layout under default_root(), then the
  // `data:` section of config_file if given (YAML), then --data (cli_root) if given.
  static DataPaths from_cli(const std::string& cli_root, const std::string& config_file = "");
  // Every key the default layout defines, in a stable order.
  static const std::vector<std::string>& keys();

  // The resolved path for a key (InputError-free: it does not check existence).
  std::filesystem::path get(const std::string& key) const;
  std::filesystem::path episodes(const std::string& split) const;
  // Any path: absolute stays, relative is taken under root.
  std::filesystem::path resolve(const std::string& path) const;

  // Overrides one key; an unknown key is std::invalid_argument naming the known ones.
  void set(const std::string& key, const std::string& value);
  // Applies a YAML `data:` mapping: `root: DIR` (relative to the YAML file's
  // folder) and any key above mapped to a path. Unknown keys and non-string
  // values are an InputError naming `file` and the key.
  void apply_yaml(const YAML::Node& data, const std::string& file);
};

}  // namespace mic::core
