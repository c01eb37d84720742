// duet: DUET (Chen et al., CVPR 2022; cshizhe/VLN-DUET), the policy MiC
// fine-tunes, as a mic policy: GlocalTextPathNavCMT (model.hpp) run by DUET's
// REVERIE agent (rollout.hpp) on DUET's view and object features, with a
// checkpoint converted by scripts/duet_checkpoint.py.
//
// Text: W = [W_I, W_G, W_S] flattened by mic::join (W_I, then
// render_goal(W_G), then "Step k: ..." per step, one per line; BERT's basic
// tokenizer treats the line breaks as spaces), tokenized with
// bert-base-uncased WordPiece as [CLS] pieces [SEP] and cut to
// max_instr_len as DUET cuts its stored encodings (the cut drops [SEP]).
// The text is encoded again whenever W changes during an episode.
//
// Model config: DUET's JSON (reverie_obj_model_config.json layout) gives the
// sizes; as get_vlnbert_models() does for fine-tuning, the parameters
// image_feat_size, angle_feat_size and obj_feat_size replace the JSON's,
// glocal_fuse is (fusion == dynamic), max_action_steps is 100 and
// use_lang2visn_attn false.
//
// Node positions are MatterSim's: the connectivity files' pose translations
// (indices 3, 7, 11) as float32, read through PluginContext::data_path.
//
// Weights: `checkpoint` names finished weights to evaluate; such a cell is
// not trainable (kTrainable holds only while `checkpoint` is empty), so
// `mic run` / `mic train` never retrain it. Without `checkpoint`, the policy
// is fine-tuned by `mic train` from `init` (trainer.hpp) into its model
// folder, and acts with that folder's best.safetensors once finished.
#include <filesystem>
#include <memory>

#include <torch/torch.h>

#include "checkpoint.hpp"
#include "mic/features/duet_hdf5.hpp"
#include "mic/mic.hpp"
#include "mic/tokenizers/wordpiece.hpp"
#include "rollout.hpp"
#include "trainer.hpp"

namespace {

namespace fs = std::filesystem;

// A file parameter resolved against the data root; missing is an error naming it.
std::string existing(const mic::Params& p, mic::PluginContext& ctx, const std::string& name) {
  const std::string& value = p.get_string(name);
  if (value.empty()) throw std::invalid_argument("duet: parameter '" + name + "' is required (a file path)");
  const std::string path = ctx.data_path(value);
  if (!fs::exists(path)) throw std::runtime_error("duet: parameter '" + name + "': no such file or folder: " + path);
  return path;
}

int positive(const mic::Params& p, const std::string& name, int minimum) {
  const std::int64_t v = p.get_int(name);
  if (v < minimum)
    throw std::invalid_argument("duet: parameter '" + name + "': expected at least " + std::to_string(minimum) +
                                ", got " + std::to_string(v));
  return static_cast<int>(v);
}

torch::Device choose_device(const std::string& setting) {
  if (setting == "cpu") return torch::kCPU;
  if (setting == "cuda" || setting == "auto") {
    if (torch::cuda::is_available()) return torch::kCUDA;
    if (setting == "auto") return torch::kCPU;
    throw std::runtime_error("duet: parameter 'device' is cuda, but this libtorch sees no CUDA device "
                             "(Debian's libtorch is CPU-only: build against a CUDA libtorch, README)");
  }
  throw std::invalid_argument("duet: parameter 'device': expected auto, cpu or cuda, got '" + setting + "'");
}

mic_duet::AgentOptions agent_options(const mic::Params& p) {
  mic_duet::AgentOptions o;
  o.image_feat_size = positive(p, "image_feat_size", 1);
  o.angle_feat_size = positive(p, "angle_feat_size", 4);
  if (o.angle_feat_size % 4 != 0) throw std::invalid_argument("duet: parameter 'angle_feat_size': expected a multiple of 4");
  o.obj_feat_size = positive(p, "obj_feat_size", 1);
  o.max_objects = positive(p, "max_objects", 0);
  o.max_action_len = positive(p, "max_action_len", 1);
  o.fusion = mic_duet::parse_fusion(p.get_string("fusion"));
  o.enc_full_graph = p.get_bool("enc_full_graph");
  return o;
}

// The weights the policy acts with: `checkpoint`, else a finished
// fine-tuning's best.safetensors in the model folder, else none yet ("").
std::string weights_file(const mic::Params& p, mic::PluginContext& ctx) {
  if (!p.get_string("checkpoint").empty()) return existing(p, ctx, "checkpoint");
  return mic_duet::finished_model(ctx.model_dir()) ? mic_duet::best_weights(ctx.model_dir()) : std::string();
}

mic_duet::GlocalTextPathNavCMT load_model(const mic::Params& p, mic::PluginContext& ctx, const mic_duet::AgentOptions& o,
                                          const std::string& weights, torch::Device device) {
  mic_duet::DuetConfig config = mic_duet::DuetConfig::from_json_file(existing(p, ctx, "model_config"));
  config.image_feat_size = o.image_feat_size;
  config.angle_feat_size = o.angle_feat_size;
  config.obj_feat_size = o.obj_feat_size;
  config.glocal_fuse = o.fusion == mic_duet::Fusion::Dynamic;
  mic_duet::GlocalTextPathNavCMT model(config);
  if (!weights.empty()) mic_duet::load_weights(model, weights);
  model->to(device);
  model->eval();
  return model;
}

class DuetPolicy : public mic::Policy, public mic::Trainable {
 public:
  DuetPolicy(const mic::Params& p, mic::PluginContext& ctx)
      : fixed_checkpoint_(!p.get_string("checkpoint").empty()),
        model_dir_(ctx.model_dir()),
        weights_(weights_file(p, ctx)),
        fine_tuning_(mic_duet::FineTuning::from(p, [&ctx](const std::string& f) { return ctx.data_path(f); })),
        options_(agent_options(p)),
        max_instr_len_(positive(p, "max_instr_len", 2)),
        device_(choose_device(p.get_string("device"))),
        tokenizer_(mic_support::WordPieceTokenizer::load(existing(p, ctx, "vocab"))),
        positions_(existing(p, ctx, "connectivity")),
        distances_(existing(p, ctx, "connectivity")),
        views_(existing(p, ctx, "view_features"), options_.image_feat_size),
        objects_(existing(p, ctx, "object_features")) {
    if (ctx.max_actions() < options_.max_action_len)
      throw std::invalid_argument("duet: the cell's max_actions (" + std::to_string(ctx.max_actions()) +
                                  ") is below max_action_len (" + std::to_string(options_.max_action_len) +
                                  "): the environment would end episodes before DUET's own stop rule");
    if (!views_.keys().empty() && views_.shape(views_.keys().front()).second < options_.image_feat_size)
      throw std::invalid_argument("duet: parameter 'image_feat_size' (" + std::to_string(options_.image_feat_size) +
                                  ") is wider than view_features' " +
                                  std::to_string(views_.shape(views_.keys().front()).second) + " columns");
    model_ = load_model(p, ctx, options_, weights_, device_);
    rollout_ = std::make_unique<mic_duet::Rollout>(model_, mic_duet::Sources{&views_, &objects_, &positions_}, options_,
                                                   device_);
  }

