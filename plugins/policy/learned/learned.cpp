// learned: a DUET-style graph policy without images (a global action space
// over the episode's graph memory, cross-modal attention to W, label-to-W
// matching, an object grounding head) trained by imitation and DAgger inside
// mic (`mic train`, see mic/training.hpp). At evaluation it is an ordinary
// policy: it reads W, the observation and the perception, never ground truth;
// with `object_names: annotations` it also reads the annotated object names
// (the row is marked "(annotations)").
// features.*: model inputs; batch.*: tensors; model.*: the network;
// dataset.*: labelled rollouts; trainer.cpp: training; agent.*: checkpoints.
#include <filesystem>
#include <memory>
#include <optional>

#include <torch/torch.h>

#include "agent.hpp"
#include "mic/learned_inputs/batch.hpp"
#include "mic/mic.hpp"
#include "mic/reverie/codebook.hpp"
#include "mic/torch_device/device.hpp"
#include "mic/training.hpp"

namespace {

// DUET's feature files (parameters view_features / object_features), opened
// when given: their keys are listed now, datasets are read on first use.
std::unique_ptr<const mic::features::ViewFeatureStore> view_store(const mic::Params& p, mic::PluginContext& ctx) {
  if (p.get_string("view_features").empty()) return nullptr;
  const int64_t size = p.get_int("image_feat_size");
  if (size < 0) throw std::invalid_argument("learned: parameter 'image_feat_size': expected 0 (all columns) or more");
  return std::make_unique<mic::features::ViewFeatureStore>(ctx.data_path(p.get_string("view_features")),
                                                           static_cast<int>(size));
}
std::unique_ptr<const mic::features::ObjectFeatureStore> object_store(const mic::Params& p, mic::PluginContext& ctx) {
  if (p.get_string("object_features").empty()) return nullptr;
  return std::make_unique<mic::features::ObjectFeatureStore>(ctx.data_path(p.get_string("object_features")));
}
// The feature width a store gives (its first key's columns, cut to image_feat_size).
template <class Store>
int feature_width(const Store* store, int cut) {
  if (!store) return 0;
  if (store->keys().empty()) throw std::runtime_error("learned: a feature file holds no viewpoint");
  const int cols = static_cast<int>(store->shape(store->keys().front()).second);
  return cut > 0 ? std::min(cols, cut) : cols;
}

const mic::Annotations* object_names(const mic::Params& p, mic::PluginContext& ctx) {
  const std::string& setting = p.get_string("object_names");
  if (setting == "none") return nullptr;
  if (setting != "annotations")
    throw std::invalid_argument("learned: parameter 'object_names': expected none or annotations, got '" + setting + "'");
  const mic::Annotations* names = ctx.annotations();
  if (!names) throw std::runtime_error("learned: object_names: annotations, but the core grants no annotations accessor");
  return names;
}

class LearnedPolicy : public mic::Policy, public mic::Trainable {
 public:
  LearnedPolicy(const mic::Params& p, mic::PluginContext& ctx)
      : training_(mic_learned::TrainingParams::from(p)),
        names_(object_names(p, ctx)),
        model_dir_(ctx.model_dir()),
        lexicon_(p.get_bool("cues") ? std::make_unique<mic_support::ObjectLexicon>(
                                          mic_support::ObjectCodebook::load(ctx.data_path(p.get_string("codebook")))
                                              .class_names())
                                    : nullptr),
        views_(view_store(p, ctx)),
        objects_(object_store(p, ctx)),
        state_(sources()) {
    model_.word_dim = 300;
    model_.d_model = static_cast<int>(p.get_int("d_model"));
    model_.heads = static_cast<int>(p.get_int("heads"));
    model_.text_layers = static_cast<int>(p.get_int("text_layers"));
    model_.layers = static_cast<int>(p.get_int("layers"));
    model_.dropout = p.get_double("dropout");
    model_.train_words = p.get_bool("train_words");
    model_.max_text = static_cast<int>(p.get_int("max_text"));
    model_.oov_buckets = static_cast<int>(p.get_int("oov_buckets"));
    model_.cues = lexicon_ != nullptr;
    model_.view_dim = feature_width(views_.get(), views_ ? views_->image_feat_size() : 0);
    model_.object_dim = feature_width(objects_.get(), 0);
    training_.max_actions = ctx.max_actions();
    if (model_.d_model % model_.heads != 0)
      throw std::invalid_argument("learned: d_model (" + std::to_string(model_.d_model) +
                                  ") must be a multiple of heads (" + std::to_string(model_.heads) + ")");
    if (p.get_bool("glove")) {
      training_.glove_npy = ctx.data_path(p.get_string("glove_npy"));
      training_.glove_vocab = ctx.data_path(p.get_string("glove_vocab"));
    }
    if (!model_dir_.empty() && mic_learned::finished_model(model_dir_)) {
      agent_ = std::make_unique<mic_learned::Agent>(
          mic_learned::load_agent(model_dir_, mic::torch_device::pick(p.get_string("device"), "learned")));
      if (agent_->config.cues != model_.cues)
        throw std::runtime_error("learned: " + model_dir_ + "/config.json: model.cues is " +
                                 (agent_->config.cues ? "true" : "false") + " but the parameter cues is " +
                                 (model_.cues ? "true" : "false") + " (a model trained with the other setting)");
      if (agent_->config.view_dim != model_.view_dim || agent_->config.object_dim != model_.object_dim)
        throw std::runtime_error("learned: " + model_dir_ + "/config.json: the model reads view/object features " +
                                 std::to_string(agent_->config.view_dim) + "/" + std::to_string(agent_->config.object_dim) +
                                 " wide, the parameters give " + std::to_string(model_.view_dim) + "/" +
                                 std::to_string(model_.object_dim) + " (0: no file)");
    }
  }

