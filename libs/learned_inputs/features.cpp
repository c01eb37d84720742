#include "mic/learned_inputs/features.hpp"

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

constexpr size_t kCueTexts = 24;  // label texts kept per node for the cues

void add_text(std::vector<std::pair<std::string, bool>>& out, const std::string& text, bool annotated) {
  if (text.empty() || out.size() >= kCueTexts) return;
  for (const auto& have : out)
    if (have.first == text && have.second == annotated) return;
  out.emplace_back(text, annotated);
}

bool in_rooms(const std::string& key, const std::vector<std::string>& rooms) {
  return !key.empty() && std::find(rooms.begin(), rooms.end(), key) != rooms.end();
}

// Adds `l` unless empty, already there or the list is full.
void add_label(std::vector<Label>& out, const Label& l) {
  if (l.empty() || out.size() >= static_cast<size_t>(kNodeLabels)) return;
  for (const auto& have : out)
    if (have.words == l.words) return;
  out.push_back(l);
}
}  // namespace

void ImageRef::write(float* out) const {
  const int d = dim();
  std::fill(out, out + d, 0.0f);
  if (!matrix || matrix->rows == 0) return;
  if (row >= 0) {
    std::copy(matrix->row(row), matrix->row(row) + d, out);
    return;
  }
  for (int r = 0; r < matrix->rows; ++r)
    for (int k = 0; k < d; ++k) out[k] += matrix->row(r)[k];
  for (int k = 0; k < d; ++k) out[k] /= static_cast<float>(matrix->rows);
}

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

TargetCues TargetCues::read(const mic::Instruction& w, const mic_support::ObjectLexicon& lexicon) {
  TargetCues c;
  c.target = !w.goal.object.empty() ? w.goal.object : lexicon.target_in_instruction(w.high_level);
  c.named_rooms = mic_support::first_room_in_text(w.high_level);
  if (!w.goal.room.empty()) {
    c.likely_rooms = mic_support::first_room_in_text(w.goal.room);
    if (c.likely_rooms.empty()) c.likely_rooms = {mic_support::room_key(w.goal.room)};
  }
  std::vector<std::string> names = lexicon.names_in_text(w.high_level);
  names.insert(names.end(), w.goal.landmarks.begin(), w.goal.landmarks.end());
  for (const auto& name : names)
    if (mic_support::name_match(c.target, name) < 1.0 && mic_support::first_room_in_text(name).empty() &&
        std::find(c.context.begin(), c.context.end(), name) == c.context.end())
      c.context.push_back(name);
  if (!w.steps.empty()) c.step = mic_support::parse_step(w.steps.back().text);
  return c;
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
  std::shared_ptr<const mic::features::ObjectFeatures> feats;
  if (sources_.objects) feats = sources_.objects->get(obs.scan, obs.viewpoint);
  for (const auto& o : obs.objects) {
    StepInput::Object obj;
    obj.obj_id = o.obj_id;
    if (feats) {  // DUET's object files keep the objects it could crop (large enough): others have none
      auto at = std::find(feats->obj_ids.begin(), feats->obj_ids.end(), o.obj_id);
      if (at != feats->obj_ids.end())
        obj.image = {std::shared_ptr<const mic::features::Matrix>(feats, &feats->features),
                     static_cast<int>(at - feats->obj_ids.begin())};
    }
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
  cur.room_text = mic_support::room_key(perception.room);
  std::shared_ptr<const mic::features::Matrix> panorama;
  if (sources_.views) panorama = sources_.views->get(obs.scan, obs.viewpoint);
  cur.image = {panorama, -1};
  cur.texts.clear();
  for (const auto& l : perception.objects) add_text(cur.texts, l.label, false);
  if (names_)
    for (const auto& o : obs.objects) add_text(cur.texts, names_->object_name(obs.scan, obs.viewpoint, o.obj_id), true);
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
    if (panorama) info.image = {panorama, std::clamp(c.view_index, 0, panorama->rows - 1)};
    if (std::find(info.observers.begin(), info.observers.end(), here) == info.observers.end()) {
      info.observers.push_back(here);
      if (i < perception.toward_candidates.size())
        for (const auto& l : perception.toward_candidates[i]) add_text(info.texts, l.label, false);
      if (names_)
        for (const auto& o : obs.objects)
          if (largest_box(o, c.view_index) >= 0)
            add_text(info.texts, names_->object_name(obs.scan, obs.viewpoint, o.obj_id), true);
    }
  }

  StepInput in;
  in.here = obs.viewpoint;
  in.step = obs.step;
  if (!text_ || w != text_of_) {
    text_ = std::make_shared<const Text>(encode_instruction(w, vocab, max_text));
    text_of_ = w;
    if (lexicon_) cues_ = TargetCues::read(w, *lexicon_);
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
    node.image = info.image;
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
  if (lexicon_) add_cues(in, obs, here);
  return in;
}

void EpisodeState::add_cues(StepInput& in, const mic::Observation& obs, int here) const {
  if (cues_.target.empty() && cues_.named_rooms.empty() && cues_.likely_rooms.empty()) return;
  // The target's best match among a node's texts: [perceived, annotated].
  std::vector<std::array<double, 2>> match(info_.size(), {0.0, 0.0});
  std::vector<double> context(info_.size(), 0.0);
  for (size_t n = 0; n < info_.size(); ++n) {
    int found = 0;
    for (const auto& [text, annotated] : info_[n].texts) {
      if (!cues_.target.empty())
        match[n][annotated] = std::max(match[n][annotated], mic_support::name_match(cues_.target, text));
      for (const auto& name : cues_.context) found += mic_support::name_match(name, text) >= 1.0;
    }
    if (!cues_.context.empty()) context[n] = std::min(1.0, double(found) / cues_.context.size());
  }
  for (size_t k = 1; k < in.nodes.size(); ++k) {
    const size_t n = k - 1;  // nodes[k] is memory node k-1
    const NodeInfo& info = info_[n];
    double near = 0;  // the best match at a viewpoint it was seen from (or its own, once visited)
    std::string room = info.room_text;
    for (int o : info.observers) {
      near = std::max({near, match[o][0], match[o][1]});
      if (room.empty()) room = info_[o].room_text;
    }
    if (!info.room_text.empty()) near = std::max({near, match[n][0], match[n][1]});
    const double vertical = cues_.step.vertical * (info.elevation > 0.1 ? 1.0 : info.elevation < -0.1 ? -1.0 : 0.0);
    const double best = std::max(match[n][0], match[n][1]);
    in.nodes[k].cues = {static_cast<float>(match[n][0]),
                        static_cast<float>(match[n][1]),
                        static_cast<float>(near),
                        in_rooms(room, cues_.named_rooms) ? 1.0f : 0.0f,
                        in_rooms(room, cues_.likely_rooms) ? 1.0f : 0.0f,
                        static_cast<float>(context[n]),
                        static_cast<float>(static_cast<int>(n) == here ? 0.0 : vertical),
                        best >= 1.0 ? 1.0f : 0.0f};
  }
  in.nodes[0].cues = in.nodes[static_cast<size_t>(here) + 1].cues;
  if (!names_ || cues_.target.empty()) return;
  for (auto& o : in.objects)
    o.target_match = static_cast<float>(mic_support::name_match(cues_.target, names_->object_name(obs.scan, obs.viewpoint, o.obj_id)));
}

}  // namespace mic_learned
