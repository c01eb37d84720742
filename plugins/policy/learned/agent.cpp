#include "agent.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>

#include "mic/base/evenly_spaced.hpp"
#include "mic/base/io.hpp"
#include "mic/base/metrics_json.hpp"
#include "mic/formats/npy.hpp"

namespace mic_learned {

namespace fs = std::filesystem;

namespace {

constexpr const char* kConfigFile = "config.json";
constexpr const char* kVocabFile = "vocab.txt";
constexpr const char* kBestFile = "best.pt";
constexpr const char* kLastFile = "last.pt";
constexpr const char* kHistoryFile = "history.json";
const char* const kValidationSplits[] = {"train_heldout", "val_seen"};

std::string in(const std::string& folder, const char* file) { return (fs::path(folder) / file).string(); }

// torch archives are written whole, then renamed into place.
void save_archive(torch::serialize::OutputArchive& archive, const std::string& path) {
  std::ostringstream bytes;
  archive.save_to(bytes);
  mic::base::write_atomic(path, bytes.str());
}

void load_archive(torch::serialize::InputArchive& archive, const std::string& path, const torch::Device& device) {
  if (!fs::is_regular_file(path)) throw mic::base::InputError(path, "", "missing (not a checkpoint folder of `mic train`?)");
  try {
    archive.load_from(path, device);
  } catch (const c10::Error& e) {
    throw mic::base::InputError(path, "", std::string("not a libtorch archive: ") + e.what_without_backtrace());
  }
}

torch::Device pick_device(const std::string& request) {
  if (request == "cpu") return torch::kCPU;
  if (request == "cuda" || request == "auto") {
    if (torch::cuda::is_available()) return torch::kCUDA;
    if (request == "cuda") throw std::runtime_error("learned: device 'cuda' requested but libtorch sees no CUDA device");
    return torch::kCPU;
  }
  throw std::runtime_error("learned: unknown device '" + request + "' (expected cpu, cuda or auto)");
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

std::vector<std::string> spread(std::vector<std::string> ids, int count) {
  if (count <= 0 || static_cast<size_t>(count) >= ids.size()) return ids;
  std::vector<std::string> out;
  for (std::size_t i : mic::base::evenly_spaced(ids.size(), static_cast<std::size_t>(count))) out.push_back(ids[i]);
  return out;
}

nlohmann::json metrics_json(const mic::NavMetrics& m) {
  nlohmann::json out = mic::base::percent_metrics_json(m);
  out["episodes"] = m.episodes;
  return out;
}

class Trainer {
 public:
  Trainer(mic::TrainingWorld& world, const TrainingParams& p, Agent& agent) : world_(world), p_(p), a_(agent) {}

  // One batch of rollouts. Training: teacher labels at every visited state,
  // moves follow the teacher or (with probability `sample_prob`) a sample
  // of the policy; returns the mean loss, after one optimiser step.
  // Validation: greedy, no ground truth read; `finished` gets the episodes.
  double rollout(const std::string& split, const std::vector<std::string>& ids, bool learn, double sample_prob,
                 std::mt19937_64& rng, torch::optim::Optimizer* optimizer,
                 std::vector<std::unique_ptr<mic::TrainingEpisode>>* finished) {
    std::vector<std::unique_ptr<mic::TrainingEpisode>> eps;
    std::vector<EpisodeState> states(ids.size());
    for (const auto& id : ids) eps.push_back(world_.start(split, id));
    std::vector<torch::Tensor> losses;
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (;;) {
      std::vector<size_t> active;
      std::vector<StepInput> inputs;
      for (size_t i = 0; i < eps.size(); ++i) {
        if (eps[i]->done()) continue;
        active.push_back(i);
        inputs.push_back(states[i].observe(eps[i]->observation(), eps[i]->perception(), eps[i]->instruction(),
                                           a_.vocab, a_.config.max_text));
      }
      if (active.empty()) break;
      std::vector<const StepInput*> ptrs;
      for (const auto& s : inputs) ptrs.push_back(&s);
      const Scores scores = a_.net->forward(collate(ptrs, a_.device));
      torch::Tensor action_logp = torch::log_softmax(scores.actions, 1);
      torch::Tensor object_logp = torch::log_softmax(scores.objects, 1);
      torch::Tensor probs = sample_prob > 0 ? action_logp.detach().exp().cpu() : torch::Tensor();
      for (size_t k = 0; k < active.size(); ++k) {
        mic::TrainingEpisode& ep = *eps[active[k]];
        const StepInput& input = inputs[k];
        const int64_t row = static_cast<int64_t>(k);
        if (!learn) {
          ep.step(decide(input, scores, row));
          continue;
        }
        const int label = teacher_label(ep, input);
        losses.push_back(-action_logp[row][label]);
        if (label == 0) {
          const int target = ep.target_obj_id();
          for (size_t m = 0; m < input.objects.size(); ++m)
            if (input.objects[m].obj_id == target)
              losses.push_back(-p_.grounding_weight * object_logp[row][static_cast<int64_t>(m)]);
        }
        int chosen = label;
        if (sample_prob > 0 && uniform(rng) < sample_prob) chosen = sample(probs[row], rng);
        if (chosen == 0) {
          ep.step(mic::Action::stop(best_object(input, scores, row)));
        } else {
          ep.step(mic::Action::move(input.nodes[chosen].viewpoint));
        }
      }
    }
    if (finished)
      for (auto& e : eps) finished->push_back(std::move(e));
    if (!learn || losses.empty()) return 0.0;
    torch::Tensor loss = torch::stack(losses).sum() / static_cast<double>(losses.size());
    optimizer->zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(a_.net->parameters(), p_.grad_clip);
    optimizer->step();
    return loss.item<double>();
  }

  mic::NavMetrics validate(const std::string& split, std::mt19937_64& rng) {
    torch::NoGradGuard no_grad;
    a_.net->eval();
    const std::vector<std::string> ids = spread(world_.episodes(split), p_.val_episodes);
    std::vector<std::unique_ptr<mic::TrainingEpisode>> finished;
    const size_t chunk = static_cast<size_t>(std::max(1, 2 * p_.batch_size));
    for (size_t at = 0; at < ids.size(); at += chunk) {
      std::vector<std::string> part(ids.begin() + at, ids.begin() + std::min(ids.size(), at + chunk));
      rollout(split, part, false, 0.0, rng, nullptr, &finished);
    }
    std::vector<const mic::TrainingEpisode*> done;
    for (const auto& e : finished) done.push_back(e.get());
    return world_.score(split, done);
  }

 private:
  // DUET's teacher: STOP at the goal, else the frontier node nearest the goal.
  int teacher_label(const mic::TrainingEpisode& ep, const StepInput& input) const {
    if (ep.teacher().empty()) return 0;
    int best = 0;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t n = 1; n < input.nodes.size(); ++n) {
      if (!input.nodes[n].selectable) continue;
      const double d = ep.goal_distance(input.nodes[n].viewpoint);
      if (d < best_d) best_d = d, best = static_cast<int>(n);
    }
    return best;
  }

  static int sample(const torch::Tensor& probs, std::mt19937_64& rng) {
    const auto p = probs.accessor<float, 1>();
    double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng), acc = 0;
    int last = 0;
    for (int64_t i = 0; i < p.size(0); ++i) {
      if (p[i] <= 0) continue;
      acc += p[i];
      last = static_cast<int>(i);
      if (u < acc) return last;
    }
    return last;
  }

