// python: a language model written in Python (e.g. around a Hugging Face
// pipeline). The configured class (libs/python's bridge.hpp) implements
//   model_id() -> str                      identifies the weights (the response cache keys on it)
//   complete(batch) -> [mic.LmCompletion]  one per mic.LmRequest, in order
// The core's response cache sits in front of it, as of any language model.
#include "mic/mic.hpp"
#include "mic/python/bridge.hpp"

namespace {
namespace py = pybind11;

class PythonLanguageModel : public mic::LanguageModel {
 public:
  PythonLanguageModel(const mic::Params& params, mic::PluginContext& ctx)
      : instance_(params, ctx, kKind, {"model_id", "complete"}) {}

  std::string model_id() const override {
    return instance_.call([&](py::object& self) {
      return instance_.result_as<py::str>(self.attr("model_id")(), "model_id", "str").cast<std::string>();
    });
  }

  std::vector<mic::LmCompletion> complete(const std::vector<mic::LmRequest>& batch) override {
    return instance_.call([&](py::object& self) {
      const py::list out = instance_.result_as<py::list>(self.attr("complete")(batch), "complete", "a list");
      std::vector<mic::LmCompletion> completions;
      for (const py::handle c : out)
        completions.push_back(instance_.result_as<mic::LmCompletion>(c, "complete", "mic.LmCompletion items"));
      if (completions.size() != batch.size())
        throw std::runtime_error(instance_.label() + ": complete() returned " + std::to_string(completions.size()) +
                                 " completions for " + std::to_string(batch.size()) + " requests");
      return completions;
    });
  }

 private:
  mic::python::Instance instance_;
};

}  // namespace

MIC_PLUGIN(PythonLanguageModel, "python", "1.0.0", "a language model written in Python: params.class = module:Class",
           MIC_PYTHON_PLUGIN_DECLARATIONS);
