#include "world/episodes.hpp"

#include "mic/base/io.hpp"

namespace mic::core {

using base::InputError;
using base::read_json;
using base::require;

using json = nlohmann::json;

std::vector<Episode> load_episodes(const std::filesystem::path& file) {
  const json doc = read_json(file);
  const std::string f = file.string();
  if (!doc.is_array()) throw InputError(f, "$", "expected an array of REVERIE episodes");
  std::vector<Episode> out;
  for (size_t i = 0; i < doc.size(); ++i) {
    const std::string where = "[" + std::to_string(i) + "]";
    const auto& rec = doc[i];
    Episode base;
    base.id = require(rec, "id", json::value_t::string, file, where).get<std::string>();
    base.scan = require(rec, "scan", json::value_t::string, file, where).get<std::string>();
    base.heading = require(rec, "heading", json::value_t::number_float, file, where).get<double>();
    const auto& path = require(rec, "path", json::value_t::array, file, where);
    if (path.empty()) throw InputError(f, where + ".path", "expected at least the start viewpoint");
    for (size_t k = 0; k < path.size(); ++k) {
      if (!path[k].is_string()) throw InputError(f, where + ".path[" + std::to_string(k) + "]", "expected a viewpoint id");
      base.path.push_back(path[k].get<std::string>());
    }
    // Train and val carry the target; test has neither objId nor path_id.
    if (rec.contains("objId")) {
      base.obj_id = require(rec, "objId", json::value_t::number_integer, file, where).get<int>();
      if (base.obj_id < 0) throw InputError(f, where + ".objId", "expected a non-negative object id");
      if (rec.contains("path_id")) {
        const auto& pid = require(rec, "path_id", json::value_t::number_integer, file, where);
        const std::string expected = std::to_string(pid.get<long long>()) + "_" + std::to_string(base.obj_id);
        if (base.id != expected)
          throw InputError(f, where + ".id", "expected \"" + expected + "\" ({path_id}_{objId}), found \"" + base.id + "\"");
      }
    }
    const auto& instructions = require(rec, "instructions", json::value_t::array, file, where);
    for (size_t k = 0; k < instructions.size(); ++k) {
      if (!instructions[k].is_string())
        throw InputError(f, where + ".instructions[" + std::to_string(k) + "]", "expected a string");
      Episode e = base;
      e.instr_id = base.id + "_" + std::to_string(k);
      e.instruction = instructions[k].get<std::string>();
      out.push_back(std::move(e));
    }
  }
  return out;
}

}  // namespace mic::core
