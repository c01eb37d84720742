// train_agent: teacher-forced decisions built once, then rounds of many
// shuffled mini-batch updates (AdamW, warm-up, cosine decay), each later
// round first adding DAgger rollouts of the current policy; validation on
// val_seen and the scan-disjoint train slice after every round.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "agent.hpp"
#include "mic/learned_inputs/batch.hpp"
#include "dataset.hpp"
#include "mic/base/io.hpp"
#include "mic/base/hash.hpp"
#include "mic/base/metrics_json.hpp"
#include "mic/formats/npy.hpp"
#include "mic/torch_device/device.hpp"

namespace mic_learned {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
std::string in(const std::string& folder, const char* file) { return (fs::path(folder) / file).string(); }

void save_archive(torch::serialize::OutputArchive& archive, const std::string& path) {
  std::ostringstream bytes;
  archive.save_to(bytes);
  mic::base::write_atomic(path, bytes.str());
}

// Rows of GloVe for the words it knows; the others keep their random start.
int init_glove(PolicyNet& net, const Vocabulary& vocab, const std::string& npy, const std::string& vocab_file) {
  const mic_support::MatrixRF vectors = mic_support::read_npy_float(npy);
  const Vocabulary glove = Vocabulary::parse(mic::base::read_text(vocab_file), 1);
  if (vectors.rows() != static_cast<long>(glove.words().size()) || vectors.cols() != net->config().word_dim)
    throw mic::base::InputError(npy, "shape", "expected " + std::to_string(glove.words().size()) + " x " +
                                                   std::to_string(net->config().word_dim) + " (one row per word of " +
                                                   vocab_file + ")");
  torch::NoGradGuard no_grad;
  torch::Tensor table = net->word_table();
  int found = 0;
  for (size_t i = 0; i < glove.words().size(); ++i) {
    const int id = vocab.id(glove.words()[i]);
    if (id >= Vocabulary::kFirstWord + static_cast<int>(vocab.words().size())) continue;  // a hash bucket
    table[id].copy_(torch::from_blob(const_cast<float*>(vectors.row(i).data()), {vectors.cols()}).to(table.device()));
    ++found;
  }
  return found;
}

std::vector<std::string> spread(const std::vector<std::string>& ids, int count) {
  if (count <= 0 || static_cast<size_t>(count) >= ids.size()) return ids;
  std::vector<std::string> out;
  for (int i = 0; i < count; ++i) out.push_back(ids[i * ids.size() / count]);
  return out;
}

std::uint64_t round_seed(std::uint64_t seed, int round, const char* what) {
  return mic::fnv1a(std::string(what) + "/" + std::to_string(round), mic::kFnv1aOffset ^ seed);
}

// Warm-up to `lr`, then a cosine decay to lr / 10 at `total` steps.
double lr_at(const TrainingParams& p, int64_t step, int64_t total) {
  if (step < p.warmup) return p.lr * static_cast<double>(step + 1) / p.warmup;
  const double t = total > p.warmup ? std::min(1.0, double(step - p.warmup) / double(total - p.warmup)) : 1.0;
  return p.lr * (0.1 + 0.9 * 0.5 * (1 + std::cos(3.14159265358979323846 * t)));
}

struct Losses {
  double action = 0, object = 0, progress = 0;
  int steps = 0;
  double first_tenth = 0, last_tenth = 0;  // mean action loss of the round's first and last 10% of updates
};

// What last.pt holds besides the model and the optimiser.
// Supervised splits besides "train" that the cell may fill (mic/training.hpp).
constexpr const char* kExtraSplits[] = {"train_synthetic", "train_r2r"};

struct Progress {
  int round = 0;  // rounds finished
  int64_t step = 0;
  double best = -1;
  int stale = 0;  // rounds since `best` improved
};

class Trainer {
 public:
  Trainer(mic::TrainingWorld& world, const TrainingParams& p, Agent& a, FeatureSources sources)
      : world_(world), p_(p), a_(a), folder_(world.checkpoint_dir()) {
    spec_.max_actions = p.max_actions;
    spec_.sources = sources;
    spec_.sample_prob = p.sample_prob;
    spec_.stop_where_visible = p.teacher_stop == "visible";
    optimizer_ = std::make_unique<torch::optim::AdamW>(
        a.net->parameters(), torch::optim::AdamWOptions(p.lr).weight_decay(p.weight_decay));
  }

