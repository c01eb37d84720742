// bench_learned: the learned policy's speeds on REVERIE (train + val_seen),
// perceiving through roasp-clip-labels with the annotated names (the costlier
// setting: more labels per node), HLI (W = W_I), an untrained model of the
// default size:
//   - teacher-forced decisions/s (rollouts along the teacher, features only),
//   - optimiser updates/s (collate, forward, backward, AdamW; each phase's
//     ms) for batches of decisions from scattered episodes (a plain
//     shuffle) and for the trainer's batches of whole episodes (W encoded
//     once per episode); BENCH_LEARNED_TRACE=file writes a libtorch profile
//     (chrome://tracing) of 10 scattered updates,
//   - decisions/s acting one decision at a time (as `mic run` calls act()),
//     with the C++ model and with its TorchScript export (a ratio),
//   - greedy rollout episodes/s in batches of 128 (validation) and DAgger
//     rollout episodes/s (batches of 64, sampling).
//   bench_learned [--threads N] [--episodes N] [--updates N]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <tuple>

#include <torch/csrc/autograd/profiler_legacy.h>
#include <yaml-cpp/yaml.h>

#include "agent.hpp"
#include "export.hpp"
#include "mic/learned_inputs/batch.hpp"
#include "dataset.hpp"
#include "mic/reverie/codebook.hpp"
#include "plugins/registry.hpp"
#include "training/training_world.hpp"
#include "world/objects.hpp"

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

class BenchContext : public mic::PluginContext {
 public:
  std::string data_path(const std::string& path) const override { return std::string(MIC_BENCH_DATA) + "/" + path; }
  std::string cache_dir() const override { return "/tmp"; }
  std::uint64_t seed() const override { return 0; }
  int max_actions() const override { return 15; }
  std::string model_dir() const override { return ""; }
  std::shared_ptr<mic::LanguageModel> language_model() override { throw std::runtime_error("none"); }
  std::shared_ptr<mic::DemoSelector> demo_selector() override { throw std::runtime_error("none"); }
  const mic::Oracle* oracle() const override { return nullptr; }
  const mic::Annotations* annotations() const override { return nullptr; }
};

int arg(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], name) == 0) return std::atoi(argv[i + 1]);
  return fallback;
}
}  // namespace

