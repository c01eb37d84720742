// python: a perceiver written in Python. The configured class (libs/python's
// bridge.hpp) gets what a C++ perceiver gets:
//   perceive(obs) -> mic.Perception
// One instance serves every worker of a cell, one call at a time (the GIL).
#include "mic/mic.hpp"
#include "mic/python/bridge.hpp"

namespace {
namespace py = pybind11;

class PythonPerceiver : public mic::Perceiver {
 public:
  PythonPerceiver(const mic::Params& params, mic::PluginContext& ctx) : instance_(params, ctx, kKind, {"perceive"}) {}

  mic::Perception perceive(const mic::Observation& obs) const override {
    return instance_.call([&](py::object& self) {
      return instance_.result_as<mic::Perception>(self.attr("perceive")(obs), "perceive", "mic.Perception");
    });
  }

 private:
  mic::python::Instance instance_;
};

}  // namespace

MIC_PLUGIN(PythonPerceiver, "python", "1.0.0", "a perceiver written in Python: params.class = module:Class",
           MIC_PYTHON_PLUGIN_DECLARATIONS);
