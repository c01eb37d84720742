#include "bindings.hpp"

namespace mic::python {
py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }
}  // namespace mic::python

PYBIND11_MODULE(_mic, m) {
  m.doc() = "mic: REVERIE worlds, environments, evaluation, experiments and plugins (see python/mic/__init__.py)";
  mic::python::bind_types(m);
  mic::python::bind_world(m);
  mic::python::bind_running(m);
  mic::python::bind_stats(m);
  mic::python::bind_axes(m);
}
