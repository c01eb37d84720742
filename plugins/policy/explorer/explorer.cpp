// explorer: a training-free, language-grounded frontier explorer. It acts on
// W and on what the perceiver reports, nothing else (no ground truth).
//
// What it reads from W (mic/reverie/navigation_goal.hpp):
//   target object  W_G's object (mic::Goal::object) when a planner gave one,
//                  else the head of the first noun phrase after the action
//                  verb of W_I, matched against the object codebook C_obj.
//   target room    the first room phrase of W_I ("Go to the bathroom ..."),
//                  and W_G's room (mic::Goal::room; synonyms onto the MiC
//                  room classes). Both guide exploration; only the room the
//                  instruction names counts toward stopping (W_G's room when
//                  W_I names none): W_G's is where such objects usually are,
//                  a prior, and gosp-prior's is often CLIP's most frequent
//                  class (entry-way), which would stop the agent anywhere.
//   context        the other codebook names of W_I ("the bathroom WITH THE
//                  SHOWER CURTAIN") and W_G's landmarks: what should be seen
//                  near the target.
//   current step   the text of the newest step of W_S (mic::Step::text);
//                  when a planner adds several steps at once, the explorer
//                  moves to the next one each time the perceived room
//                  changes. Cues: up/down the stairs (prefer
//                  candidates of positive/negative elevation), exit/leave X
//                  (prefer frontiers seen from outside X), enter/into X
//                  (prefer frontiers seen from inside X).
//
// Memory: a graph of every viewpoint visited or observed (DUET's global
// map, mic_support::GraphMemory) with the edge lengths seen
// (Candidate::distance); for each frontier viewpoint, every sighting: the
// node it was seen from, the objects perceived in the view toward it
// (Perception::toward_candidates) and the edge's elevation.
//
// Name match m(target, label) in [0, 1]: 1 for the same words up to plural
// and '#', 0.5 + 0.5 Jaccard for the same head noun, 0.5 Jaccard otherwise.
//
// Where it stands, c (after perceiving):
//   here(c)  = max over perceived objects of m(target, label)
//   stop(c)  = here(c) + room_weight * [room(c) is the room to stop in]
//                      + context_weight * (share of context names perceived)
// It STOPs when here(c) >= stop_match, stop(c) >= stop_score and c lies at
// least min_stop_distance metres from the start (over the observed edges).
// With the defaults (0, 1, 5 m, room_weight 1) that is where the target's
// name is perceived exactly, or where the perceived room is the target room,
// or where a partial name match and the context add up, once 5 m out: REVERIE
// goals are 4-6 hops (~10 m) from the start, and without the rule none of
// the 172 val_seen stops made in the first three actions was a success.
// Stopping on the room is for CLIP labels, whose top-3 almost never name the
// target (it doubles SPL there); annotated names rarely need it.
//
// Otherwise it moves to the frontier viewpoint f maximising
//   toward_weight  * max over sightings of m(target, objects toward f)
// + near_weight    * max over sightings of here(observer)
// + room_weight    * max over sightings of [room(observer) in either room]
// + context_weight * max over sightings of share of context names toward f
// + step_weight    * the current step's cue for that sighting
// + semantic_weight * max over sightings of the GloVe cosine between an
//                    object toward f and the target or a room W names
//                    (a sofa toward f when W wants a coffee table or a
//                    living room; 0 when the perceiver gives nothing toward f)
// + depth_weight   * d(start, f)
// - distance_weight * d(c, f)
// where d is the Dijkstra distance over the observed edges (metres): the
// environment walks the shortest path and TL counts it; depth pushes the
// search away from the start (REVERIE goals lie ~10 m away) rather than
// sweeping the start's surroundings. Ties keep the frontier observed first.
// The defaults were tuned on val_seen and a 1,500-instruction slice of train
// (configs/explorer_tuning.yaml).
//
// Budget: the environment ends an episode at PluginContext::max_actions()
// moves with no object predicted, so with two actions left the explorer goes
// back to the visited viewpoint with the best stop(c), preferring those
// min_stop_distance out (if not there already; any evidence counts: the
// target's name, the target room, context objects) and stops there on its
// last action.
//
// Grounding (STOP), among the objects visible here (Observation::objects,
// the boxes REVERIE gives the agent, as in DUET), by `object_names`:
//   "none" (default)  no names are read: the object with the largest total
//                     box area summed over the views it is seen in (the most
//                     prominent proposal; ties keep the first listed). The
//                     same rule as "annotations" uses when no name shares a
//                     word with the target.
//   "annotations"     the object whose annotated name (PluginContext::
//                     annotations(), capability kReadsAnnotations, so its
//                     rows are marked "(annotations)") best matches the
//                     target, ties to the larger total box area; when no
//                     name shares a word with the target, the largest object.
// The STOP decision itself reads only the Perception, so with
// roasp-clip-labels it comes from CLIP's labels, and only the `annotations`
// perceiver (an upper bound) lets the annotated names decide where to stop.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Core>

