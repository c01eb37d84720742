#include "trainer.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <sstream>

#include "checkpoint.hpp"
#include "mic/base/evenly_spaced.hpp"
#include "mic/base/hash.hpp"
#include "mic/base/io.hpp"
#include "mic/base/metrics_json.hpp"
#include "train_rollout.hpp"

namespace mic_duet {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
std::string in(const std::string& folder, const std::string& file) { return (fs::path(folder) / file).string(); }

std::uint64_t mix(std::uint64_t seed, std::int64_t iteration, const char* what) {
  return mic::fnv1a(std::string(what) + "/" + std::to_string(iteration), mic::kFnv1aOffset ^ seed);
}

// DUET's ReverieObjectNavBatch._next_minibatch over the shuffled training
// ids: consecutive slices; at the end, a reshuffle and the rest from its start.
class Minibatches {
 public:
  Minibatches(std::vector<std::string> ids, std::uint64_t seed, int size) : ids_(std::move(ids)), rng_(seed), size_(size) {
    if (ids_.empty()) throw std::runtime_error("duet: the training split holds no episode");
    std::shuffle(ids_.begin(), ids_.end(), rng_);
  }
  std::vector<std::string> next() {
    ++drawn_;
    std::vector<std::string> batch;
    for (; batch.size() < static_cast<std::size_t>(size_) && ix_ < ids_.size(); ++ix_) batch.push_back(ids_[ix_]);
    if (batch.size() < static_cast<std::size_t>(size_)) {
      std::shuffle(ids_.begin(), ids_.end(), rng_);
      for (ix_ = 0; batch.size() < static_cast<std::size_t>(size_); ++ix_) batch.push_back(ids_[ix_ % ids_.size()]);
    }
    return batch;
  }
  std::int64_t drawn() const { return drawn_; }

 private:
  std::vector<std::string> ids_;
  std::mt19937_64 rng_;
  int size_;
  std::size_t ix_ = 0;
  std::int64_t drawn_ = 0;
};

struct Progress {
  std::int64_t iter = 0, drawn = 0, best_iter = -1;
  double best = -1;  // SPL (%) of best.safetensors on the selection split
};

class FineTuner {
 public:
  FineTuner(mic::TrainingWorld& world, TrainerParts parts, const FineTuning& p)
      : world_(world), parts_(std::move(parts)), p_(p), folder_(world.checkpoint_dir()),
        device_(parts_.device),
        batches_(world.episodes("train"), mix(world.seed(), 0, "order"), p.batch_size) {
    parts_.model->to(device_);
    train_agent_ = parts_.agent;
    train_agent_.feat_dropout = p.feat_dropout;
    optimizer_ = std::make_unique<torch::optim::AdamW>(
        parts_.model->parameters(), torch::optim::AdamWOptions(p.lr).weight_decay(p.weight_decay));
  }
  void run();

 private:
  void seeded_initialisation();
  void iteration(std::int64_t it, nlohmann::json& interval);
  double validate(nlohmann::json& record);
  bool resume(Progress& progress, nlohmann::json& history);
  void save(const Progress& progress, const nlohmann::json& history);