  void begin_episode(const mic::EpisodeView&, const mic::Instruction&) override {
    if (!agent_)
      throw std::runtime_error("learned policy: no finished model in '" + model_dir_ +
                               "' (train it with `mic train`; `mic run` trains a missing model first)");
    state_.reset();
    decider_.emplace(agent_->stop, training_.max_actions);
  }

  mic::Action act(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w) override {
    if (!agent_) throw std::logic_error("learned policy: act() before begin_episode()");
    torch::NoGradGuard no_grad;
    const mic_learned::StepInput input =
        state_.observe(obs, perception, w, agent_->vocab, agent_->config.max_text, training_.max_actions);
    const mic_learned::Scores scores = agent_->net->forward(mic_learned::collate({&input}, agent_->device));
    return mic_learned::decide(*decider_, input, scores, 0);
  }

  mic::Trainable* as_trainable() override { return this; }
  bool has_model() const override { return agent_ != nullptr; }

  void train(mic::TrainingWorld& world) override {
    agent_ = std::make_unique<mic_learned::Agent>(
        mic_learned::train_agent(world, model_, training_, sources()));
  }

 private:
  mic_learned::ModelConfig model_;
  mic_learned::TrainingParams training_;
  const mic::Annotations* names_;
  std::string model_dir_;
  mic_learned::FeatureSources sources() const { return {names_, lexicon_.get(), views_.get(), objects_.get()}; }

  std::unique_ptr<const mic_support::ObjectLexicon> lexicon_;  // null with cues: false
  std::unique_ptr<const mic::features::ViewFeatureStore> views_;    // null without view_features
  std::unique_ptr<const mic::features::ObjectFeatureStore> objects_;  // null without object_features
  std::unique_ptr<mic_learned::Agent> agent_;
  mic_learned::EpisodeState state_;
  std::optional<mic_learned::Decider> decider_;  // of the episode, from the model's stop rule
};

}  // namespace