#include "mic/mic.hpp"
#include "mic/navigation/graph_memory.hpp"
#include "mic/reverie/codebook.hpp"
#include "mic/reverie/navigation_goal.hpp"
#include "mic/reverie/object_names.hpp"
#include "mic/reverie/word_vectors.hpp"

namespace {

using mic_support::name_match;

double best_match(const std::string& target, const std::vector<mic::ScoredLabel>& labels) {
  double best = 0.0;
  for (const auto& l : labels) best = std::max(best, name_match(target, l.label));
  return best;
}

// The share of `context` names that some label matches well (same head noun).
double context_share(const std::vector<std::string>& context, const std::vector<mic::ScoredLabel>& labels) {
  if (context.empty()) return 0.0;
  int seen = 0;
  for (const auto& name : context) seen += best_match(name, labels) >= 0.75 ? 1 : 0;
  return static_cast<double>(seen) / static_cast<double>(context.size());
}

class ExplorerPolicy : public mic::Policy {
 public:
  ExplorerPolicy(const mic::Params& p, mic::PluginContext& ctx)
      : lexicon_(mic_support::ObjectCodebook::load(ctx.data_path(p.get_string("codebook"))).class_names()),
        max_actions_(ctx.max_actions()),
        annotations_(mic_support::object_names_source(p, ctx, "policy/explorer")),
        stop_match_(p.get_double("stop_match")),
        stop_score_(p.get_double("stop_score")),
        toward_weight_(p.get_double("toward_weight")),
        near_weight_(p.get_double("near_weight")),
        room_weight_(p.get_double("room_weight")),
        context_weight_(p.get_double("context_weight")),
        step_weight_(p.get_double("step_weight")),
        depth_weight_(p.get_double("depth_weight")),
        distance_weight_(p.get_double("distance_weight")),
        min_stop_distance_(p.get_double("min_stop_distance")),
        semantic_weight_(p.get_double("semantic_weight")) {
    if (semantic_weight_ != 0.0)
      vectors_ = mic_support::WordVectors::load(ctx.data_path(p.get_string("glove_npy")),
                                                ctx.data_path(p.get_string("glove_vocab")));
    if (max_actions_ < 1)
      throw std::runtime_error("policy explorer: the context's max_actions() is " + std::to_string(max_actions_) +
                               "; expected at least 1");
  }

  void begin_episode(const mic::EpisodeView&, const mic::Instruction& w) override {
    memory_.clear();
    nodes_.clear();
    seen_steps_ = 0;
    step_cursor_ = 0;
    last_room_.clear();
    read_goal(w);
  }

