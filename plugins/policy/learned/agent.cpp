#include "agent.hpp"

#include <algorithm>
#include <filesystem>
#include <map>

#include "mic/learned_inputs/batch.hpp"
#include "mic/base/io.hpp"
#include "mic/base/hash.hpp"

namespace mic_learned {

namespace fs = std::filesystem;

TrainingParams TrainingParams::from(const mic::Params& p) {
  TrainingParams t;
  t.rounds = static_cast<int>(p.get_int("rounds"));
  t.updates = static_cast<int>(p.get_int("updates"));
  t.batch_size = static_cast<int>(p.get_int("batch_size"));
  t.lr = p.get_double("lr");
  t.warmup = static_cast<int>(p.get_int("warmup"));
  t.weight_decay = p.get_double("weight_decay");
  t.grounding_weight = p.get_double("grounding_weight");
  t.progress_weight = p.get_double("progress_weight");
  t.grad_clip = p.get_double("grad_clip");
  t.sample_prob = p.get_double("sample_prob");
  t.dagger_episodes = static_cast<int>(p.get_int("dagger_episodes"));
  t.patience = static_cast<int>(p.get_int("patience"));
  t.budget_minutes = p.get_double("budget_minutes");
  t.train_episodes = static_cast<int>(p.get_int("train_episodes"));
  t.val_episodes = static_cast<int>(p.get_int("val_episodes"));
  t.select_on = p.get_string("select_on");
  t.teacher_stop = p.get_string("teacher_stop");
  if (t.teacher_stop != "visible" && t.teacher_stop != "path_end")
    throw std::invalid_argument("learned: parameter 'teacher_stop': expected visible or path_end, got '" +
                                t.teacher_stop + "'");
  t.min_count = static_cast<int>(p.get_int("min_count"));
  if (t.select_on != "train_heldout" && t.select_on != "val_seen")
    throw std::invalid_argument("learned: parameter 'select_on': expected train_heldout or val_seen, got '" +
                                t.select_on + "'");
  if (t.batch_size < 1 || t.rounds < 0 || t.updates < 0 || t.warmup < 0)
    throw std::invalid_argument("learned: batch_size must be >= 1 and rounds, updates, warmup >= 0");
  if (t.sample_prob < 0 || t.sample_prob > 1)
    throw std::invalid_argument("learned: parameter 'sample_prob': expected a value in [0, 1]");
  return t;
}

nlohmann::json TrainingParams::to_json() const {
  return {{"rounds", rounds},
          {"updates", updates},
          {"batch_size", batch_size},
          {"lr", lr},
          {"warmup", warmup},
          {"weight_decay", weight_decay},
          {"grounding_weight", grounding_weight},
          {"progress_weight", progress_weight},
          {"grad_clip", grad_clip},
          {"sample_prob", sample_prob},
          {"dagger_episodes", dagger_episodes},
          {"patience", patience},
          {"budget_minutes", budget_minutes},
          {"train_episodes", train_episodes},
          {"val_episodes", val_episodes},
          {"select_on", select_on},
          {"teacher_stop", teacher_stop},
          {"min_count", min_count},
          {"max_actions", max_actions},
          {"glove_npy", glove_npy},
          {"glove_vocab", glove_vocab}};
}

mic::Action decide(Decider& decider, const StepInput& input, const Scores& scores, int64_t row) {
  return mic_learned::decide(decider, input, scores.actions[row], scores.objects[row]);
}

void load_weights(PolicyNet& net, torch::serialize::InputArchive& archive, const std::string& file) {
  // Module::load replaces each tensor with the archive's, whatever its
  // shape: a checkpoint of another version of the model would load and fail
  // at the first forward pass. Compare the shapes here instead.
  std::map<std::string, std::vector<int64_t>> expected;
  for (const auto& p : net->named_parameters()) expected[p.key()] = p.value().sizes().vec();
  for (const auto& b : net->named_buffers()) expected[b.key()] = b.value().sizes().vec();
  try {
    net->load(archive);
  } catch (const c10::Error& e) {
    throw mic::base::InputError(file, "", std::string("not a model of this architecture: ") + e.what_without_backtrace());
  }
  auto shape = [](const std::vector<int64_t>& v) {
    std::string out = "[";
    for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + std::to_string(v[i]);
    return out + "]";
  };
  auto check = [&](const std::string& name, const torch::Tensor& t) {
    const auto& want = expected.at(name);
    if (t.sizes().vec() != want)
      throw mic::base::InputError(file, name, "holds a tensor of shape " + shape(t.sizes().vec()) + ", this model has " +
                                                  shape(want) + " (a checkpoint of another version of the model)");
  };
  for (const auto& p : net->named_parameters()) check(p.key(), p.value());
  for (const auto& b : net->named_buffers()) check(b.key(), b.value());
}

bool finished_model(const std::string& folder) { return fs::is_regular_file(fs::path(folder) / "finished.json"); }

Agent load_agent(const std::string& folder, const torch::Device& device) {
  const std::string config_file = (fs::path(folder) / "config.json").string();
  const std::string vocab_file = (fs::path(folder) / "vocab.txt").string();
  const std::string best_file = (fs::path(folder) / "best.pt").string();
  const nlohmann::json config = mic::base::read_json(config_file);
  if (!config.contains("model")) throw mic::base::InputError(config_file, "model", "missing; expected an object");
  Agent a;
  a.config = ModelConfig::from_json(config.at("model"), config_file);
  a.vocab = Vocabulary::parse(mic::base::read_text(vocab_file), a.config.oov_buckets);
  if (a.vocab.size() != a.config.vocab_size)
    throw mic::base::InputError(vocab_file, "", "holds " + std::to_string(a.vocab.size()) + " ids, the model expects " +
                                                     std::to_string(a.config.vocab_size));
  a.device = device;
  a.net = PolicyNet(a.config);
  if (!fs::is_regular_file(best_file))
    throw mic::base::InputError(best_file, "", "missing (not a finished checkpoint folder of `mic train`?)");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(best_file, device);
  } catch (const c10::Error& e) {
    throw mic::base::InputError(best_file, "", std::string("not a model checkpoint: ") + e.what_without_backtrace());
  }
  load_weights(a.net, archive, best_file);
  const std::string decision_file = (fs::path(folder) / "decision.json").string();
  if (!fs::is_regular_file(decision_file))
    throw mic::base::InputError(decision_file, "", "missing (a model of learned before 2.2.0, whose training chose no stop rule: retrain it)");
  a.stop = StopRule::from_json(mic::base::read_json(decision_file), decision_file);
  a.net->to(device);
  a.net->eval();
  return a;
}

}  // namespace mic_learned
