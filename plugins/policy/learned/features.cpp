#include "features.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "mic/text/text.hpp"

namespace mic_learned {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kViewStep = kPi / 6;         // 30 degrees between the 36 discretised views
constexpr double kImageW = 640.0, kImageH = 480.0;  // REVERIE's view images
constexpr double kFarMetres = 30.0;

double box_area(const mic::Box& b) { return double(b.w) * b.h; }

// The largest box of `o` (in view `view` when >= 0), or -1 when none.
int largest_box(const mic::VisibleObject& o, int view = -1) {
  int best = -1;
  double area = -1;
  for (size_t k = 0; k < o.boxes.size() && k < o.view_indices.size(); ++k) {
    if (view >= 0 && o.view_indices[k] != view) continue;
    if (box_area(o.boxes[k]) > area) area = box_area(o.boxes[k]), best = static_cast<int>(k);
  }
  return best;
}

// Adds `l` unless empty, already there or the list is full.
void add_label(std::vector<Label>& out, const Label& l) {
  if (l.empty() || out.size() >= static_cast<size_t>(kNodeLabels)) return;
  for (const auto& have : out)
    if (have.words == l.words) return;
  out.push_back(l);
}
}  // namespace

Vocabulary::Vocabulary(std::vector<std::string> words, int oov_buckets)
    : words_(std::move(words)), oov_buckets_(std::max(1, oov_buckets)) {
  for (size_t i = 0; i < words_.size(); ++i) index_.emplace(words_[i], kFirstWord + static_cast<int>(i));
}

Vocabulary Vocabulary::build(const std::map<std::string, int>& counts, int min_count, int oov_buckets) {
  std::vector<std::pair<std::string, int>> kept;
  for (const auto& [word, n] : counts)
    if (n >= min_count) kept.emplace_back(word, n);
  std::stable_sort(kept.begin(), kept.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::vector<std::string> words;
  for (auto& [word, _] : kept) words.push_back(word);
  return Vocabulary(std::move(words), oov_buckets);
}

Vocabulary Vocabulary::parse(const std::string& text, int oov_buckets) {
  std::vector<std::string> words;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) words.push_back(line);
  return Vocabulary(std::move(words), oov_buckets);
}

std::string Vocabulary::to_text() const {
  std::string out;
  for (const auto& w : words_) out += w + "\n";
  return out;
}

int Vocabulary::id(const std::string& word) const {
  auto it = index_.find(word);
  if (it != index_.end()) return it->second;
  return kFirstWord + static_cast<int>(words_.size()) + static_cast<int>(mic::fnv1a(word) % oov_buckets_);
}

std::vector<int> Vocabulary::ids(const std::string& text) const {
  std::vector<int> out;
  for (const auto& w : mic_support::words(text)) out.push_back(id(w));
  return out;
}

Label make_label(const std::string& text, const Vocabulary& vocab, double score, LabelSource source) {
  Label l;
  const std::vector<int> ids = vocab.ids(text);
  for (size_t i = 0; i < ids.size() && i < static_cast<size_t>(kLabelWords); ++i)
    l.words[i] = static_cast<std::int16_t>(ids[i]);
  l.score = static_cast<float>(score);
  l.source = static_cast<std::int8_t>(source);
  return l;
}

void count_words(const mic::Instruction& w, const mic::Observation& obs, const mic::Perception& perception,
                 const mic::Annotations* names, std::map<std::string, int>& counts) {
  auto add = [&counts](const std::string& text) {
    for (const auto& word : mic_support::words(text)) ++counts[word];
  };
  add(mic::join(w));
  add(perception.room);
  for (const auto& l : perception.objects) add(l.label);
  for (const auto& view : perception.toward_candidates)
    for (const auto& l : view) add(l.label);
  if (names)
    for (const auto& o : obs.objects) add(names->object_name(obs.scan, obs.viewpoint, o.obj_id));
}

