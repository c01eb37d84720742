// Command-line overrides of an experiment file (`mic run FILE KEY=VALUE ...`):
// edits of the YAML tree before it is parsed, so that an overridden value
// goes through the file's own validation. See apply_overrides.
#include <string>
#include <vector>

#include "runner/experiment_parser.hpp"

namespace mic::core::experiment_file {

namespace {

int line_count(const std::string& text) { return 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

std::vector<std::string> split(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t from = 0;
  while (true) {
    const std::size_t dot = key.find('.', from);
    parts.push_back(key.substr(from, dot == std::string::npos ? std::string::npos : dot - from));
    if (dot == std::string::npos) return parts;
    from = dot + 1;
  }
}

std::string joined_from(const std::vector<std::string>& parts, std::size_t first, std::size_t end) {
  std::string out;
  for (std::size_t i = first; i < end; ++i) out += (i == first ? "" : ".") + parts[i];
  return out;
}

// One override: its nodes are parsed at line `line` (past the file and the
// overrides before it), so every node it adds carries a mark of its own.
class Override {
 public:
  Override(std::string text, int line) : text_(std::move(text)), line_(line) {}

  int last_line() const { return line_ + line_count(value_text_); }

  void apply(YAML::Node& root) {
    const std::size_t eq = text_.find('=');
    if (eq == std::string::npos || eq == 0) fail("expected KEY=VALUE (e.g. episodes=200, matrix.seed=[0,1])");
    value_text_ = text_.substr(eq + 1);
    const std::vector<std::string> parts = split(text_.substr(0, eq));
    for (const auto& p : parts)
      if (p.empty()) fail("KEY '" + text_.substr(0, eq) + "' has an empty part between dots");
    YAML::Node value = load(value_text_, "VALUE");
    if (!contains(kTopKeys, parts[0])) fail("unknown key '" + parts[0] + "' (known: " + joined(kTopKeys) + ")");
    if (parts.size() > 1 && (parts[0] == "defaults" || parts[0] == "matrix")) {
      // The longest axis that the rest of the key begins with: the rest is
      // keys inside that axis's value.
      std::size_t end = parts.size();
      while (end > 1 && !is_axis(joined_from(parts, 1, end))) --end;
      if (end == 1) {
        const std::string rest = joined_from(parts, 1, parts.size());
        if (std::string now = renamed_axis(parts[1]); !now.empty()) fail(now);
        fail("'" + rest + "' is no axis of " + parts[0] + " (known: " + axis_names() + ", or KIND.params.NAME)");
      }
      std::vector<std::string> path = {parts[0], joined_from(parts, 1, end)};
      path.insert(path.end(), parts.begin() + static_cast<long>(end), parts.end());
      set(root, path, value);
    } else {
      set(root, parts, value);
    }
  }

 private:
  [[noreturn]] void fail(const std::string& message) const {
    throw ConfigError("override '" + text_ + "'", YAML::Mark::null_mark(), message);
  }

  YAML::Node load(const std::string& text, const std::string& what) const {
    try {
      return YAML::Load(std::string(static_cast<std::size_t>(line_), '\n') + text);
    } catch (const YAML::Exception& e) {
      fail(what + " is not YAML: " + e.msg);
    }
  }

  YAML::Node key_node(const std::string& key) const {
    std::string quoted = "\"";
    for (char c : key) quoted += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
    return load(quoted + "\"", "KEY");
  }

  // `node` (the value at `at`) as a container to write `key` into: a null
  // becomes a map, and a plugin named by a bare scalar {name: NAME} when a
  // key of its spec (name, params, label) is written.
  YAML::Node container(const YAML::Node& node, const std::string& key, const std::string& at) const {
    if (!node.IsDefined() || node.IsNull()) return load("{}", "KEY");
    if (node.IsScalar()) {
      if (key != "name" && key != "params" && key != "label")
        fail("'" + at + "' is '" + node.Scalar() + "', not a map: cannot set '" + key + "' in it");
      YAML::Node spec = load("{}", "KEY");
      spec.force_insert(key_node("name"), YAML::Node(node.Scalar()));
      return spec;
    }
    return node;
  }

  // `node` with `value` written at path[i..] (in place where it can be: an
  // existing key keeps its place, so matrix axes keep their order).
  YAML::Node with(const YAML::Node& at_node, const std::vector<std::string>& path, std::size_t i,
                  const YAML::Node& value, const std::string& at) const {
    if (i == path.size()) return value;
    const std::string& key = path[i];
    YAML::Node node = container(at_node, key, at);
    const std::string below = at.empty() ? key : at + "." + key;
    if (node.IsSequence()) {
      std::size_t k = 0;
      try {
        k = std::stoul(key);
      } catch (const std::exception&) {
        fail("'" + at + "' is a list: expected an index, got '" + key + "'");
      }
      if (k >= node.size()) fail("'" + at + "' is a list of " + std::to_string(node.size()) + ": no index " + key);
      node[k] = with(node[k], path, i + 1, value, below);
      return node;
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (it->first.IsScalar() && it->first.Scalar() == key) {
        it->second = with(it->second, path, i + 1, value, below);
        return node;
      }
    }
    node.force_insert(key_node(key), with(YAML::Node(), path, i + 1, value, below));
    return node;
  }

  void set(YAML::Node& root, const std::vector<std::string>& path, const YAML::Node& value) const {
    root = with(root, path, 0, value, "");
  }

  std::string text_;
  int line_;
  std::string value_text_;
};

}  // namespace

std::vector<OverrideSpan> apply_overrides(YAML::Node& root, const std::vector<std::string>& overrides, int file_lines) {
  std::vector<OverrideSpan> spans;
  int line = file_lines + 1;
  for (const auto& text : overrides) {
    if (!root.IsMap()) break;  // the parser says what the file should be
    Override o(text, line);
    o.apply(root);
    spans.push_back({line, o.last_line(), text});
    line = o.last_line() + 1;
  }
  return spans;
}

}  // namespace mic::core::experiment_file