  mic::TrainingWorld& world_;
  const TrainingParams& p_;
  Agent& a_;
};

// The vocabulary of the training split: W (as the cell's planners write it at
// the start) and everything perceived where the episodes start.
Vocabulary build_vocabulary(mic::TrainingWorld& world, const std::vector<std::string>& ids, int min_count,
                            int oov_buckets) {
  std::map<std::string, int> counts;
  for (const auto& id : ids) {
    auto ep = world.start("train", id);
    count_words(ep->instruction(), ep->observation(), ep->perception(), counts);
  }
  return Vocabulary::build(counts, min_count, oov_buckets);
}

}  // namespace

TrainingParams TrainingParams::from(const mic::Params& p) {
  TrainingParams t;
  t.epochs = static_cast<int>(p.get_int("epochs"));
  t.teacher_epochs = static_cast<int>(p.get_int("teacher_epochs"));
  t.sample_prob = p.get_double("sample_prob");
  t.batch_size = static_cast<int>(p.get_int("batch_size"));
  t.lr = p.get_double("lr");
  t.grounding_weight = p.get_double("grounding_weight");
  t.grad_clip = p.get_double("grad_clip");
  t.train_episodes = static_cast<int>(p.get_int("train_episodes"));
  t.val_episodes = static_cast<int>(p.get_int("val_episodes"));
  t.select_on = p.get_string("select_on");
  t.min_count = static_cast<int>(p.get_int("min_count"));
  if (t.select_on != "train_heldout" && t.select_on != "val_seen")
    throw std::invalid_argument("learned: parameter 'select_on': expected train_heldout or val_seen, got '" +
                                t.select_on + "'");
  if (t.batch_size < 1 || t.epochs < 0) throw std::invalid_argument("learned: batch_size must be >= 1 and epochs >= 0");
  return t;
}

