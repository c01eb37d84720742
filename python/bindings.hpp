// The extension mic._mic, one function per part (python/mic/__init__.py
// re-exports them as the module `mic`).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pybind11/stl/filesystem.h>

#include "mic/python/types.hpp"
#include "world/world.hpp"

namespace mic::python {
namespace py = pybind11;

void bind_types(py::module_& m);    // the contract's value types, plugin interfaces, the context (types.cpp)
void bind_world(py::module_& m);    // data, world, environment, evaluation (world.cpp)
void bind_running(py::module_& m);  // experiments, runs, results, agents of C++ plugins (running.cpp)
void bind_stats(py::module_& m);    // mic.stats: bootstrap, McNemar, Holm (stats.cpp)
void bind_axes(py::module_& m);     // mic.experiment_axes(): the declared axes (axes.cpp)

// JSON <-> Python (dict, list, str, int, float, bool, None), through Python's json module.
py::object to_python(const nlohmann::json& j);

// A loaded world, with the data paths it was loaded from. Everything here is
// for the researcher's own code: it includes ground truth (episode paths and
// targets) and annotated names; the bridge hands Python *plugins* none of it,
// only their capability-gated context, as the core does to C++ plugins.
struct PyWorld {
  using Episode = mic::core::Episode;
  using Scan = mic::core::Scan;
  std::shared_ptr<const mic::core::World> world;
  mic::core::DataPaths paths;

  const Scan& scan(const std::string& name) const { return world->scan(name); }
  int index(const std::string& scan_name, const std::string& viewpoint) const {
    const int i = scan(scan_name).graph.index(viewpoint);
    if (i < 0) throw py::key_error("viewpoint " + viewpoint + " is not in scan " + scan_name);
    return i;
  }
  // The world's own record of an episode (environments keep a pointer to it).
  const Episode& episode(const std::string& instr_id) const {
    for (const auto& [split, count] : splits)
      if (const Episode* e = world->find_episode(split, instr_id)) return *e;
    throw py::key_error("no episode '" + instr_id + "' in the loaded splits");
  }
  std::map<std::string, int> splits;  // split -> episodes
};

std::shared_ptr<PyWorld> load_world(const std::string& data, const std::vector<std::string>& splits, bool all_scans);
}  // namespace mic::python
