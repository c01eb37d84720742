#include "mic/reverie/codebook.hpp"

#include <algorithm>
#include <set>
#include <sstream>

#include "mic/base/io.hpp"
#include "mic/text/text.hpp"

namespace mic_support {

using mic::base::InputError;
using mic::base::read_text;
using mic::base::read_json;

std::string viewpoint_key(const std::string& scan, const std::string& viewpoint) { return scan + "_" + viewpoint; }

ViewpointLabels read_viewpoint_labels(const std::string& file) {
  const nlohmann::json j = read_json(file);
  if (!j.is_object()) throw InputError(file, "", "expected an object {\"{scan}_{viewpoint}\": [labels...]}");
  ViewpointLabels out;
  out.reserve(j.size());
  for (const auto& [key, value] : j.items()) {
    std::vector<std::string> labels;
    if (value.is_string()) {
      labels.push_back(value.get<std::string>());
    } else if (value.is_array()) {
      for (const auto& v : value) {
        if (!v.is_string()) throw InputError(file, key, "expected a list of strings, found " + value.dump());
        labels.push_back(v.get<std::string>());
      }
    } else {
      throw InputError(file, key, "expected a label or a list of labels, found " + value.dump());
    }
    out.emplace(key, std::move(labels));
  }
  return out;
}

std::vector<std::string> room_classes(const ViewpointLabels& room_table) {
  std::set<std::string> names;
  for (const auto& [key, labels] : room_table)
    if (!labels.empty()) names.insert(labels.front());
  return {names.begin(), names.end()};
}

std::vector<std::string> room_classes(const std::string& room_labels_file) {
  auto classes = room_classes(read_viewpoint_labels(room_labels_file));
  if (classes.empty()) throw InputError(room_labels_file, "", "no room labels");
  return classes;
}

ObjectCodebook ObjectCodebook::load(const std::string& file) {
  // ordered_json keeps the file's order, so class names come out as published.
  nlohmann::ordered_json ordered;
  try {
    ordered = nlohmann::ordered_json::parse(read_text(file));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file, "", std::string("not valid JSON: ") + e.what());
  }
  if (!ordered.is_object()) throw InputError(file, "", "expected an object {label: clean name}");
  ObjectCodebook book;
  std::set<std::string> seen;
  for (const auto& [label, clean] : ordered.items()) {
    if (!clean.is_string()) throw InputError(file, label, "expected a clean name (string), found " + clean.dump());
    const std::string name = clean.get<std::string>();
    book.clean_[normalize_name(label)] = name;
    if (seen.insert(name).second) book.class_names_.push_back(name);
  }
  return book;
}

std::string ObjectCodebook::clean(const std::string& label) const {
  const std::string key = normalize_name(label);
  auto it = clean_.find(key);
  return it == clean_.end() ? key : it->second;
}

bool ObjectCodebook::contains(const std::string& label) const { return clean_.count(normalize_name(label)) != 0; }

std::vector<std::string> read_class_names(const std::string& file) {
  const std::string text = read_text(file);
  std::vector<std::string> names;
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && text[first] == '[') {
    const nlohmann::json j = read_json(file);
    for (std::size_t k = 0; k < j.size(); ++k) {
      if (!j[k].is_string()) throw InputError(file, "[" + std::to_string(k) + "]", "expected a class name (string)");
      names.push_back(j[k].get<std::string>());
    }
  } else {
    std::istringstream in(text);
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) {
        if (in.peek() == std::char_traits<char>::eof()) break;  // a trailing newline
        throw InputError(file, "line " + std::to_string(number), "empty class name");
      }
      names.push_back(line);
    }
  }
  if (names.empty()) throw InputError(file, "", "no class names");
  return names;
}

}  // namespace mic_support