  void run(const std::vector<std::string>& train_ids, Progress progress, nlohmann::json history);
  void resume_state(Progress& progress);
  void choose_stop_rule();

 private:
  Losses update(const std::vector<Decision>& data, int round, int64_t& step, int64_t total);
  torch::Tensor loss(const std::vector<const Decision*>& batch, Losses& sums);
  void rebuild(const std::vector<std::string>& train_ids, int rounds);
  void dagger(const std::vector<std::string>& train_ids, int round);
  void save(const Progress& progress, bool improved, const nlohmann::json& history);

  mic::TrainingWorld& world_;
  const TrainingParams& p_;
  Agent& a_;
  std::string folder_;
  RolloutSpec spec_;
  std::unique_ptr<torch::optim::AdamW> optimizer_;
  std::vector<Decision> data_;
  nlohmann::json traces_ = nlohmann::json::array();  // per DAgger round: {ids, traces}
  double rollout_eps_per_s_ = 0;
};

torch::Tensor Trainer::loss(const std::vector<const Decision*>& batch, Losses& sums) {
  std::vector<const StepInput*> inputs;
  std::vector<int64_t> labels, object_rows, object_labels;
  std::vector<float> progress;
  for (size_t i = 0; i < batch.size(); ++i) {
    inputs.push_back(&batch[i]->input);
    labels.push_back(batch[i]->action);
    progress.push_back(batch[i]->progress);
    if (batch[i]->object >= 0) object_rows.push_back(static_cast<int64_t>(i)), object_labels.push_back(batch[i]->object);
  }
  const Scores s = a_.net->forward(collate(inputs, a_.device));
  const auto longs = torch::TensorOptions().dtype(torch::kLong);
  torch::Tensor action = torch::nll_loss(torch::log_softmax(s.actions, 1), torch::tensor(labels, longs).to(a_.device));
  torch::Tensor prog = torch::smooth_l1_loss(s.progress, torch::tensor(progress).to(a_.device));
  torch::Tensor total = action + p_.progress_weight * prog;
  sums.action += action.item<double>();
  sums.progress += prog.item<double>();
  if (!object_rows.empty()) {
    // Only rows with the target in view: a row with no objects is all -inf.
    torch::Tensor rows = s.objects.index_select(0, torch::tensor(object_rows, longs).to(a_.device));
    torch::Tensor object = torch::nll_loss(torch::log_softmax(rows, 1), torch::tensor(object_labels, longs).to(a_.device));
    total = total + p_.grounding_weight * object;
    sums.object += object.item<double>();
  }
  ++sums.steps;
  return total;
}

Losses Trainer::update(const std::vector<Decision>& data, int round, int64_t& step, int64_t total) {
  torch::manual_seed(round_seed(world_.seed(), round, "dropout"));
  std::mt19937_64 rng(round_seed(world_.seed(), round, "shuffle"));
  std::vector<size_t> order;
  size_t at = 0;
  Losses sums;
  a_.net->train();
  const auto started = Clock::now();
  const std::clock_t cpu_started = std::clock();
  double forward_s = 0;
  for (int u = 0; u < p_.updates; ++u, ++step) {
    if (at + p_.batch_size > order.size()) order = episode_order(data, rng), at = 0;
    std::vector<const Decision*> batch;
    for (int i = 0; i < p_.batch_size && at < order.size(); ++i) batch.push_back(&data[order[at++]]);
    for (auto& g : optimizer_->param_groups())
      static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr_at(p_, step, total));
    const auto t0 = Clock::now();
    const double before = sums.action;
    torch::Tensor l = loss(batch, sums);
    forward_s += seconds_since(t0);
    const int tenth = std::max(1, p_.updates / 10);
    if (u < tenth) sums.first_tenth += (sums.action - before) / tenth;
    if (u >= p_.updates - tenth) sums.last_tenth += (sums.action - before) / tenth;
    optimizer_->zero_grad();
    l.backward();
    torch::nn::utils::clip_grad_norm_(a_.net->parameters(), p_.grad_clip);
    optimizer_->step();
    if ((u + 1) % 200 == 0)
      world_.log("learned: round " + std::to_string(round) + " update " + std::to_string(u + 1) + "/" +
                 std::to_string(p_.updates) + " action loss " + std::to_string(sums.action / sums.steps) + " (" +
                 std::to_string((u + 1) / seconds_since(started)) + " updates/s; per update " +
                 std::to_string(1000 * forward_s / (u + 1)) + " ms collate+forward, " +
                 std::to_string(1000.0 * (std::clock() - cpu_started) / CLOCKS_PER_SEC / (u + 1)) + " ms CPU)");
  }
  return sums;
}

