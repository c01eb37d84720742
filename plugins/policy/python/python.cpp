// python: a policy written in Python. The configured class (libs/python's
// bridge.hpp) gets what a C++ policy gets, as mic.* objects:
//   begin_episode(episode, w)
//   act(obs, perception, w) -> mic.Action (mic.Action.move(vp) or mic.Action.stop(obj_id))
#include "mic/mic.hpp"
#include "mic/python/bridge.hpp"

namespace {
namespace py = pybind11;

class PythonPolicy : public mic::Policy {
 public:
  PythonPolicy(const mic::Params& params, mic::PluginContext& ctx)
      : instance_(params, ctx, kKind, {"begin_episode", "act"}) {}

  void begin_episode(const mic::EpisodeView& episode, const mic::Instruction& w) override {
    instance_.call([&](py::object& self) { self.attr("begin_episode")(episode, w); });
  }

  mic::Action act(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w) override {
    return instance_.call([&](py::object& self) {
      return instance_.result_as<mic::Action>(self.attr("act")(obs, perception, w), "act", "mic.Action");
    });
  }

 private:
  mic::python::Instance instance_;
};

}  // namespace

MIC_PLUGIN(PythonPolicy, "python", "1.0.0", "a policy written in Python: params.class = module:Class",
           MIC_PYTHON_PLUGIN_DECLARATIONS);
