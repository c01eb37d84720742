#include "features.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "mic/base/hash.hpp"
#include "mic/text/text.hpp"

namespace mic_learned {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kViewStep = kPi / 6;  // 30 degrees between the 36 discretised views
constexpr double kImageArea = 640.0 * 480.0;  // REVERIE's view images
constexpr size_t kMaxLabelWords = 24;         // per node bag: enough for a dozen names

void append_words(const std::string& text, const Vocabulary& vocab, std::vector<int>& out) {
  for (int id : vocab.ids(text)) {
    if (out.size() >= kMaxLabelWords) return;
    out.push_back(id);
  }
}

// The objects annotated in one view (the one facing a candidate).
std::vector<const mic::VisibleObject*> objects_in_view(const mic::Observation& obs, int view) {
  std::vector<const mic::VisibleObject*> out;
  for (const auto& o : obs.objects)
    if (std::find(o.view_indices.begin(), o.view_indices.end(), view) != o.view_indices.end()) out.push_back(&o);
  return out;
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
  return kFirstWord + static_cast<int>(words_.size()) + static_cast<int>(mic::base::fnv1a(word) % oov_buckets_);
}

std::vector<int> Vocabulary::ids(const std::string& text) const {
  std::vector<int> out;
  for (const auto& w : mic_support::words(text)) out.push_back(id(w));
  return out;
}

void count_words(const mic::Instruction& w, const mic::Observation& obs, const mic::Perception& perception,
                 std::map<std::string, int>& counts) {
  auto add = [&counts](const std::string& text) {
    for (const auto& word : mic_support::words(text)) ++counts[word];
  };
  add(mic::join(w));
  add(perception.room);
  for (const auto& l : perception.objects) add(l.label);
  for (const auto& view : perception.toward_candidates)
    for (const auto& l : view) add(l.label);
  for (const auto& o : obs.objects) add(o.name);
}

void encode_instruction(const mic::Instruction& w, const Vocabulary& vocab, int max_tokens, StepInput& out) {
  out.text = {Vocabulary::kCls};
  out.segment = {0};
  auto add = [&](const std::vector<int>& ids, int segment, size_t budget) {
    for (size_t i = 0; i < ids.size() && i < budget; ++i) {
      out.text.push_back(ids[i]);
      out.segment.push_back(segment);
    }
  };
  const size_t max = static_cast<size_t>(std::max(4, max_tokens));
  // W_I and W_G get at most half each of what remains, W_S the rest (newest steps first).
  add(vocab.ids(w.high_level), 0, (max - out.text.size()) / 2);
  out.text.push_back(Vocabulary::kSep);
  out.segment.push_back(1);
  add(vocab.ids(w.goal), 1, (max - out.text.size()) / 2);
  out.text.push_back(Vocabulary::kSep);
  out.segment.push_back(2);
  std::vector<int> steps;
  for (auto it = w.steps.rbegin(); it != w.steps.rend(); ++it) {
    std::vector<int> ids = vocab.ids(*it);
    if (out.text.size() + steps.size() + ids.size() > max) break;
    steps.insert(steps.begin(), ids.begin(), ids.end());
  }
  add(steps, 2, steps.size());
}

void EpisodeState::reset() {
  memory_.clear();
  info_.clear();
}

StepInput EpisodeState::observe(const mic::Observation& obs, const mic::Perception& perception,
                                const mic::Instruction& w, const Vocabulary& vocab, int max_text) {
  const int here = memory_.observe(obs);
  info_.resize(static_cast<size_t>(memory_.size()));
  // What is perceived at the current viewpoint replaces what was seen toward it.
  NodeInfo& cur = info_[here];
  cur.room.clear();
  cur.objects.clear();
  append_words(perception.room, vocab, cur.room);
  for (const auto& l : perception.objects) append_words(l.label, vocab, cur.objects);
  for (const auto& o : obs.objects) append_words(o.name, vocab, cur.objects);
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
    info.objects.clear();
    if (i < perception.toward_candidates.size())
      for (const auto& l : perception.toward_candidates[i]) append_words(l.label, vocab, info.objects);
    for (const auto* o : objects_in_view(obs, c.view_index)) append_words(o->name, vocab, info.objects);
  }

  StepInput in;
  encode_instruction(w, vocab, max_text, in);
  in.nodes.emplace_back();  // STOP: its token learns from the type embedding and attention
  const std::vector<double> dist = memory_.distances_from(here);
  for (int n = 0; n < memory_.size(); ++n) {
    const NodeInfo& info = info_[n];
    StepInput::Node node;
    node.viewpoint = memory_.node(n).viewpoint;
    node.room = info.room;
    node.objects = info.objects;
    node.type = n == here ? kCurrentNode : memory_.node(n).visited ? kVisitedNode : kFrontierNode;
    node.selectable = node.type == kFrontierNode;
    const double rel = info.heading - obs.heading;
    const double d = std::isfinite(dist[n]) ? dist[n] : 30.0;
    node.geometry = {static_cast<float>(std::sin(rel)),
                     static_cast<float>(std::cos(rel)),
                     static_cast<float>(std::sin(info.elevation)),
                     static_cast<float>(std::cos(info.elevation)),
                     static_cast<float>(std::min(d, 30.0) / 10.0),
                     static_cast<float>(adjacent[n]),
                     static_cast<float>(obs.step - info.seen_step) / 15.0f,
                     n == here ? 1.0f : 0.0f};
    in.nodes.push_back(std::move(node));
  }
  for (const auto& o : obs.objects) {
    StepInput::Object obj;
    obj.obj_id = o.obj_id;
    obj.name = vocab.ids(o.name);
    // Direction of the view where the object appears largest.
    int view = o.view_indices.empty() ? 12 : o.view_indices.front();
    double area = 0;
    for (size_t k = 0; k < o.boxes.size() && k < o.view_indices.size(); ++k) {
      const double a = double(o.boxes[k].w) * o.boxes[k].h;
      if (a > area) area = a, view = o.view_indices[k];
    }
    const double heading = (view % 12) * kViewStep - obs.heading, elevation = (view / 12 - 1) * kViewStep;
    obj.geometry = {static_cast<float>(std::sin(heading)),   static_cast<float>(std::cos(heading)),
                    static_cast<float>(std::sin(elevation)), static_cast<float>(std::cos(elevation)),
                    static_cast<float>(std::min(1.0, area / kImageArea)),
                    static_cast<float>(o.view_indices.size()) / 12.0f};
    in.objects.push_back(std::move(obj));
  }
  return in;
}