int main(int argc, char** argv) {
  const int threads = arg(argc, argv, "--threads", 2), episodes = arg(argc, argv, "--episodes", 1000);
  const int updates = arg(argc, argv, "--updates", 100);
  torch::set_num_threads(threads);
  auto world = mic::core::World::load(mic::core::DataPaths::under(MIC_BENCH_DATA), {"train", "val_seen"});
  mic::core::IndexAnnotations names(world->objects());
  mic::core::PluginRegistry registry;
  const std::string reason = registry.add_library(std::string(MIC_BENCH_PLUGIN_DIR) + "/mic_perceiver_roasp_clip_labels.so");
  if (!reason.empty()) throw std::runtime_error(reason);
  BenchContext ctx;
  const auto& info = registry.find(mic::PluginKind::Perceiver, "roasp-clip-labels");
  auto perceiver = registry.create<mic::Perceiver>("roasp-clip-labels", mic::core::validate_params(info.descriptor, YAML::Node(), "bench"), ctx);
  mic::core::TrainingOptions o;
  o.checkpoint_dir = "/tmp/bench_learned_model";
  o.config_json = "{}";
  o.log = [](const std::string&) {};
  mic::core::CellTrainingWorld training(world, [] { return mic::core::PlannerChain{}; }, perceiver, o);

  mic_learned::Agent agent;
  std::map<std::string, int> counts;
  std::vector<std::string> ids = training.episodes("train");
  ids.resize(std::min<size_t>(ids.size(), episodes));
  mic_learned::count_training_words(training, "train", ids, &names, counts);
  agent.vocab = mic_learned::Vocabulary::build(counts, 2, 64);
  agent.config.vocab_size = agent.vocab.size();
  torch::manual_seed(0);
  agent.net = mic_learned::PolicyNet(agent.config);
  mic_learned::RolloutSpec spec;
  const mic_support::ObjectLexicon lexicon(
      mic_support::ObjectCodebook::load(std::string(MIC_BENCH_DATA) + "/" + mic_support::kObjectCodebookFile).class_names());
  spec.sources = {&names, &lexicon};
  std::mt19937_64 rng(0);
  std::vector<std::vector<int>> traces;
  std::vector<mic_learned::Decision> data;

  auto t = Clock::now();
  mic_learned::collect(training, agent, "train", ids, spec, 64, rng, traces, data);
  std::printf("teacher-forced: %zu decisions from %zu episodes, %.0f decisions/s\n", data.size(), ids.size(),
              data.size() / since(t));

  torch::optim::AdamW opt(agent.net->parameters(), torch::optim::AdamWOptions(5e-4));
  agent.net->train();
  // Per-phase times of an update, for batches drawn from `order`.
  struct Phases {
    double collate = 0, forward = 0, backward = 0, step = 0, texts = 0;
  };
  auto one_update = [&](const std::vector<size_t>& order, int u, int size, Phases& ph) {
    std::vector<const mic_learned::StepInput*> batch;
    std::vector<int64_t> labels;
    for (int i = 0; i < size; ++i) {
      const auto& d = data[order[(static_cast<size_t>(u) * size + i) % order.size()]];
      batch.push_back(&d.input);
      labels.push_back(d.action);
    }
    auto p = Clock::now();
    const mic_learned::Batch b = mic_learned::collate(batch, agent.device);
    ph.texts += b.text.size(0);
    ph.collate += since(p), p = Clock::now();
    const mic_learned::Scores s = agent.net->forward(b);
    torch::Tensor loss = torch::nll_loss(torch::log_softmax(s.actions, 1), torch::tensor(labels));
    ph.forward += since(p), p = Clock::now();
    opt.zero_grad();
    loss.backward();
    ph.backward += since(p), p = Clock::now();
    opt.step();
    ph.step += since(p);
  };
  // "scattered": every decision of a batch from another episode (a plain
  // shuffle, the trainer before episode batches); "by episode": the
  // trainer's episode_order (W encoded once per episode of the batch).
  std::vector<size_t> scattered(data.size());
  for (size_t i = 0; i < scattered.size(); ++i) scattered[i] = i * 7919 % data.size();
  std::mt19937_64 order_rng(0);
  const std::vector<size_t> by_episode = mic_learned::episode_order(data, order_rng);
  for (const auto& [name, order, size] : {std::tuple<const char*, const std::vector<size_t>*, int>{"scattered", &scattered, 32},
                                           {"by episode", &by_episode, 32},
                                           {"by episode", &by_episode, 64}}) {
    Phases ph;
    t = Clock::now();
    for (int u = 0; u < updates; ++u) one_update(*order, u, size, ph);
    const double wall = since(t);
    std::printf("updates (batch %d, %s): %.2f updates/s, %.0f decisions/s, %.1f texts per batch\n", size, name,
                updates / wall, size * updates / wall, ph.texts / updates);
    std::printf("  per update: collate %.1f ms, forward+loss %.1f ms, zero_grad+backward %.1f ms, AdamW step %.1f ms\n",
                1e3 * ph.collate / updates, 1e3 * ph.forward / updates, 1e3 * ph.backward / updates,
                1e3 * ph.step / updates);
  }
  if (const char* trace = std::getenv("BENCH_LEARNED_TRACE")) {  // a chrome://tracing file of 10 scattered updates
    Phases ph;
    torch::autograd::profiler::RecordProfile guard(trace);
    for (int u = 0; u < 10; ++u) one_update(scattered, u, 32, ph);
  }

  agent.net->eval();
  torch::NoGradGuard no_grad;
  // One decision at a time with the C++ model and with its TorchScript export
  // (mic-learned-export, as policy/torchscript runs it), interleaved in
  // blocks so that a change of load hits both alike.
  torch::jit::Module exported = mic_learned::to_torchscript(agent, {"annotations", mic_support::kObjectCodebookFile});
  const size_t singles = std::min<size_t>(data.size(), 2000), block = 250;
  double cpp_seconds = 0, exported_seconds = 0;
  for (size_t begin = 0; begin < singles; begin += block) {
    const size_t end = std::min(singles, begin + block);
    t = Clock::now();
    for (size_t i = begin; i < end; ++i) agent.net->forward(mic_learned::collate({&data[i].input}, agent.device));
    cpp_seconds += since(t);
    t = Clock::now();
    for (size_t i = begin; i < end; ++i) {
      mic_learned::Batch b = mic_learned::collate({&data[i].input}, agent.device);
      exported.forward({mic_learned::as_dict(b)});
    }
    exported_seconds += since(t);
  }
  std::printf("acting one decision at a time: %.0f decisions/s\n", singles / cpp_seconds);
  std::printf("  the TorchScript export: %.0f decisions/s (%.2fx the C++ model)\n", singles / exported_seconds,
              cpp_seconds / exported_seconds);

  std::vector<std::string> val = training.episodes("val_seen");
  t = Clock::now();
  mic_learned::validate(training, agent, "val_seen", val, spec, 128, mic_learned::StopRule{0.5});
  std::printf("greedy rollouts (batches of 128): %.1f episodes/s over %zu val_seen episodes\n", val.size() / since(t), val.size());
  spec.mode = mic_learned::RolloutMode::Policy;
  std::vector<mic_learned::Decision> dagger;
  t = Clock::now();
  mic_learned::collect(training, agent, "train", ids, spec, 64, rng, traces, dagger);
  std::printf("DAgger rollouts (batches of 64, sample_prob 1): %.1f episodes/s, %zu decisions\n", ids.size() / since(t),
              dagger.size());
  return 0;
}
