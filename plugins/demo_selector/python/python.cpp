// python: a demonstration selector written in Python. The configured class
// (libs/python's bridge.hpp) implements
//   select(episode, n) -> [mic.DemoMatch]   the n best for episode.instruction, best first
// One instance serves every worker of a cell, one call at a time (the GIL).
#include "mic/mic.hpp"
#include "mic/python/bridge.hpp"

namespace {
namespace py = pybind11;

class PythonDemoSelector : public mic::DemoSelector {
 public:
  PythonDemoSelector(const mic::Params& params, mic::PluginContext& ctx) : instance_(params, ctx, kKind, {"select"}) {}

  std::vector<mic::DemoMatch> select(const mic::EpisodeView& episode, std::size_t n) const override {
    return instance_.call([&](py::object& self) {
      const py::list out = instance_.result_as<py::list>(self.attr("select")(episode, n), "select", "a list");
      std::vector<mic::DemoMatch> matches;
      for (const py::handle m : out)
        matches.push_back(instance_.result_as<mic::DemoMatch>(m, "select", "mic.DemoMatch items"));
      return matches;
    });
  }

 private:
  mic::python::Instance instance_;
};

}  // namespace

MIC_PLUGIN(PythonDemoSelector, "python", "1.0.0",
           "a demonstration selector written in Python: params.class = module:Class", MIC_PYTHON_PLUGIN_DECLARATIONS);