// The teacher-forced decisions, plus the DAgger rollouts of rounds
// 1..rounds-1 replayed from traces.json (a run resumed after `rounds` rounds).
void Trainer::rebuild(const std::vector<std::string>& train_ids, int rounds) {
  const auto started = Clock::now();
  std::mt19937_64 unused(0);
  std::vector<std::vector<int>> none;
  RolloutSpec teacher = spec_;
  teacher.mode = RolloutMode::Teacher;
  collect(world_, a_, "train", train_ids, teacher, 64, unused, none, data_);
  // The cell's extra episodes (`training: {synthetic_per_path, r2r_per_path}`; none by
  // default) are teacher-forced data only: DAgger rolls out REVERIE's own.
  std::string extra;
  for (const char* split : kExtraSplits) {
    const std::vector<std::string> ids = world_.episodes(split);
    collect(world_, a_, split, ids, teacher, 64, unused, none, data_);
    extra += ", " + std::to_string(ids.size()) + " of " + split;
  }
  world_.log("learned: " + std::to_string(data_.size()) + " teacher-forced decisions from " +
             std::to_string(train_ids.size()) + " episodes" + extra + " in " + std::to_string(seconds_since(started)) + " s");
  const int dagger_rounds = rounds - 1;  // round 0 is teacher forcing only
  if (dagger_rounds <= 0) return;
  const std::string file = in(folder_, "traces.json");
  traces_ = mic::base::read_json(file);
  if (!traces_.is_array() || traces_.size() < static_cast<size_t>(dagger_rounds))
    throw mic::base::InputError(file, "", "expected the traces of " + std::to_string(dagger_rounds) + " DAgger rounds");
  traces_.erase(traces_.begin() + dagger_rounds, traces_.end());
  RolloutSpec replay = spec_;
  replay.mode = RolloutMode::Replay;
  for (const auto& r : traces_) {
    std::vector<std::vector<int>> traces = r.at("traces").get<std::vector<std::vector<int>>>();
    collect(world_, a_, "train", r.at("ids").get<std::vector<std::string>>(), replay, 64, unused, traces, data_);
  }
  world_.log("learned: replayed " + std::to_string(dagger_rounds) + " DAgger rounds: " + std::to_string(data_.size()) + " decisions");
}