  void begin_episode(const mic::EpisodeView& episode, const mic::Instruction& w) override {
    if (weights_.empty())
      throw std::runtime_error("duet: no finished model in '" + model_dir_ +
                               "' and no checkpoint (fine-tune with `mic train`, or set checkpoint:)");
    torch::NoGradGuard no_grad;
    rollout_->reset({{episode.scan, episode.start_viewpoint, episode.start_heading}});
    encode(w);
  }

  mic::Action act(const mic::Observation& obs, const mic::Perception&, const mic::Instruction& w) override {
    if (weights_.empty()) throw std::logic_error("duet: act() before begin_episode()");
    torch::NoGradGuard no_grad;
    if (w != text_of_) encode(w);  // e.g. SODP re-planned W_S
    const mic_duet::StepScores scores = rollout_->forward({&obs});
    return rollout_->act(scores, mic_duet::argmax_decisions(scores)).at(0);
  }

  mic::Trainable* as_trainable() override { return this; }
  bool has_model() const override { return !weights_.empty(); }

  void train(mic::TrainingWorld& world) override {
    if (fixed_checkpoint_)  // kTrainable does not hold then: the core never asks
      throw std::logic_error("duet: a cell with checkpoint: evaluates those weights and is not fine-tuned "
                             "(give init: instead of checkpoint: to fine-tune)");
    mic_duet::TrainerParts parts{model_, {&views_, &objects_, &positions_}, options_,
                                 [this](const mic::Instruction& w) { return text_ids(w); }, &distances_,
                                 choose_device(world.device())};
    mic_duet::fine_tune(world, parts, fine_tuning_);
    model_->to(device_);
    model_->eval();
    weights_ = mic_duet::best_weights(world.checkpoint_dir());
  }

 private:
  std::vector<std::int64_t> text_ids(const mic::Instruction& w) const {
    std::vector<std::int64_t> ids{tokenizer_.id("[CLS]")};
    for (const auto& piece : tokenizer_.tokenize(mic::join(w))) ids.push_back(tokenizer_.id(piece));
    ids.push_back(tokenizer_.id("[SEP]"));
    if (ids.size() > static_cast<std::size_t>(max_instr_len_)) ids.resize(max_instr_len_);
    return ids;
  }
  void encode(const mic::Instruction& w) {
    rollout_->set_text(0, text_ids(w));
    text_of_ = w;
  }