Text encode_instruction(const mic::Instruction& w, const Vocabulary& vocab, int max_tokens) {
  Text out;
  out.ids = {Vocabulary::kCls};
  out.segment = {0};
  auto add = [&](const std::vector<int>& ids, int segment, size_t budget) {
    for (size_t i = 0; i < ids.size() && i < budget; ++i) {
      out.ids.push_back(ids[i]);
      out.segment.push_back(segment);
    }
  };
  const size_t max = static_cast<size_t>(std::max(4, max_tokens));
  // W_I and W_G get at most half each of what remains, W_S the rest (newest steps kept).
  add(vocab.ids(w.high_level), 0, (max - out.ids.size()) / 2);
  out.ids.push_back(Vocabulary::kSep);
  out.segment.push_back(1);
  add(vocab.ids(mic::render_goal(w.goal)), 1, (max - out.ids.size()) / 2);
  out.ids.push_back(Vocabulary::kSep);
  out.segment.push_back(2);
  std::vector<int> steps;
  for (size_t k = w.steps.size(); k-- > 0;) {
    std::vector<int> ids = vocab.ids(mic::render_step(k + 1, w.steps[k]));
    if (out.ids.size() + steps.size() + ids.size() > max) break;
    steps.insert(steps.begin(), ids.begin(), ids.end());
  }
  add(steps, 2, steps.size());
  return out;
}

void EpisodeState::reset() {
  memory_.clear();
  info_.clear();
  start_.clear();
  text_.reset();
}

std::vector<Label> EpisodeState::labels_here(const mic::Observation& obs, const mic::Perception& perception,
                                             const Vocabulary& vocab) const {
  std::vector<Label> out;
  for (const auto& l : perception.objects) add_label(out, make_label(l.label, vocab, l.score, kPerceived));
  if (!names_) return out;
  std::vector<std::pair<double, const mic::VisibleObject*>> by_size;
  for (const auto& o : obs.objects) {
    const int k = largest_box(o);
    by_size.push_back({k < 0 ? 0.0 : box_area(o.boxes[k]), &o});
  }
  std::stable_sort(by_size.begin(), by_size.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [_, o] : by_size)
    add_label(out, make_label(names_->object_name(obs.scan, obs.viewpoint, o->obj_id), vocab, 1.0, kAnnotated));
  return out;
}

std::vector<Label> EpisodeState::labels_toward(const mic::Observation& obs, const mic::Perception& perception,
                                               size_t cand, const Vocabulary& vocab) const {
  std::vector<Label> out;
  if (cand < perception.toward_candidates.size())
    for (const auto& l : perception.toward_candidates[cand]) add_label(out, make_label(l.label, vocab, l.score, kPerceived));
  if (!names_) return out;
  const int view = obs.candidates[cand].view_index;
  std::vector<std::pair<double, const mic::VisibleObject*>> by_size;
  for (const auto& o : obs.objects) {
    const int k = largest_box(o, view);
    if (k >= 0) by_size.push_back({box_area(o.boxes[k]), &o});
  }
  std::stable_sort(by_size.begin(), by_size.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [_, o] : by_size)
    add_label(out, make_label(names_->object_name(obs.scan, obs.viewpoint, o->obj_id), vocab, 1.0, kAnnotated));
  return out;
}

std::vector<StepInput::Object> EpisodeState::objects_here(const mic::Observation& obs, const Vocabulary& vocab) const {
  std::vector<StepInput::Object> out;
  for (const auto& o : obs.objects) {
    StepInput::Object obj;
    obj.obj_id = o.obj_id;
    if (names_) obj.name = make_label(names_->object_name(obs.scan, obs.viewpoint, o.obj_id), vocab, 1.0, kAnnotated);
    // Direction and place of the view where the object appears largest.
    const int k = largest_box(o);
    const int view = k >= 0 ? o.view_indices[k] : (o.view_indices.empty() ? 12 : o.view_indices.front());
    const mic::Box box = k >= 0 ? o.boxes[k] : mic::Box{};
    const double heading = (view % 12) * kViewStep - obs.heading, elevation = (view / 12 - 1) * kViewStep;
    obj.geometry = {static_cast<float>(std::sin(heading)),
                    static_cast<float>(std::cos(heading)),
                    static_cast<float>(std::sin(elevation)),
                    static_cast<float>(std::cos(elevation)),
                    static_cast<float>(std::min(1.0, box_area(box) / (kImageW * kImageH))),
                    static_cast<float>(o.view_indices.size()) / 12.0f,
                    static_cast<float>((box.x + box.w / 2.0) / kImageW - 0.5),
                    static_cast<float>((box.y + box.h / 2.0) / kImageH - 0.5)};
    out.push_back(std::move(obj));
  }
  return out;
}