  mic::Action act(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w) override {
    const int here = memory_.observe(obs);
    nodes_.resize(memory_.size());
    record(here, obs, perception);
    follow_steps(w, perception);

    const NodeInfo& at = nodes_[here];
    const int left = max_actions_ - obs.step;  // moves the environment still allows
    if (at.here >= stop_match_ && at.stop >= stop_score_ && at.depth >= min_stop_distance_) return ground(obs);
    if (left <= 1) return ground(obs);
    if (left <= 2) {
      const int best = best_stop_node();
      if (best >= 0 && best != here && nodes_[best].stop > at.stop) return mic::Action::move(memory_.node(best).viewpoint);
      if (best == here) return ground(obs);
    }
    const int next = best_frontier(here);
    if (next >= 0) return mic::Action::move(memory_.node(next).viewpoint);
    // Nothing left to explore: the best place seen, else here.
    const int best = best_stop_node();
    if (best >= 0 && best != here) return mic::Action::move(memory_.node(best).viewpoint);
    return ground(obs);
  }

 private:
  // What the view toward a frontier showed, scored once when it is seen
  // (the target, rooms and context are fixed for the episode).
  struct Sighting {
    int from;          // the visited node it was seen from
    double elevation;  // of the edge, radians
    double target = 0.0, context = 0.0, meaning = 0.0;  // of the objects perceived toward it
  };
  struct NodeInfo {
    bool perceived = false;
    std::string room;  // room key
    double here = 0.0, stop = 0.0;
    double depth = 0.0;  // metres from the start over the observed edges, when first perceived
    bool room_match = false;
    std::vector<Sighting> sightings;
  };

  void read_goal(const mic::Instruction& w) {
    const mic::Goal& goal = w.goal;
    target_ = !goal.object.empty() ? goal.object : lexicon_.target_in_instruction(w.high_level);
    named_rooms_ = mic_support::first_room_in_text(w.high_level);
    likely_rooms_.clear();
    if (!goal.room.empty()) {
      likely_rooms_ = mic_support::first_room_in_text(goal.room);
      if (likely_rooms_.empty()) likely_rooms_ = {mic_support::room_key(goal.room)};
    }
    queries_.clear();
    if (vectors_) {
      for (const std::string& text : {target_, join_rooms(named_rooms_), join_rooms(likely_rooms_)})
        if (!text.empty() && embed(text).norm() > 0.0) queries_.push_back(embed(text));
    }
    context_.clear();
    std::vector<std::string> context_names = lexicon_.names_in_text(w.high_level);
    context_names.insert(context_names.end(), goal.landmarks.begin(), goal.landmarks.end());
    for (const auto& name : context_names) {
      if (name_match(target_, name) < 1.0 && mic_support::first_room_in_text(name).empty() &&
          std::find(context_.begin(), context_.end(), name) == context_.end())
        context_.push_back(name);
    }
  }

  static std::string join_rooms(const std::vector<std::string>& rooms) {
    std::string out;
    for (const auto& r : rooms) out += (out.empty() ? "" : " ") + r;
    return out;
  }

  const Eigen::VectorXd& embed(const std::string& text) const {
    auto it = embedded_.find(text);
    if (it == embedded_.end()) it = embedded_.emplace(text, vectors_->embed(text)).first;
    return it->second;
  }

  // How close the labels are in meaning to the target or the rooms W names:
  // the best GloVe cosine (0 without vectors or queries).
  double semantic(const std::vector<mic::ScoredLabel>& labels) const {
    double best = 0.0;
    for (const auto& l : labels)
      for (const auto& q : queries_) best = std::max(best, q.dot(embed(l.label)));
    return best;
  }

  static bool in_rooms(const std::string& room, const std::vector<std::string>& rooms) {
    return !room.empty() && std::find(rooms.begin(), rooms.end(), room) != rooms.end();
  }