// The version is part of every training hash: bump it when the model or its
// inputs change, so that a model of another version is never loaded.
MIC_PLUGIN(LearnedPolicy, "learned", "2.2.0",
           "graph transformer over W, the episode's graph memory and the visible objects, trained by `mic train`",
           mic::capability(mic::kTrainable | mic::kUsesSeed),  // the seed drives initialisation, shuffling, dropout, DAgger
           mic::capability_when(mic::kReadsAnnotations, "object_names", "annotations"),
           mic::param("object_names", "none",
                      "none: the perceiver's labels and object ids/views/boxes only; annotations: also the "
                      "annotated object names (rows marked)"),
           mic::param("device", "auto", "where a finished model runs: auto (CUDA when libtorch sees one), cpu or cuda "
                      "(`mic train --device` chooses for training; not part of the cell's hash)"),
           mic::param("d_model", 128, "transformer width"), mic::param("heads", 4, "attention heads"),
           mic::param("text_layers", 1, "self-attention layers over W"),
           mic::param("layers", 2, "cross-modal layers (graph nodes attend to each other and to W)"),
           mic::param("dropout", 0.1, "dropout in the transformer layers"),
           mic::param("cues", true, "target cues per node, read from W as the explorer reads it: the target's name "
                                    "match toward each node, the rooms W names, context names, the step's up/down cue"),
           mic::param("codebook", mic_support::kObjectCodebookFile, "object codebook C_obj the cues find target names with"),
           mic::param("view_features", "", "DUET's view features (HDF5, a (36, D) dataset per {scan}_{viewpoint}, e.g. "
                                           "pth_vit_base_patch16_224_imagenet.hdf5): per node, the panorama or the view toward it"),
           mic::param("image_feat_size", 768, "columns of view_features used (0: all)"),
           mic::param("object_features", "", "DUET's object features (HDF5 with obj_ids, e.g. "
                                             "obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5): per visible object"),
           mic::param("train_words", false, "fine-tune the word vectors (false: GloVe stays fixed, the label-to-W "
                                            "cosines need no backward pass; the per-word gates still learn)"),
           mic::param("max_text", 96, "tokens of W kept (the newest steps of W_S when longer)"),
           mic::param("min_count", 2, "occurrences a training word needs to enter the vocabulary"),
           mic::param("oov_buckets", 64, "hash buckets for words outside the vocabulary"),
           mic::param("glove", true, "initialise word vectors with GloVe"),
           mic::param("glove_npy", "glove/train_glove.npy", "GloVe vectors (.npy, one 300-d row per word)"),
           mic::param("glove_vocab", "glove/train_vocab.txt", "the words of glove_npy, one per line"),
           mic::param("rounds", 4, "training rounds: the first on teacher-forced decisions, each later one "
                                   "adding DAgger rollouts first"),
           mic::param("updates", 2000, "optimiser steps per round"),
           mic::param("batch_size", 32, "decisions per optimiser step"),
           mic::param("lr", 5e-4, "AdamW peak learning rate (warm-up, then cosine decay to a tenth)"),
           mic::param("warmup", 400, "warm-up steps"), mic::param("weight_decay", 0.01, "AdamW weight decay"),
           mic::param("grounding_weight", 1.0, "weight of the object grounding loss (every step the target is in view)"),
           mic::param("progress_weight", 0.5, "weight of the distance-to-goal auxiliary loss"),
           mic::param("grad_clip", 5.0, "gradient norm clip"),
           mic::param("teacher_stop", "path_end",
                      "where the teacher says STOP: path_end (DUET's teacher: the annotated path's last viewpoint; "
                      "better in both settings, configs/train_teacher_stop.yaml) or visible (wherever the target is in view)"),
           mic::param("sample_prob", 0.5, "DAgger: chance per step to follow a sample of the policy (else the teacher)"),
           mic::param("dagger_episodes", 2000, "training episodes rolled out per DAgger round (0: all)"),
           mic::param("patience", 0, "stop after this many rounds without a better select_on SPL (0: never)"),
           mic::param("budget_minutes", 0.0, "wall-clock budget of a training session: no round starts that would end "
                                             "past it, judged by the longest round so far (0: none)"),
           mic::param("train_episodes", 0, "training episodes, evenly spaced (0: all)"),
           mic::param("val_episodes", 0, "validation episodes per split per round, evenly spaced (0: all)"),
           mic::param("select_on", "val_seen", "split whose SPL selects best.pt: val_seen (tuning split) or train_heldout"));