nlohmann::json TrainingParams::to_json() const {
  return {{"epochs", epochs},         {"teacher_epochs", teacher_epochs}, {"sample_prob", sample_prob},
          {"batch_size", batch_size}, {"lr", lr},                         {"grounding_weight", grounding_weight},
          {"grad_clip", grad_clip},   {"train_episodes", train_episodes}, {"val_episodes", val_episodes},
          {"select_on", select_on},   {"min_count", min_count},           {"glove_npy", glove_npy},
          {"glove_vocab", glove_vocab}};
}

int best_object(const StepInput& input, const Scores& scores, int64_t row) {
  if (input.objects.empty()) return -1;
  const int64_t obj = scores.objects[row].slice(0, 0, static_cast<int64_t>(input.objects.size())).argmax().item<int64_t>();
  return input.objects[static_cast<size_t>(obj)].obj_id;
}

mic::Action decide(const StepInput& input, const Scores& scores, int64_t row) {
  const int64_t best = scores.actions[row].argmax().item<int64_t>();
  if (best > 0) return mic::Action::move(input.nodes[static_cast<size_t>(best)].viewpoint);
  return mic::Action::stop(best_object(input, scores, row));
}

Agent load_agent(const std::string& folder, const torch::Device& device) {
  const std::string config_file = in(folder, kConfigFile);
  const nlohmann::json config = mic::base::read_json(config_file);
  if (!config.contains("model")) throw mic::base::InputError(config_file, "model", "missing; expected an object");
  Agent a;
  a.config = ModelConfig::from_json(config.at("model"), config_file);
  a.vocab = Vocabulary::parse(mic::base::read_text(in(folder, kVocabFile)), a.config.oov_buckets);
  if (a.vocab.size() != a.config.vocab_size)
    throw mic::base::InputError(in(folder, kVocabFile), "", "holds " + std::to_string(a.vocab.size()) +
                                                                 " ids, the model expects " + std::to_string(a.config.vocab_size));
  a.device = device;
  a.net = PolicyNet(a.config);
  torch::serialize::InputArchive archive;
  load_archive(archive, in(folder, kBestFile), device);
  a.net->load(archive);
  a.net->to(device);
  a.net->eval();
  return a;
}