  void record(int here, const mic::Observation& obs, const mic::Perception& perception) {
    NodeInfo& n = nodes_[here];
    if (!n.perceived) {
      n.perceived = true;
      n.depth = memory_.distances_from(memory_.visit_order().front())[here];
      n.room = mic_support::room_key(perception.room);
      n.room_match = in_rooms(n.room, named_rooms_) || in_rooms(n.room, likely_rooms_);
      const bool stop_room = in_rooms(n.room, named_rooms_.empty() ? likely_rooms_ : named_rooms_);
      n.here = target_.empty() ? 0.0 : best_match(target_, perception.objects);
      n.stop = n.here + room_weight_ * (stop_room ? 1.0 : 0.0) +
               context_weight_ * context_share(context_, perception.objects);
      for (std::size_t i = 0; i < obs.candidates.size(); ++i) {
        const int to = memory_.index(obs.candidates[i].viewpoint);
        Sighting s{here, obs.candidates[i].rel_elevation};
        if (i < perception.toward_candidates.size()) {
          const auto& toward = perception.toward_candidates[i];
          s.target = target_.empty() ? 0.0 : best_match(target_, toward);
          s.context = context_share(context_, toward);
          s.meaning = semantic(toward);
        }
        nodes_[to].sightings.push_back(s);
      }
    }
  }

  // Moves the step cursor: onto the first new step when W_S grew, else one
  // step on when the perceived room changed (the cue of a static plan).
  void follow_steps(const mic::Instruction& w, const mic::Perception& perception) {
    const std::string room = mic_support::room_key(perception.room);
    if (w.steps.size() > seen_steps_) {
      step_cursor_ = seen_steps_;
      seen_steps_ = w.steps.size();
      cue_ = mic_support::parse_step(w.steps[step_cursor_].text);
    } else if (!last_room_.empty() && room != last_room_ && step_cursor_ + 1 < w.steps.size()) {
      ++step_cursor_;
      cue_ = mic_support::parse_step(w.steps[step_cursor_].text);
    } else if (w.steps.empty()) {
      cue_ = {};
    }
    last_room_ = room;
  }

  double step_score(const Sighting& s) const {
    double score = 0.0;
    if (cue_.vertical > 0 && s.elevation > 0.1) score += 1.0;
    if (cue_.vertical < 0 && s.elevation < -0.1) score += 1.0;
    const std::string& room = nodes_[s.from].room;
    const auto has = [&room](const std::vector<std::string>& keys) {
      return !room.empty() && std::find(keys.begin(), keys.end(), room) != keys.end();
    };
    if (!cue_.exit_rooms.empty() && !has(cue_.exit_rooms)) score += 1.0;
    if (!cue_.enter_rooms.empty() && has(cue_.enter_rooms)) score += 1.0;
    return score;
  }

  int best_frontier(int here) const {
    const auto dist = memory_.distances_from(here);
    const auto depth = memory_.distances_from(memory_.visit_order().front());
    int best = -1;
    double best_score = -std::numeric_limits<double>::infinity();
    for (int f : memory_.frontier()) {
      if (!std::isfinite(dist[f])) continue;
      double toward = 0, near = 0, room = 0, context = 0, step = 0, meaning = 0;
      for (const auto& s : nodes_[f].sightings) {
        toward = std::max(toward, s.target);
        near = std::max(near, nodes_[s.from].here);
        room = std::max(room, nodes_[s.from].room_match ? 1.0 : 0.0);
        context = std::max(context, s.context);
        step = std::max(step, step_score(s));  // the cue changes with the step: not cached
        meaning = std::max(meaning, s.meaning);
      }
      const double score = toward_weight_ * toward + near_weight_ * near + room_weight_ * room +
                           context_weight_ * context + step_weight_ * step + semantic_weight_ * meaning +
                           depth_weight_ * depth[f] -
                           distance_weight_ * dist[f];
      if (score > best_score) {
        best_score = score;
        best = f;
      }
    }
    return best;
  }