StepInput EpisodeState::observe(const mic::Observation& obs, const mic::Perception& perception,
                                const mic::Instruction& w, const Vocabulary& vocab, int max_text, int max_actions) {
  if (memory_.size() == 0) start_ = obs.viewpoint;
  const int here = memory_.observe(obs);
  info_.resize(static_cast<size_t>(memory_.size()));
  // What is perceived at the current viewpoint replaces what was seen toward it.
  NodeInfo& cur = info_[here];
  cur.room = make_label(perception.room, vocab, perception.room_score, kPerceived);
  cur.labels = labels_here(obs, perception, vocab);
  cur.seen_step = obs.step;
  std::vector<char> adjacent(info_.size(), 0);
  for (size_t i = 0; i < obs.candidates.size(); ++i) {
    const auto& c = obs.candidates[i];
    const int n = memory_.index(c.viewpoint);
    adjacent[n] = 1;
    if (memory_.node(n).visited) continue;
    NodeInfo& info = info_[n];
    info.heading = obs.heading + c.rel_heading;
    info.elevation = obs.elevation + c.rel_elevation;
    info.seen_step = obs.step;
    info.labels = labels_toward(obs, perception, i, vocab);
  }

  StepInput in;
  if (!text_ || w != text_of_) {
    text_ = std::make_shared<const Text>(encode_instruction(w, vocab, max_text));
    text_of_ = w;
  }
  in.text = text_;
  in.nodes.emplace_back();  // STOP, filled from the current node below
  const std::vector<double> dist = memory_.distances_from(here);
  const std::vector<double> from_start = memory_.distances_from(memory_.index(start_));
  const float budget = static_cast<float>(std::max(1, max_actions));
  for (int n = 0; n < memory_.size(); ++n) {
    const NodeInfo& info = info_[n];
    StepInput::Node node;
    node.viewpoint = memory_.node(n).viewpoint;
    node.room = info.room;
    node.labels = info.labels;
    node.type = n == here ? kCurrentNode : memory_.node(n).visited ? kVisitedNode : kFrontierNode;
    node.selectable = node.type == kFrontierNode;
    const double rel = n == here ? 0.0 : info.heading - obs.heading;
    const double d = std::isfinite(dist[n]) ? std::min(dist[n], kFarMetres) : kFarMetres;
    const double s = std::isfinite(from_start[n]) ? std::min(from_start[n], kFarMetres) : kFarMetres;
    node.geometry = {static_cast<float>(std::sin(rel)),
                     static_cast<float>(std::cos(rel)),
                     static_cast<float>(std::sin(info.elevation)),
                     static_cast<float>(std::cos(info.elevation)),
                     static_cast<float>(d / 10.0),
                     static_cast<float>(adjacent[n]),
                     static_cast<float>(obs.step - info.seen_step) / budget,
                     n == here ? 1.0f : 0.0f,
                     static_cast<float>(s / 10.0),
                     static_cast<float>(obs.step) / budget,
                     static_cast<float>(info.labels.size()) / kNodeLabels};
    if (n == here) {
      in.nodes[0] = node;
      in.nodes[0].viewpoint.clear();
      in.nodes[0].type = kStopNode;
      in.nodes[0].selectable = true;
    }
    in.nodes.push_back(std::move(node));
  }
  in.objects = objects_here(obs, vocab);
  return in;
}

}  // namespace mic_learned
