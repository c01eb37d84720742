// learned: a small cross-modal transformer policy (DUET-style global action
// space over the episode's graph memory) trained by imitation inside mic
// (`mic train`, see mic/training.hpp). At evaluation it is an ordinary
// policy: it reads W, the observation and the perception, never ground truth.
// features.*: model inputs; model.*: the network; agent.*: checkpoints,
// decisions and the training loop.
#include <filesystem>
#include <memory>

#include <torch/torch.h>

#include "agent.hpp"
#include "mic/mic.hpp"
#include "mic/training.hpp"

namespace {

class LearnedPolicy : public mic::Policy, public mic::Trainable {
 public:
  LearnedPolicy(const mic::Params& p, mic::PluginContext& ctx) : training_(mic_learned::TrainingParams::from(p)) {
    model_.word_dim = 300;
    model_.d_model = static_cast<int>(p.get_int("d_model"));
    model_.heads = static_cast<int>(p.get_int("heads"));
    model_.text_layers = static_cast<int>(p.get_int("text_layers"));
    model_.layers = static_cast<int>(p.get_int("layers"));
    model_.dropout = p.get_double("dropout");
    model_.max_text = static_cast<int>(p.get_int("max_text"));
    model_.oov_buckets = static_cast<int>(p.get_int("oov_buckets"));
    if (model_.d_model % model_.heads != 0)
      throw std::invalid_argument("learned: d_model (" + std::to_string(model_.d_model) +
                                  ") must be a multiple of heads (" + std::to_string(model_.heads) + ")");
    if (p.get_bool("glove")) {
      training_.glove_npy = ctx.data_path(p.get_string("glove_npy"));
      training_.glove_vocab = ctx.data_path(p.get_string("glove_vocab"));
    }
    const std::string& checkpoint = p.get_string("checkpoint");
    if (!checkpoint.empty()) agent_ = std::make_unique<mic_learned::Agent>(mic_learned::load_agent(checkpoint, torch::kCPU));
  }

  void begin_episode(const mic::EpisodeView&, const mic::Instruction&) override { state_.reset(); }

  mic::Action act(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w) override {
    if (!agent_)
      throw std::runtime_error(
          "learned policy: no model; set its `checkpoint` parameter to a folder written by `mic train`");
    torch::NoGradGuard no_grad;
    const mic_learned::StepInput input = state_.observe(obs, perception, w, agent_->vocab, agent_->config.max_text);
    const mic_learned::Scores scores = agent_->net->forward(mic_learned::collate({&input}, agent_->device));
    return mic_learned::decide(input, scores, 0);
  }

  mic::Trainable* as_trainable() override { return this; }

  void train(mic::TrainingWorld& world) override {
    agent_ = std::make_unique<mic_learned::Agent>(mic_learned::train_agent(world, model_, training_));
  }

 private:
  mic_learned::ModelConfig model_;
  mic_learned::TrainingParams training_;
  std::unique_ptr<mic_learned::Agent> agent_;
  mic_learned::EpisodeState state_;
};

}  // namespace

MIC_PLUGIN(LearnedPolicy, "learned", "1.0.0",
           "cross-modal transformer over W, the graph memory and the visible objects, trained by `mic train`",
           mic::param("checkpoint", "", "folder written by `mic train` (best.pt, config.json, vocab.txt); "
                                        "the architecture comes from it"),
           mic::param("d_model", 128, "transformer width"), mic::param("heads", 4, "attention heads"),
           mic::param("text_layers", 1, "self-attention layers over W"),
           mic::param("layers", 2, "cross-modal layers (graph nodes attend to W)"),
           mic::param("dropout", 0.1, "dropout in the transformer layers"),
           mic::param("max_text", 96, "tokens of W kept (the newest steps of W_S when longer)"),
           mic::param("min_count", 2, "occurrences a training word needs to enter the vocabulary"),
           mic::param("oov_buckets", 64, "hash buckets for words outside the vocabulary"),
           mic::param("glove", true, "initialise word vectors with GloVe"),
           mic::param("glove_npy", "glove/train_glove.npy", "GloVe vectors (.npy, one 300-d row per word)"),
           mic::param("glove_vocab", "glove/train_vocab.txt", "the words of glove_npy, one per line"),
           mic::param("epochs", 12, "training epochs over the training split"),
           mic::param("teacher_epochs", 3, "first epochs with pure teacher forcing"),
           mic::param("sample_prob", 0.5, "after them: chance per step to follow a sampled action (DAgger)"),
           mic::param("batch_size", 32, "episodes rolled out together"), mic::param("lr", 3e-4, "Adam learning rate"),
           mic::param("grounding_weight", 1.0, "weight of the object grounding loss"),
           mic::param("grad_clip", 5.0, "gradient norm clip"),
           mic::param("train_episodes", 0, "training episodes per epoch, evenly spaced (0: all)"),
           mic::param("val_episodes", 0, "validation episodes per split per epoch, evenly spaced (0: all)"),
           mic::param("select_on", "val_seen", "split whose SPL selects best.pt: val_seen (tuning split) or train_heldout"));