  // The visited node with the best stop score, preferring those at least
  // min_stop_distance from the start; -1 when no visited node shows any
  // evidence (stop score 0). Ties keep the first visited.
  int best_stop_node() const {
    int best = -1;
    const auto rank = [this](int v) { return std::make_pair(nodes_[v].depth >= min_stop_distance_, nodes_[v].stop); };
    for (int v : memory_.visit_order()) {
      if (nodes_[v].stop <= 0.0) continue;
      if (best < 0 || rank(v) > rank(best)) best = v;
    }
    return best;
  }

  mic::Action ground(const mic::Observation& obs) const {
    int best = -1;
    double best_match_score = -1.0, best_area = -1.0;
    for (const auto& o : obs.objects) {
      // Without names every object matches 0: the largest one wins.
      const double m = target_.empty() || !annotations_
                           ? 0.0
                           : name_match(target_, annotations_->object_name(obs.scan, obs.viewpoint, o.obj_id));
      double area = 0.0;
      for (const auto& b : o.boxes) area += static_cast<double>(b.w) * b.h;
      if (m > best_match_score || (m == best_match_score && area > best_area)) {
        best = o.obj_id;
        best_match_score = m;
        best_area = area;
      }
    }
    return mic::Action::stop(best);
  }

  mic_support::ObjectLexicon lexicon_;
  int max_actions_;
  const mic::Annotations* annotations_;  // object_names: annotations; else nullptr
  double stop_match_, stop_score_, toward_weight_, near_weight_, room_weight_, context_weight_, step_weight_,
      depth_weight_, distance_weight_, min_stop_distance_, semantic_weight_;
  std::optional<mic_support::WordVectors> vectors_;
  mutable std::unordered_map<std::string, Eigen::VectorXd> embedded_;  // label -> GloVe mean

  // Per episode.
  std::string target_;
  std::vector<std::string> named_rooms_, likely_rooms_, context_;
  std::vector<Eigen::VectorXd> queries_;  // embedded target and rooms
  mic_support::GraphMemory memory_;
  std::vector<NodeInfo> nodes_;  // parallel to memory_'s nodes
  std::size_t seen_steps_ = 0, step_cursor_ = 0;
  std::string last_room_;
  mic_support::StepCue cue_;
};

}  // namespace

MIC_PLUGIN(ExplorerPolicy, "explorer", "1.0.0",
           "training-free frontier explorer over a graph memory, scored by W's target, room and steps",
           mic::param("codebook", mic_support::kObjectCodebookFile, "object codebook C_obj (label -> clean name)"),
           mic::param("object_names", "none",
                      "grounding: \"none\" (the largest object) or \"annotations\" (the best name match; "
                      "reads annotated names)"),
           mic::capability_when(mic::kReadsAnnotations, "object_names", "annotations"),
           mic::param("stop_match", 0.0, "stop only where the target's name matches a perceived object this well"),
           mic::param("stop_score", 1.0, "and where the stop score (match + room + context) reaches this"),
           mic::param("toward_weight", 1.0, "frontier: target perceived in the view toward it"),
           mic::param("near_weight", 0.5, "frontier: target perceived where it was seen from"),
           mic::param("room_weight", 1.0, "frontier and stop: perceived room is the target room"),
           mic::param("context_weight", 0.5, "frontier and stop: share of W_I's other objects perceived"),
           mic::param("step_weight", 0.5, "frontier: agrees with the current step's cue"),
           mic::param("depth_weight", 0.3, "frontier: bonus per metre of its distance from the start"),
           mic::param("distance_weight", 1.0, "frontier: cost per metre of the path there"),
           mic::param("semantic_weight", 0.75, "frontier: GloVe cosine of the objects toward it to the target and rooms"),
           mic::param("glove_npy", "glove/train_glove.npy", "word vectors for semantic_weight (.npy, a row per word)"),
           mic::param("glove_vocab", "glove/train_vocab.txt", "the words of glove_npy, one a line"),
           mic::param("min_stop_distance", 5.0, "stop on evidence only this many metres (observed graph) from the start"));
