// mic.experiment_axes(): the experiment file's axes as the core declares them
// (core/runner/experiment_axes.hpp), for scripts that write or check files.
#include "bindings.hpp"
#include "runner/experiment_axes.hpp"

namespace mic::python {

void bind_axes(py::module_& m) {
  using namespace pybind11::literals;
  m.def(
      "experiment_axes",
      [] {
        py::list out;
        for (const auto& a : mic::core::experiment_axes())
          out.append(py::dict("name"_a = a.name, "type"_a = a.type,
                              "default"_a = a.default_value.empty() ? py::object(py::none()) : py::str(a.default_value),
                              "hash"_a = mic::core::to_string(a.hash), "config_key"_a = a.hash_key,
                              "label"_a = a.label, "doc"_a = a.doc));
        return out;
      },
      "the axes an experiment file's defaults, matrix, include and exclude set (besides KIND.params.NAME): "
      "[{name, type, default (YAML; None: required), hash (which cells' hash it enters), config_key (its key in "
      "config.json), label (how a cell name shows it; {} is the value), doc}]");
}

}  // namespace mic::python