  mic::TrainingWorld& world_;
  TrainerParts parts_;
  const FineTuning& p_;
  std::string folder_;
  torch::Device device_;
  AgentOptions train_agent_;
  Minibatches batches_;
  std::unique_ptr<torch::optim::AdamW> optimizer_;
};

// DUET's random initialisation (no --bert_ckpt_file), drawn from the cell's
// seed as DUET seeds torch before building the model: the same weights
// whenever the same cell is trained.
void FineTuner::seeded_initialisation() {
  torch::manual_seed(mix(world_.seed(), 0, "init"));
  GlocalTextPathNavCMT fresh(parts_.model->config());
  torch::NoGradGuard no_grad;
  const auto from = fresh->named_parameters();
  for (auto& p : parts_.model->named_parameters()) p.value().copy_(from[p.key()]);
  const auto buffers = fresh->named_buffers();
  for (auto& b : parts_.model->named_buffers()) b.value().copy_(buffers[b.key()]);
}

// One of DUET's iterations: the rollouts of train_alg, one backward, a clipped step.
void FineTuner::iteration(std::int64_t it, nlohmann::json& interval) {
  torch::manual_seed(mix(world_.seed(), it, "torch"));
  std::mt19937_64 rng(mix(world_.seed(), it, "explore"));
  parts_.model->train();
  optimizer_->zero_grad();
  RolloutSettings teacher;
  teacher.feedback = Feedback::Teacher;
  teacher.supervised = true;
  teacher.loss_nav_3 = p_.loss_nav_3;
  std::vector<RolloutSettings> rollouts;
  if (p_.train_alg == "imitation") {
    rollouts.push_back(teacher);
  } else {
    teacher.weight = p_.ml_weight;
    if (p_.ml_weight != 0) rollouts.push_back(teacher);
    RolloutSettings dagger = teacher;
    dagger.feedback = parse_feedback(p_.dagger_sample, "dagger_sample");
    dagger.expl_max_ratio = p_.expl_max_ratio;
    dagger.weight = 1.0;
    rollouts.push_back(dagger);
  }
  torch::Tensor loss = torch::zeros({}, torch::TensorOptions().device(device_));
  for (const RolloutSettings& r : rollouts) {
    const std::vector<std::string> ids = batches_.next();
    if (interval["batch_ids"].is_null()) interval["batch_ids"] = ids;  // the interval's first batch, for parity checks
    BatchRun run = run_batch(world_, parts_, train_agent_, device_, "train", ids, r, rng);
    loss = loss + run.loss.ml + run.loss.og;
    interval["IL_loss"].push_back(run.loss.ml.item<double>());
    interval["OG_loss"].push_back(run.loss.og.item<double>());
  }
  interval["loss"].push_back(loss.item<double>());
  loss.backward();
  torch::nn::utils::clip_grad_norm_(parts_.model->parameters(), p_.grad_clip);
  optimizer_->step();
}

// SPL (%) on the selection split with argmax rollouts (DUET's validation).
double FineTuner::validate(nlohmann::json& record) {
  torch::NoGradGuard no_grad;
  parts_.model->eval();
  std::vector<std::string> ids = world_.episodes(p_.select_on);
  if (p_.val_episodes > 0 && static_cast<std::size_t>(p_.val_episodes) < ids.size()) {
    std::vector<std::string> some;
    for (std::size_t i : mic::base::evenly_spaced(ids.size(), static_cast<std::size_t>(p_.val_episodes))) some.push_back(ids[i]);
    ids = std::move(some);
  }
  std::mt19937_64 unused(0);
  RolloutSettings argmax;
  const std::size_t chunk = static_cast<std::size_t>(std::max(p_.batch_size, 8));
  mic::NavMetrics m;  // the means of the chunks' means, weighted by their episodes
  for (std::size_t at = 0; at < ids.size(); at += chunk) {
    const std::vector<std::string> part(ids.begin() + at, ids.begin() + std::min(ids.size(), at + chunk));
    const BatchRun run = run_batch(world_, parts_, parts_.agent, device_, p_.select_on, part, argmax, unused);
    std::vector<const mic::TrainingEpisode*> ended;
    for (const auto& e : run.episodes) ended.push_back(e.get());
    const mic::NavMetrics c = world_.score(p_.select_on, ended);
    const double n = static_cast<double>(c.episodes);
    m.tl += n * c.tl, m.osr += n * c.osr, m.sr += n * c.sr, m.spl += n * c.spl, m.rgs += n * c.rgs, m.rgspl += n * c.rgspl;
    m.episodes += c.episodes;
  }
  const double n = static_cast<double>(std::max<std::size_t>(1, m.episodes));
  m.tl /= n, m.osr /= n, m.sr /= n, m.spl /= n, m.rgs /= n, m.rgspl /= n;
  record[p_.select_on] = mic::base::scored_metrics_json(m);
  return 100 * m.spl;
}

void FineTuner::save(const Progress& progress, const nlohmann::json& history) {
  // Files named by the iteration, then progress.json naming them: an
  // interrupted save leaves the previous checkpoint intact.
  const std::string tag = std::to_string(progress.iter);
  save_weights(parts_.model, in(folder_, "last-" + tag + ".safetensors"));
  torch::serialize::OutputArchive optim;
  optimizer_->save(optim);
  std::ostringstream bytes;
  optim.save_to(bytes);
  mic::base::write_atomic(in(folder_, "last-" + tag + ".optimizer.pt"), bytes.str());
  mic::base::write_atomic(in(folder_, "history.json"), history.dump(2) + "\n");
  const nlohmann::json state = {{"iter", progress.iter},           {"drawn", progress.drawn},
                                {"best_spl", progress.best},       {"best_iter", progress.best_iter},
                                {"config_hash", world_.config_hash()}, {"weights", "last-" + tag + ".safetensors"},
                                {"optimizer", "last-" + tag + ".optimizer.pt"}};
  mic::base::write_atomic(in(folder_, "progress.json"), state.dump(2) + "\n");
  for (const auto& f : fs::directory_iterator(folder_)) {
    const std::string name = f.path().filename().string();
    if (name.rfind("last-", 0) == 0 && name.rfind("last-" + tag + ".", 0) != 0) fs::remove(f.path());
  }
}

bool FineTuner::resume(Progress& progress, nlohmann::json& history) {
  const std::string file = in(folder_, "progress.json");
  if (!fs::is_regular_file(file)) return false;
  const nlohmann::json state = mic::base::read_json(file);
  if (state.value("config_hash", "") != world_.config_hash())
    throw mic::base::InputError(file, "config_hash", "the folder holds a fine-tuning of another configuration (" +
                                                         state.value("config_hash", "") + "); use another folder");
  progress.iter = state.at("iter").get<std::int64_t>();
  progress.drawn = state.at("drawn").get<std::int64_t>();
  progress.best = state.at("best_spl").get<double>();
  progress.best_iter = state.at("best_iter").get<std::int64_t>();
  load_weights(parts_.model, in(folder_, state.at("weights").get<std::string>()));
  parts_.model->to(device_);
  torch::serialize::InputArchive optim;
  const std::string optim_file = in(folder_, state.at("optimizer").get<std::string>());
  try {
    optim.load_from(optim_file, device_);
    optimizer_->load(optim);
  } catch (const c10::Error& e) {
    throw mic::base::InputError(optim_file, "", std::string("not this model's optimiser state: ") + e.what_without_backtrace());
  }
  while (batches_.drawn() < progress.drawn) batches_.next();  // the same minibatches as an uninterrupted run
  history = mic::base::read_json(in(folder_, "history.json"));
  world_.log("duet: resuming " + folder_ + " after iteration " + std::to_string(progress.iter));
  return true;
}

void FineTuner::run() {
  const auto session = Clock::now();
  Progress progress;
  nlohmann::json history = nlohmann::json::array();
  if (!resume(progress, history)) {
    // init is read only here: a finished model's folder needs it no more.
    if (!p_.init.empty() && !fs::is_regular_file(p_.init))
      throw std::runtime_error("duet: parameter 'init': no such file: " + p_.init);
    if (!p_.init.empty()) load_weights(parts_.model, p_.init);
    else seeded_initialisation();
    parts_.model->to(device_);
    world_.log("duet: fine-tuning from " + (p_.init.empty() ? std::string("random weights") : p_.init) + " into " + folder_);
  }
  double longest = 0;
  while (progress.iter < p_.iters) {
    if (p_.budget_minutes > 0 && longest > 0 && seconds_since(session) + longest > 60 * p_.budget_minutes) {
      world_.log("duet: stopping at iteration " + std::to_string(progress.iter) + ": the next " +
                 std::to_string(p_.log_every) + " would end past budget_minutes");
      break;
    }
    const auto started = Clock::now();
    const std::int64_t n = std::min<std::int64_t>(p_.log_every, p_.iters - progress.iter);
    nlohmann::json record = {{"iter", progress.iter + n}};
    for (std::int64_t k = 0; k < n; ++k) iteration(progress.iter + k, record);
    progress.iter += n;
    progress.drawn = batches_.drawn();
    auto mean = [&](const char* key) {
      double s = 0;
      for (double x : record[key]) s += x;
      return s / std::max<std::size_t>(1, record[key].size());
    };
    record["loss_mean"] = mean("loss");
    record["IL_loss_mean"] = mean("IL_loss");
    record["OG_loss_mean"] = mean("OG_loss");
    const double spl = validate(record);
    const bool improved = spl >= progress.best;  // DUET keeps the later of equal scores
    if (improved) {
      progress.best = spl, progress.best_iter = progress.iter;
      save_weights(parts_.model, in(folder_, "best.safetensors"));
    }
    record["seconds"] = seconds_since(started);
    history.push_back(record);
    save(progress, history);
    longest = std::max(longest, seconds_since(started));
    world_.log("duet: iter " + std::to_string(progress.iter) + "/" + std::to_string(p_.iters) + " loss " +
               std::to_string(record["loss_mean"].get<double>()) + " (IL " + std::to_string(record["IL_loss_mean"].get<double>()) +
               ", OG " + std::to_string(record["OG_loss_mean"].get<double>()) + "), " + p_.select_on + " SPL " +
               std::to_string(spl) + (improved ? " (best)" : "") + ", " + std::to_string(record["seconds"].get<double>()) + " s");
  }
  if (!fs::is_regular_file(in(folder_, "best.safetensors"))) save_weights(parts_.model, in(folder_, "best.safetensors"));
  mic::base::write_atomic(in(folder_, "finished.json"),
                          nlohmann::json({{"iterations", progress.iter}, {"best_iter", progress.best_iter},
                                          {"best_spl", progress.best}, {"select_on", p_.select_on},
                                          {"minutes_this_session", seconds_since(session) / 60}})
                                  .dump(2) + "\n");
  load_weights(parts_.model, best_weights(folder_));
  parts_.model->to(device_);
}

}  // namespace