void Trainer::dagger(const std::vector<std::string>& train_ids, int round) {
  std::mt19937_64 rng(round_seed(world_.seed(), round, "dagger"));
  std::vector<std::string> ids = train_ids;
  std::shuffle(ids.begin(), ids.end(), rng);
  if (p_.dagger_episodes > 0 && static_cast<size_t>(p_.dagger_episodes) < ids.size()) ids.resize(p_.dagger_episodes);
  std::vector<std::vector<int>> traces;
  RolloutSpec policy = spec_;
  policy.mode = RolloutMode::Policy;
  const size_t before = data_.size();
  const auto started = Clock::now();
  a_.net->eval();
  collect(world_, a_, "train", ids, policy, 64, rng, traces, data_);
  const double secs = seconds_since(started);
  rollout_eps_per_s_ = ids.size() / std::max(1e-9, secs);
  traces_.push_back({{"round", round}, {"ids", ids}, {"traces", traces}});
  world_.log("learned: round " + std::to_string(round) + " DAgger: " + std::to_string(data_.size() - before) +
             " decisions from " + std::to_string(ids.size()) + " rollouts in " + std::to_string(secs) + " s");
}

void Trainer::save(const Progress& progress, bool improved, const nlohmann::json& history) {
  if (improved) {
    torch::serialize::OutputArchive out;
    a_.net->save(out);
    save_archive(out, in(folder_, "best.pt"));
  }
  mic::base::write_atomic(in(folder_, "traces.json"), traces_.dump() + "\n");
  mic::base::write_atomic(in(folder_, "history.json"), history.dump(2) + "\n");
  torch::serialize::OutputArchive last, net_part, optim_part;
  a_.net->save(net_part);
  optimizer_->save(optim_part);
  last.write("model", net_part);
  last.write("optimizer", optim_part);
  last.write("round", torch::tensor(static_cast<int64_t>(progress.round)));
  last.write("step", torch::tensor(progress.step));
  last.write("best", torch::tensor(progress.best, torch::kDouble));
  last.write("stale", torch::tensor(static_cast<int64_t>(progress.stale)));
  save_archive(last, in(folder_, "last.pt"));  // last: it marks the round as finished
}

void Trainer::resume_state(Progress& progress) {
  const std::string file = in(folder_, "last.pt");
  if (!fs::is_regular_file(file)) return;
  torch::serialize::InputArchive last, net_part, optim_part;
  try {
    last.load_from(file, a_.device);
    last.read("model", net_part);
    last.read("optimizer", optim_part);
    load_weights(a_.net, net_part, file);
    optimizer_->load(optim_part);
  } catch (const c10::Error& e) {
    throw mic::base::InputError(file, "", std::string("not a checkpoint of this model: ") + e.what_without_backtrace());
  }
  torch::Tensor round, step, best, stale;
  last.read("round", round);
  last.read("step", step);
  last.read("best", best);
  last.read("stale", stale);
  progress.round = static_cast<int>(round.item<int64_t>());
  progress.step = step.item<int64_t>();
  progress.best = best.item<double>();
  progress.stale = static_cast<int>(stale.item<int64_t>());
  world_.log("learned: resuming " + folder_ + " after round " + std::to_string(progress.round));
}

