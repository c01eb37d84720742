// DUET's REVERIE agent at inference (reverie/agent_obj.py,
// GMapObjectNavAgent.rollout) over mic's observations, batched so that a
// trainer can reuse it: per step, forward() builds DUET's inputs for the
// episodes still running (_panorama_feature_variable, _nav_gmap_variable,
// _nav_vp_variable), runs the model, updates each graph map (node
// embeddings, stop scores) and returns the logits with their viewpoint ids;
// act() applies the chosen indices (a feedback rule picks them: argmax here,
// teacher or sampling in training) and returns mic's actions.
//
// DUET's own state, not mic's: the agent's heading and elevation are DUET's
// (the start heading snapped to its view, then after each move the view of
// the previous viewpoint that faces the target: make_equiv_action);
// candidate order, pointIds and angle features come from the scan's camera
// positions (geometry.hpp), mic's Observation gives where the agent is and
// its neighbours' ids. A Move names DUET's target; mic's environment walks
// the full graph's shortest path there, DUET its own map's path (duet_paths()
// keeps the latter). The end of an episode is Action::stop_at(the visited
// node with the best stop score, its grounded object).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "graph_map.hpp"
#include "mic/features/duet_hdf5.hpp"
#include "mic/types.hpp"
#include "model.hpp"

namespace mic_duet {

constexpr int64_t kIgnoreIndex = -100;  // DUET's args.ignoreid, for a trainer's targets

enum class Fusion { Global, Local, Avg, Dynamic };
Fusion parse_fusion(const std::string& name);  // throws naming the parameter

// reverie/parser.py and scripts/run_reverie.sh (the values DUET uses on REVERIE).
struct AgentOptions {
  int image_feat_size = 768, obj_feat_size = 768, angle_feat_size = 4;
  int max_objects = 20, max_action_len = 15;
  Fusion fusion = Fusion::Dynamic;
  bool enc_full_graph = true;
  // VLNBert.drop_env (--feat_dropout): dropout on the view and object
  // features before the panorama encoder, in training mode only (a trainer sets it).
  double feat_dropout = 0.0;
};

struct Sources {
  const mic::features::ViewFeatureStore* views = nullptr;
  const mic::features::ObjectFeatureStore* objects = nullptr;  // null: no objects
  const ScanPositions* positions = nullptr;
};

struct EpisodeStart {
  std::string scan, viewpoint;
  double heading = 0.0;  // the episode's start heading (radians)
};

// One step's outputs for the episodes that were running (rows[b] = episode).
struct StepScores {
  std::vector<int> rows;
  NavigationInput inputs;
  NavigationOutput outputs;
  torch::Tensor nav_logits, nav_probs;               // by fusion; B x N
  std::vector<std::vector<std::string>> nav_vpids;   // parallel to nav_logits' columns ("" = stop)
  std::vector<bool> no_vp_left;
  std::vector<int> view_lens;                        // object k of row b is obj_logits column view_lens[b] + 1 + k
  std::vector<std::vector<int>> obj_ids;
};

// A choice for one row: the index into nav_vpids, and whether the episode
// stops here (argmax feedback: index 0; DUET's training feedbacks decide
// stops from the annotated path instead).
struct Decision {
  int64_t index = 0;
  bool stop = false;
};
std::vector<Decision> argmax_decisions(const StepScores& s);

class Rollout {
 public:
  Rollout(GlocalTextPathNavCMT model, Sources sources, AgentOptions options, torch::Device device);

  void reset(const std::vector<EpisodeStart>& starts);
  // The tokenized text of episode i (re-encoded now: the text may change mid-episode).
  void set_text(int i, const std::vector<int64_t>& ids);
  // One DUET step for every running episode, with its observation (obs[i]
  // for episode i; ignored for ended ones).
  StepScores forward(const std::vector<const mic::Observation*>& obs);
  // Applies one decision per row of `s`; the action of each row's episode.
  std::vector<mic::Action> act(const StepScores& s, const std::vector<Decision>& decisions);

  int size() const { return static_cast<int>(episodes_.size()); }
  bool ended(int i) const { return episodes_[i].ended; }
  int step(int i) const { return episodes_[i].t; }
  // DUET's trajectory (traj['path']): the start, then each action's map path.
  const std::vector<std::vector<std::string>>& duet_paths(int i) const { return episodes_[i].paths; }
  const GraphMap& graph_map(int i) const { return episodes_[i].gmap; }
  int view_index(int i) const { return episodes_[i].view; }

 private:
  struct Episode {
    std::string scan, viewpoint;
    int view = 12;  // DUET's heading/elevation as MatterSim's view index
    int t = 0;
    bool ended = false;
    GraphMap gmap{""};
    std::vector<std::vector<std::string>> paths;
    std::map<std::string, std::map<std::string, int>> point_ids;  // scanvp_cands: vp -> candidate -> pointId
    torch::Tensor txt_embeds;                                      // 1 x L x H
    std::vector<DuetCandidate> candidates;                         // of this step
    std::vector<int> obj_ids;
  };
  struct Panorama;
  Panorama panorama_inputs(const std::vector<int>& rows);
  void gmap_inputs(const std::vector<int>& rows, NavigationInput& in, std::vector<bool>& no_vp_left);
  void vp_inputs(const std::vector<int>& rows, const Panorama& pano, const torch::Tensor& pano_embeds, NavigationInput& in);
  void observe(Episode& e, const mic::Observation& obs);

  GlocalTextPathNavCMT model_;
  Sources sources_;
  AgentOptions options_;
  torch::Device device_;
  std::vector<Episode> episodes_;
};

}  // namespace mic_duet