FineTuning FineTuning::from(const mic::Params& p, const std::function<std::string(const std::string&)>& data_path) {
  FineTuning f;
  f.init = p.get_string("init").empty() ? "" : data_path(p.get_string("init"));
  f.train_alg = p.get_string("train_alg");
  f.dagger_sample = p.get_string("dagger_sample");
  f.select_on = p.get_string("select_on");
  f.ml_weight = p.get_double("ml_weight");
  f.expl_max_ratio = p.get_double("expl_max_ratio");
  f.feat_dropout = p.get_double("feat_dropout");
  f.lr = p.get_double("lr");
  f.weight_decay = p.get_double("weight_decay");
  f.grad_clip = p.get_double("grad_clip");
  f.loss_nav_3 = p.get_bool("loss_nav_3");
  f.batch_size = static_cast<int>(p.get_int("batch_size"));
  f.log_every = static_cast<int>(p.get_int("log_every"));
  f.val_episodes = static_cast<int>(p.get_int("val_episodes"));
  f.iters = p.get_int("iters");
  f.budget_minutes = p.get_double("budget_minutes");
  auto refuse = [](const std::string& name, const std::string& expected) {
    throw std::invalid_argument("duet: parameter '" + name + "': expected " + expected);
  };
  if (f.train_alg != "dagger" && f.train_alg != "imitation") refuse("train_alg", "dagger or imitation");
  if (f.dagger_sample != "sample" && f.dagger_sample != "expl_sample" && f.dagger_sample != "argmax")
    refuse("dagger_sample", "sample, expl_sample or argmax");
  if (f.select_on != "val_seen" && f.select_on != "train_heldout") refuse("select_on", "val_seen or train_heldout");
  if (f.batch_size < 1) refuse("batch_size", "at least 1");
  if (f.log_every < 1) refuse("log_every", "at least 1");
  if (f.iters < 0) refuse("iters", "0 or more");
  if (f.feat_dropout < 0 || f.feat_dropout >= 1) refuse("feat_dropout", "a probability in [0, 1)");
  return f;
}