void Trainer::run(const std::vector<std::string>& train_ids, Progress progress, nlohmann::json history) {
  const auto session = Clock::now();
  rebuild(train_ids, progress.round);
  const int64_t total = static_cast<int64_t>(p_.rounds) * p_.updates;
  double longest_round = 0;
  for (int round = progress.round; round < p_.rounds; ++round) {
    if (p_.patience > 0 && progress.stale >= p_.patience) {
      world_.log("learned: early stop: no better " + p_.select_on + " SPL for " + std::to_string(progress.stale) + " rounds");
      break;
    }
    if (p_.budget_minutes > 0 && longest_round > 0 && seconds_since(session) + longest_round > 60 * p_.budget_minutes) {
      world_.log("learned: stopping before round " + std::to_string(round + 1) + ": it would end past budget_minutes " +
                 std::to_string(p_.budget_minutes));
      break;
    }
    const auto started = Clock::now();
    if (round > 0) dagger(train_ids, round);
    const auto train_start = Clock::now();
    const Losses l = update(data_, round, progress.step, total);
    const double train_secs = seconds_since(train_start);
    nlohmann::json record = {{"round", round},
                             {"decisions", data_.size()},
                             {"updates", progress.step},
                             {"action_loss", l.action / std::max(1, l.steps)},
                             {"action_loss_first_tenth", l.first_tenth},
                             {"action_loss_last_tenth", l.last_tenth},
                             {"object_loss", l.object / std::max(1, l.steps)},
                             {"progress_loss", l.progress / std::max(1, l.steps)},
                             {"updates_per_s", p_.updates / std::max(1e-9, train_secs)},
                             {"rollout_episodes_per_s", round > 0 ? rollout_eps_per_s_ : 0.0}};
    std::string line = "learned: round " + std::to_string(round + 1) + "/" + std::to_string(p_.rounds) + " action loss " +
                       std::to_string(record["action_loss"].get<double>());
    a_.net->eval();
    double score = -1;
    for (const char* split : {"train_heldout", "val_seen"}) {
      const std::vector<std::string> ids = spread(world_.episodes(split), p_.val_episodes);
      if (ids.empty()) continue;
      const mic::NavMetrics m = validate(world_, a_, split, ids, spec_, 128, StopRule{kRoundStopThreshold});
      record[split] = mic::base::scored_metrics_json(m);
      line += std::string(" | ") + split + " SR " + std::to_string(100 * m.sr) + " SPL " + std::to_string(100 * m.spl) +
              " RGS " + std::to_string(100 * m.rgs);
      if (p_.select_on == split) score = m.spl;
    }
    const bool improved = score > progress.best || !fs::is_regular_file(in(folder_, "best.pt"));
    progress.stale = improved ? 0 : progress.stale + 1;
    progress.best = std::max(progress.best, score);
    progress.round = round + 1;
    record["best"] = improved;
    record["seconds"] = seconds_since(started);
    longest_round = std::max(longest_round, record["seconds"].get<double>());
    history.push_back(record);
    save(progress, improved, history);
    world_.log(line + (improved ? " (best)" : ""));
  }
}

// The stop rule of the selected model (best.pt): each candidate threshold
// (kStopThresholds, 0 = argmax) on the select_on split, the best SPL wins
// (ties: the first). The rounds above are validated at kRoundStopThreshold.
void Trainer::choose_stop_rule() {
  torch::serialize::InputArchive archive;
  archive.load_from(in(folder_, "best.pt"), a_.device);
  load_weights(a_.net, archive, in(folder_, "best.pt"));
  a_.net->eval();
  const std::vector<std::string> ids = spread(world_.episodes(p_.select_on), p_.val_episodes);
  const auto number = [](double v) {
    std::ostringstream out;
    out.precision(3);
    out << v;
    return out.str();
  };
  nlohmann::json sweep = nlohmann::json::array();
  StopRule chosen;
  double best_spl = -1;
  std::string line = "learned: stop threshold on " + std::to_string(ids.size()) + " " + p_.select_on +
                     " episodes (0 = argmax), SPL:";
  for (const double t : kStopThresholds) {
    if (ids.empty()) break;
    const mic::NavMetrics m = validate(world_, a_, p_.select_on, ids, spec_, 128, StopRule{t});
    nlohmann::json record = mic::base::scored_metrics_json(m);
    record["stop_threshold"] = t;
    sweep.push_back(record);
    line += " " + number(t) + ": " + number(100 * m.spl);
    if (m.spl > best_spl) {
      best_spl = m.spl;
      chosen.threshold = t;
    }
  }
  if (ids.empty()) line += " no episodes, argmax kept";
  nlohmann::json decision = chosen.to_json();
  decision["select_on"] = p_.select_on;
  decision["sweep"] = sweep;
  mic::base::write_atomic(in(folder_, "decision.json"), decision.dump(2) + "\n");
  world_.log(line + " -> " + number(chosen.threshold));
}

}  // namespace