Agent train_agent(mic::TrainingWorld& world, const ModelConfig& model, const TrainingParams& p) {
  const auto started = std::chrono::steady_clock::now();
  torch::set_num_threads(std::max(1, world.threads()));
  const std::string folder = world.checkpoint_dir();
  Agent a;
  a.device = pick_device(world.device());
  a.config = model;

  std::vector<std::string> train_ids = world.episodes("train");
  if (p.train_episodes > 0 && static_cast<size_t>(p.train_episodes) < train_ids.size()) {
    std::vector<std::string> all = train_ids;
    train_ids = spread(all, p.train_episodes);
  }

  // Resume only a run of the same config; anything else would mix two models.
  nlohmann::json config;
  const bool resuming = fs::is_regular_file(in(folder, kConfigFile));
  if (resuming) {
    config = mic::base::read_json(in(folder, kConfigFile));
    if (config.value("config_hash", "") != world.config_hash())
      throw std::runtime_error(folder + " holds a model of another training config (hash " +
                               config.value("config_hash", "?") + ", this config " + world.config_hash() +
                               "); choose another output folder or delete it");
    a.config = ModelConfig::from_json(config.at("model"), in(folder, kConfigFile));
    a.vocab = Vocabulary::parse(mic::base::read_text(in(folder, kVocabFile)), a.config.oov_buckets);
  } else {
    world.log("learned: building the vocabulary from " + std::to_string(train_ids.size()) + " training episodes");
    a.vocab = build_vocabulary(world, train_ids, p.min_count, a.config.oov_buckets);
    a.config.vocab_size = a.vocab.size();
  }
  torch::manual_seed(world.seed());
  a.net = PolicyNet(a.config);
  if (!resuming && !p.glove_npy.empty()) {
    const int found = init_glove(a.net, a.vocab, p.glove_npy, p.glove_vocab);
    world.log("learned: GloVe initialised " + std::to_string(found) + " of " + std::to_string(a.vocab.words().size()) + " words");
  }
  a.net->to(a.device);
  torch::optim::Adam optimizer(a.net->parameters(), torch::optim::AdamOptions(p.lr));

  int start_epoch = 0;
  double best = -1;
  nlohmann::json history = nlohmann::json::array();
  if (resuming && fs::is_regular_file(in(folder, kLastFile))) {
    torch::serialize::InputArchive last, net_part, optim_part;
    load_archive(last, in(folder, kLastFile), a.device);
    last.read("model", net_part);
    last.read("optimizer", optim_part);
    a.net->load(net_part);
    optimizer.load(optim_part);
    torch::Tensor epoch, best_t;
    last.read("epoch", epoch);
    last.read("best", best_t);
    start_epoch = static_cast<int>(epoch.item<int64_t>());
    best = best_t.item<double>();
    if (fs::is_regular_file(in(folder, kHistoryFile))) history = mic::base::read_json(in(folder, kHistoryFile));
    world.log("learned: resuming " + folder + " after epoch " + std::to_string(start_epoch));
  } else {
    config = {{"config_hash", world.config_hash()},
              {"config", nlohmann::json::parse(world.config_json())},
              {"model", a.config.to_json()},
              {"training", p.to_json()}};
    mic::base::write_atomic(in(folder, kVocabFile), a.vocab.to_text());
    mic::base::write_atomic(in(folder, kConfigFile), config.dump(2) + "\n");
  }

  Trainer trainer(world, p, a);
  for (int epoch = start_epoch; epoch < p.epochs; ++epoch) {
    // Seeded per epoch, so a resumed run continues exactly as an uninterrupted one.
    const std::uint64_t epoch_seed = world.seed() * 1000003ull + static_cast<std::uint64_t>(epoch);
    torch::manual_seed(epoch_seed);
    std::mt19937_64 rng(epoch_seed);
    std::vector<std::string> order = train_ids;
    std::shuffle(order.begin(), order.end(), rng);
    const double sample_prob = epoch < p.teacher_epochs ? 0.0 : p.sample_prob;
    a.net->train();
    double loss_sum = 0;
    int batches = 0;
    for (size_t at = 0; at < order.size(); at += static_cast<size_t>(p.batch_size)) {
      std::vector<std::string> batch(order.begin() + at, order.begin() + std::min(order.size(), at + p.batch_size));
      loss_sum += trainer.rollout("train", batch, true, sample_prob, rng, &optimizer, nullptr);
      ++batches;
    }
    nlohmann::json record = {{"epoch", epoch + 1}, {"loss", batches ? loss_sum / batches : 0.0}, {"sample_prob", sample_prob}};
    std::string line = "learned: epoch " + std::to_string(epoch + 1) + "/" + std::to_string(p.epochs) +
                       " loss " + std::to_string(record["loss"].get<double>());
    double score = -1;
    for (const char* split : kValidationSplits) {
      if (world.episodes(split).empty()) continue;
      const mic::NavMetrics m = trainer.validate(split, rng);
      record[split] = metrics_json(m);
      line += std::string(" | ") + split + " SR " + std::to_string(100 * m.sr) + " SPL " + std::to_string(100 * m.spl);
      if (p.select_on == split) score = m.spl;
    }
    const bool improved = score > best || !fs::is_regular_file(in(folder, kBestFile));
    if (improved) {
      best = std::max(best, score);
      torch::serialize::OutputArchive out;
      a.net->save(out);
      save_archive(out, in(folder, kBestFile));
    }
    record["best"] = improved;
    history.push_back(record);
    torch::serialize::OutputArchive last, net_part, optim_part;
    a.net->save(net_part);
    optimizer.save(optim_part);
    last.write("model", net_part);
    last.write("optimizer", optim_part);
    last.write("epoch", torch::tensor(static_cast<int64_t>(epoch + 1)));
    last.write("best", torch::tensor(best, torch::kDouble));
    save_archive(last, in(folder, kLastFile));
    mic::base::write_atomic(in(folder, kHistoryFile), history.dump(2) + "\n");
    world.log(line + (improved ? " (best)" : ""));
  }
  if (!fs::is_regular_file(in(folder, kBestFile))) {  // epochs: 0 keeps the initial model
    torch::serialize::OutputArchive out;
    a.net->save(out);
    save_archive(out, in(folder, kBestFile));
  }
  const double minutes = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() / 60;
  world.log("learned: training done in " + std::to_string(minutes) + " min; best " + p.select_on + " SPL " +
            std::to_string(100 * best));
  return load_agent(folder, a.device);
}

}  // namespace mic_learned
