// python: a planner written in Python. The configured class (libs/python's
// bridge.hpp) gets what a C++ planner gets, as mic.* objects:
//   begin_episode(episode, w, prompts)       edits w (mic.Instruction) in place
//   update(obs, perception, w, prompts)      optional, at every step
// `prompts` is a list the class may append mic.PromptRecord's to.
#include "mic/mic.hpp"
#include "mic/python/bridge.hpp"

namespace {
namespace py = pybind11;

class PythonPlanner : public mic::Planner {
 public:
  PythonPlanner(const mic::Params& params, mic::PluginContext& ctx)
      : instance_(params, ctx, kKind, {"begin_episode"}, {"update"}), has_update_(instance_.has_method("update")) {}

  void begin_episode(const mic::EpisodeView& episode, mic::Instruction& w,
                     std::vector<mic::PromptRecord>& prompts) override {
    call(w, prompts, [&](py::object& self, py::object& pw, py::list& pp) { self.attr("begin_episode")(episode, pw, pp); });
  }

  void update(const mic::Observation& obs, const mic::Perception& perception, mic::Instruction& w,
              std::vector<mic::PromptRecord>& prompts) override {
    if (!has_update_) return;
    call(w, prompts, [&](py::object& self, py::object& pw, py::list& pp) { self.attr("update")(obs, perception, pw, pp); });
  }

 private:
  // The class edits a copy of W; it is read back after the call, so a class
  // that keeps a reference to it cannot change W behind the core's back.
  template <class Fn>
  void call(mic::Instruction& w, std::vector<mic::PromptRecord>& prompts, Fn&& fn) {
    instance_.call([&](py::object& self) {
      py::object pw = py::cast(w);
      py::list pp;
      fn(self, pw, pp);
      w = pw.cast<mic::Instruction>();
      for (const py::handle p : pp) prompts.push_back(instance_.result_as<mic::PromptRecord>(p, "prompts", "mic.PromptRecord items"));
    });
  }

  mic::python::Instance instance_;
  bool has_update_;
};

}  // namespace

MIC_PLUGIN(PythonPlanner, "python", "1.0.0", "a planner written in Python: params.class = module:Class",
           MIC_PYTHON_PLUGIN_DECLARATIONS);