nlohmann::json FineTuning::to_json() const {
  return {{"init", init},         {"train_alg", train_alg},     {"dagger_sample", dagger_sample},
          {"select_on", select_on}, {"ml_weight", ml_weight},   {"expl_max_ratio", expl_max_ratio},
          {"feat_dropout", feat_dropout}, {"lr", lr},           {"weight_decay", weight_decay},
          {"grad_clip", grad_clip}, {"loss_nav_3", loss_nav_3}, {"batch_size", batch_size},
          {"log_every", log_every}, {"val_episodes", val_episodes}, {"iters", iters},
          {"budget_minutes", budget_minutes}};
}

bool finished_model(const std::string& dir) {
  return !dir.empty() && fs::is_regular_file(in(dir, "finished.json")) && fs::is_regular_file(best_weights(dir));
}
std::string best_weights(const std::string& dir) { return in(dir, "best.safetensors"); }

void fine_tune(mic::TrainingWorld& world, TrainerParts parts, const FineTuning& p) {
  torch::set_num_threads(std::max(1, world.threads()));
  mic::base::write_atomic(in(world.checkpoint_dir(), "config.json"),
                          nlohmann::json({{"config", nlohmann::json::parse(world.config_json())},
                                          {"fine_tuning", p.to_json()}})
                                  .dump(2) + "\n");
  FineTuner(world, std::move(parts), p).run();
}

}  // namespace mic_duet