  bool fixed_checkpoint_;
  std::string model_dir_;
  std::string weights_;  // what the model holds ("": not trained yet)
  mic_duet::FineTuning fine_tuning_;

  mic_duet::AgentOptions options_;
  int max_instr_len_;
  torch::Device device_;
  mic_support::WordPieceTokenizer tokenizer_;
  mic_duet::ScanPositions positions_;
  mic_duet::ScanDistances distances_;
  mic::features::ViewFeatureStore views_;
  mic::features::ObjectFeatureStore objects_;
  mic_duet::GlocalTextPathNavCMT model_{nullptr};
  std::unique_ptr<mic_duet::Rollout> rollout_;  // made once the files and parameters are checked
  mic::Instruction text_of_;  // the W the current text encodes
};

}  // namespace

MIC_PLUGIN(DuetPolicy, "duet", "1.0.0",
           "DUET (GlocalTextPathNavCMT) with DUET's REVERIE agent on DUET's features and a converted checkpoint",
           mic::param("model_config", "", "DUET's model config JSON (reverie_obj_model_config.json layout)"),
           mic::capability_when(mic::kTrainable | mic::kUsesSeed, "checkpoint", ""),
           mic::capability(mic::kMovesOnSeenGraph),  // DUET walks its own map's paths
           mic::param("checkpoint", "", "finished weights to evaluate (safetensors with DUET's key names, "
                                        "scripts/duet_checkpoint.py); empty: the cell is fine-tuned by `mic train` from init"),
           mic::param("view_features", "", "DUET's view features, HDF5 (36, D) per {scan}_{viewpoint}"),
           mic::param("object_features", "", "DUET's object features, HDF5 with obj_ids/bboxes/directions/sizes"),
           mic::param("vocab", "tokenizers/bert-base-uncased/vocab.txt", "bert-base-uncased WordPiece vocabulary"),
           mic::param("connectivity", "connectivity", "folder of {scan}_connectivity.json (MatterSim's positions)"),
           mic::param("image_feat_size", 768, "view feature columns read (DUET's --image_feat_size)"),
           mic::param("obj_feat_size", 768, "object feature columns read (DUET's --obj_feat_size)"),
           mic::param("angle_feat_size", 4, "angle feature width, a multiple of 4 (DUET's --angle_feat_size)"),
           mic::param("max_objects", 20, "objects per viewpoint, the file's first (DUET's --max_objects)"),
           mic::param("max_action_len", 15, "DUET's steps per episode; the last one stops (--max_action_len)"),
           mic::param("max_instr_len", 200, "tokens of W kept, [CLS] included (run_reverie.sh's --max_instr_len)"),
           mic::param("fusion", "dynamic", "which logits choose: global, local, avg or dynamic (DUET's --fusion)"),
           mic::param("enc_full_graph", true, "visited nodes in the global map too (DUET's --enc_full_graph)"),
           mic::param("device", "auto", "auto (CUDA when available), cpu or cuda"),
           // Fine-tuning (trainer.hpp): DUET's flags, defaults from run_reverie.sh and the paper (README).
           mic::param("init", "", "weights fine-tuning starts from (safetensors, DUET's keys: the pretrained or a "
                                  "fine-tuned DUET converted by scripts/duet_checkpoint.py); empty: random"),
           mic::param("train_alg", "dagger", "dagger (teacher rollout weighted ml_weight + a dagger_sample rollout) or imitation"),
           mic::param("dagger_sample", "sample", "moves of DAgger's second rollout: sample, expl_sample or argmax"),
           mic::param("ml_weight", 0.2, "weight of the teacher-forced rollout in DAgger (--ml_weight)"),
           mic::param("expl_max_ratio", 0.6, "expl_sample: chance per step to keep the argmax (--expl_max_ratio)"),
           mic::param("loss_nav_3", false, "also the global and local logits' losses (--loss_nav_3)"),
           mic::param("feat_dropout", 0.4, "dropout on view and object features in training (--feat_dropout)"),
           mic::param("lr", 1e-5, "AdamW learning rate, constant (the paper's; --lr)"),
           mic::param("weight_decay", 0.01, "AdamW weight decay (torch's default, which DUET keeps)"),
           mic::param("grad_clip", 40.0, "gradient norm clip (agent_base.py)"),
           mic::param("batch_size", 4, "episodes per rollout (the paper's 4; run_reverie.sh uses 8)"),
           mic::param("iters", 30000, "training iterations (the paper's 30,000)"),
           mic::param("log_every", 1000, "iterations between validations, model selection and checkpoints (--log_every)"),
           mic::param("val_episodes", 0, "episodes of select_on per validation, evenly spaced (0: all)"),
           mic::param("select_on", "val_seen", "split whose SPL selects best.safetensors: val_seen or train_heldout"),
           mic::param("budget_minutes", 0.0, "wall-clock budget of a session: no interval starts that would end past it (0: none)"));