namespace {
// Flattened bags for embedding_bag: ids and the offset of each bag.
struct Bags {
  std::vector<int64_t> ids, offsets;
  void add(const std::vector<int>* bag) {
    offsets.push_back(static_cast<int64_t>(ids.size()));
    if (bag) ids.insert(ids.end(), bag->begin(), bag->end());
  }
  std::pair<torch::Tensor, torch::Tensor> tensors(const torch::Device& device) const {
    auto opt = torch::TensorOptions().dtype(torch::kLong);
    return {torch::tensor(ids.empty() ? std::vector<int64_t>{} : ids, opt).to(device),
            torch::tensor(offsets, opt).to(device)};
  }
};
}  // namespace

Batch collate(const std::vector<const StepInput*>& steps, const torch::Device& device) {
  const int64_t B = static_cast<int64_t>(steps.size());
  int64_t L = 1, N = 1, M = 1;
  for (const auto* s : steps) {
    L = std::max<int64_t>(L, s->text.size());
    N = std::max<int64_t>(N, s->nodes.size());
    M = std::max<int64_t>(M, s->objects.size());
  }
  auto longs = torch::TensorOptions().dtype(torch::kLong);
  auto bools = torch::TensorOptions().dtype(torch::kBool);
  torch::Tensor text = torch::zeros({B, L}, longs), segment = torch::zeros({B, L}, longs);
  torch::Tensor text_pad = torch::ones({B, L}, bools);
  torch::Tensor node_geometry = torch::zeros({B, N, kNodeGeometry}), node_type = torch::zeros({B, N}, longs);
  torch::Tensor node_pad = torch::ones({B, N}, bools), selectable = torch::zeros({B, N}, bools);
  torch::Tensor object_geometry = torch::zeros({B, M, kObjectGeometry}), object_pad = torch::ones({B, M}, bools);
  auto t = text.accessor<int64_t, 2>(), sg = segment.accessor<int64_t, 2>(), nt = node_type.accessor<int64_t, 2>();
  auto tp = text_pad.accessor<bool, 2>(), np = node_pad.accessor<bool, 2>(), sel = selectable.accessor<bool, 2>();
  auto op = object_pad.accessor<bool, 2>();
  auto ng = node_geometry.accessor<float, 3>(), og = object_geometry.accessor<float, 3>();
  Bags rooms, node_objects, names;
  for (int64_t b = 0; b < B; ++b) {
    const StepInput& s = *steps[b];
    for (size_t i = 0; i < s.text.size(); ++i) {
      t[b][i] = s.text[i];
      sg[b][i] = s.segment[i];
      tp[b][i] = false;
    }
    for (int64_t n = 0; n < N; ++n) {
      const StepInput::Node* node = n < static_cast<int64_t>(s.nodes.size()) ? &s.nodes[n] : nullptr;
      rooms.add(node ? &node->room : nullptr);
      node_objects.add(node ? &node->objects : nullptr);
      if (!node) continue;
      for (int g = 0; g < kNodeGeometry; ++g) ng[b][n][g] = node->geometry[g];
      nt[b][n] = node->type;
      np[b][n] = false;
      sel[b][n] = node->selectable;
    }
    for (int64_t m = 0; m < M; ++m) {
      const StepInput::Object* obj = m < static_cast<int64_t>(s.objects.size()) ? &s.objects[m] : nullptr;
      names.add(obj ? &obj->name : nullptr);
      if (!obj) continue;
      for (int g = 0; g < kObjectGeometry; ++g) og[b][m][g] = obj->geometry[g];
      op[b][m] = false;
    }
  }
  Batch batch;
  batch.text = text.to(device);
  batch.segment = segment.to(device);
  batch.text_pad = text_pad.to(device);
  std::tie(batch.room_ids, batch.room_offsets) = rooms.tensors(device);
  std::tie(batch.node_object_ids, batch.node_object_offsets) = node_objects.tensors(device);
  std::tie(batch.object_name_ids, batch.object_name_offsets) = names.tensors(device);
  batch.node_geometry = node_geometry.to(device);
  batch.node_type = node_type.to(device);
  batch.node_pad = node_pad.to(device);
  batch.selectable = selectable.to(device);
  batch.object_geometry = object_geometry.to(device);
  batch.object_pad = object_pad.to(device);
  return batch;
}

}  // namespace mic_learned
