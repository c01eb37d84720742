#include "learned_graph.hpp"

#include "mic/base/io.hpp"
#include "mic/reverie/codebook.hpp"
#include "mic/reverie/object_names.hpp"

namespace mic_torchscript {

namespace {

template <class T>
T attribute(const torch::jit::Module& m, const std::string& file, const char* name, const char* expected) {
  if (!m.hasattr(name)) throw mic::base::InputError(file, name, std::string("missing attribute; expected ") + expected);
  const c10::IValue v = m.attr(name);
  if constexpr (std::is_same_v<T, std::string>) {
    if (v.isString()) return v.toStringRef();
  } else if constexpr (std::is_same_v<T, bool>) {
    if (v.isBool()) return v.toBool();
  } else if constexpr (std::is_same_v<T, int64_t>) {
    if (v.isInt()) return v.toInt();
  } else if constexpr (std::is_same_v<T, double>) {
    if (v.isDouble()) return v.toDouble();
  } else {
    if (v.isList()) {
      std::vector<std::string> out;
      for (const c10::IValue& w : v.toListRef()) {
        if (!w.isString()) throw mic::base::InputError(file, name, std::string("expected ") + expected);
        out.push_back(w.toStringRef());
      }
      return out;
    }
  }
  throw mic::base::InputError(file, name, std::string("expected ") + expected + ", got " + v.tagKind());
}

const mic::Annotations* names_for(const torch::jit::Module& m, const std::string& file, const mic::Params& p,
                                  mic::PluginContext& ctx) {
  const std::string trained = attribute<std::string>(m, file, "object_names", "\"annotations\" or \"none\"");
  const std::string asked = p.get_string("object_names");
  if (trained != asked)
    throw std::runtime_error("torchscript: " + file + " was trained with object_names: " + trained +
                             ", but the parameter object_names is " + asked + " (set it to " + trained +
                             ", so that the row says what the model reads)");
  return mic_support::object_names_source(p, ctx, "policy/torchscript");
}

}  // namespace

bool is_learned_graph(const torch::jit::Module& module, const std::string& file) {
  if (!module.hasattr("mic_contract")) return false;
  const std::string contract = attribute<std::string>(module, file, "mic_contract", "a string");
  if (contract != mic_learned::kExportContract)
    throw mic::base::InputError(file, "mic_contract",
                                "is \"" + contract + "\"; this plugin runs \"" + mic_learned::kExportContract +
                                    "\" (mic-learned-export) or modules without the attribute (the local contract)");
  return true;
}

LearnedGraphPolicy::LearnedGraphPolicy(torch::jit::Module module, const std::string& file, const mic::Params& p,
                                       mic::PluginContext& ctx, const torch::Device& device)
    : module_(std::move(module)),
      device_(device),
      vocab_(attribute<std::vector<std::string>>(module_, file, "vocabulary", "List[str]"),
             static_cast<int>(attribute<int64_t>(module_, file, "oov_buckets", "int"))),
      max_text_(static_cast<int>(attribute<int64_t>(module_, file, "max_text", "int"))),
      max_actions_(ctx.max_actions()),
      stop_{attribute<double>(module_, file, "stop_threshold", "float")},
      lexicon_(attribute<bool>(module_, file, "cues", "bool")
                   ? std::make_unique<mic_support::ObjectLexicon>(
                         mic_support::ObjectCodebook::load(
                             ctx.data_path(attribute<std::string>(module_, file, "codebook", "a data path")))
                             .class_names())
                   : nullptr),
      state_(mic_learned::FeatureSources{names_for(module_, file, p, ctx), lexicon_.get(), nullptr, nullptr}) {
  if (max_actions_ < 1)
    throw std::runtime_error("torchscript: the context's max_actions() is " + std::to_string(max_actions_) +
                             "; expected at least 1");
}

void LearnedGraphPolicy::begin_episode() {
  state_.reset();
  decider_.emplace(stop_, max_actions_);
}

mic::Action LearnedGraphPolicy::act(const mic::Observation& obs, const mic::Perception& perception,
                                    const mic::Instruction& w) {
  torch::NoGradGuard no_grad;
  const mic_learned::StepInput input = state_.observe(obs, perception, w, vocab_, max_text_, max_actions_);
  mic_learned::Batch batch = mic_learned::collate({&input}, device_);
  const c10::IValue out = module_.forward({mic_learned::as_dict(batch)});
  if (!out.isTuple() || out.toTupleRef().elements().size() != 3)
    throw std::runtime_error("torchscript: a learned-graph module's forward() must return (actions, objects, progress)");
  const torch::Tensor actions = out.toTupleRef().elements()[0].toTensor();
  const torch::Tensor objects = out.toTupleRef().elements()[1].toTensor();
  if (actions.dim() != 2 || actions.size(1) != static_cast<int64_t>(input.nodes.size()) || objects.dim() != 2)
    throw std::runtime_error("torchscript: actions must be Float[1, " + std::to_string(input.nodes.size()) +
                             "] and objects Float[1, M], got " + c10::str(actions.sizes()) + " and " +
                             c10::str(objects.sizes()));
  return mic_learned::decide(*decider_, input, actions[0], objects[0]);
}

}  // namespace mic_torchscript