Agent train_agent(mic::TrainingWorld& world, const ModelConfig& model, const TrainingParams& p,
                  FeatureSources sources) {
  const auto started = Clock::now();
  torch::set_num_threads(std::max(1, world.threads()));
  const std::string folder = world.checkpoint_dir();
  Agent a;
  a.device = mic::torch_device::pick(world.device(), "learned");
  a.config = model;
  const std::vector<std::string> train_ids = spread(world.episodes("train"), p.train_episodes);

  // Resume only a run of the same config; anything else would mix two models.
  const bool resuming = fs::is_regular_file(in(folder, "config.json"));
  if (resuming) {
    const nlohmann::json config = mic::base::read_json(in(folder, "config.json"));
    if (config.value("config_hash", "") != world.config_hash())
      throw std::runtime_error(folder + " holds a model of another training config (hash " +
                               config.value("config_hash", "?") + ", this config " + world.config_hash() +
                               "); choose another output folder or delete it");
    a.config = ModelConfig::from_json(config.at("model"), in(folder, "config.json"));
    a.vocab = Vocabulary::parse(mic::base::read_text(in(folder, "vocab.txt")), a.config.oov_buckets);
  } else {
    std::map<std::string, int> counts;
    count_training_words(world, "train", train_ids, sources.names, counts);
    for (const char* split : kExtraSplits) count_training_words(world, split, world.episodes(split), sources.names, counts);
    a.vocab = Vocabulary::build(counts, p.min_count, a.config.oov_buckets);
    a.config.vocab_size = a.vocab.size();
    world.log("learned: vocabulary of " + std::to_string(a.vocab.words().size()) + " words from " +
              std::to_string(train_ids.size()) + " training episodes");
  }
  torch::manual_seed(world.seed());
  a.net = PolicyNet(a.config);
  // A run killed before its first checkpoint starts over, from GloVe as a
  // fresh one (config.json alone is no checkpoint).
  if (!fs::is_regular_file(in(folder, "last.pt")) && !p.glove_npy.empty()) {
    const int found = init_glove(a.net, a.vocab, p.glove_npy, p.glove_vocab);
    world.log("learned: GloVe initialised " + std::to_string(found) + " of " + std::to_string(a.vocab.words().size()) + " words");
  }
  a.net->to(a.device);
  Trainer trainer(world, p, a, sources);
  Progress progress;
  nlohmann::json history = nlohmann::json::array();
  if (resuming) {
    trainer.resume_state(progress);
    if (fs::is_regular_file(in(folder, "history.json"))) history = mic::base::read_json(in(folder, "history.json"));
    if (history.is_array() && history.size() > static_cast<size_t>(progress.round))  // written before last.pt
      history.erase(history.begin() + progress.round, history.end());
  } else {
    const nlohmann::json config = {{"config_hash", world.config_hash()},
                                   {"config", nlohmann::json::parse(world.config_json())},
                                   {"model", a.config.to_json()},
                                   {"training", p.to_json()}};
    mic::base::write_atomic(in(folder, "vocab.txt"), a.vocab.to_text());
    mic::base::write_atomic(in(folder, "config.json"), config.dump(2) + "\n");
  }
  trainer.run(train_ids, progress, history);
  if (!fs::is_regular_file(in(folder, "best.pt"))) {  // rounds: 0 keeps the initial model
    torch::serialize::OutputArchive out;
    a.net->save(out);
    save_archive(out, in(folder, "best.pt"));
  }
  trainer.choose_stop_rule();
  const double minutes = seconds_since(started) / 60;
  mic::base::write_atomic(in(folder, "finished.json"), nlohmann::json({{"minutes_this_session", minutes}}).dump() + "\n");
  world.log("learned: training done in " + std::to_string(minutes) + " min");
  return load_agent(folder, a.device);
}

}  // namespace mic_learned
