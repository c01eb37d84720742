#include "mic/learned_inputs/batch.hpp"

#include <algorithm>
#include <map>
#include <unordered_map>

namespace mic_learned {

namespace {
// The distinct labels of a batch, by their words; index 0 is "no label".
class LabelTable {
 public:
  LabelTable() : rows_(1) {}
  int64_t index(const Label& l) {
    if (l.empty()) return 0;
    std::uint64_t key = 0;
    for (auto w : l.words) key = key * 65536 + static_cast<std::uint16_t>(w);
    auto [it, added] = index_.emplace(key, static_cast<int64_t>(rows_.size()));
    if (added) rows_.push_back(l.words);
    return it->second;
  }
  torch::Tensor tensor() const {
    torch::Tensor t = torch::zeros({static_cast<int64_t>(rows_.size()), kLabelWords}, torch::kLong);
    auto a = t.accessor<int64_t, 2>();
    for (size_t i = 0; i < rows_.size(); ++i)
      for (int k = 0; k < kLabelWords; ++k) a[i][k] = rows_[i][k];
    return t;
  }

 private:
  std::vector<std::array<std::int16_t, kLabelWords>> rows_;
  std::unordered_map<std::uint64_t, int64_t> index_;
};

// The distinct texts of a batch (by content: the decisions of an episode and
// of its DAgger rollouts share one).
class TextTable {
 public:
  int64_t index(const Text& t) {
    auto [it, added] = index_.emplace(std::make_pair(t.ids, t.segment), static_cast<int64_t>(rows_.size()));
    if (added) rows_.push_back(&t);
    return it->second;
  }
  const std::vector<const Text*>& rows() const { return rows_; }

 private:
  std::vector<const Text*> rows_;
  std::map<std::pair<std::vector<int>, std::vector<int>>, int64_t> index_;
};

template <class F>
void put_feats(const Label& l, F feats) {
  feats[0] = l.score;
  feats[1] = static_cast<float>(l.source);
}

// The padded widths of a batch: tokens L, nodes N, objects M, labels per
// row R, image feature widths Dv, Do (0 without features).
struct Widths {
  int64_t L = 1, N = 1, M = 1, R = 1, Dv = 0, Do = 0;
};

Widths measure(const std::vector<const StepInput*>& steps) {
  Widths w;
  for (const auto* s : steps) {
    w.L = std::max<int64_t>(w.L, s->text->ids.size());
    w.N = std::max<int64_t>(w.N, s->nodes.size());
    w.M = std::max<int64_t>(w.M, s->objects.size());
    int64_t labels = 0;
    for (const auto& n : s->nodes) {
      labels += static_cast<int64_t>(n.labels.size());
      w.Dv = std::max<int64_t>(w.Dv, n.image.dim());
    }
    for (const auto& o : s->objects) w.Do = std::max<int64_t>(w.Do, o.image.dim());
    w.R = std::max(w.R, labels);
  }
  return w;
}

// Every tensor at its padded size: zeros, pads true (nothing is real yet).
Batch allocate(int64_t B, int64_t T, const Widths& w) {
  const auto longs = torch::TensorOptions().dtype(torch::kLong);
  const auto bools = torch::TensorOptions().dtype(torch::kBool);
  Batch b;
  b.text = torch::zeros({T, w.L}, longs);
  b.segment = torch::zeros({T, w.L}, longs);
  b.text_pad = torch::ones({T, w.L}, bools);
  b.label_index = torch::zeros({B, w.R}, longs);
  b.label_feats = torch::zeros({B, w.R, 2});
  b.label_pad = torch::ones({B, w.R}, bools);
  b.label_owner = torch::zeros({B, w.R}, longs);
  b.room_index = torch::zeros({B, w.N}, longs);
  b.room_feats = torch::zeros({B, w.N, 2});
  b.room_pad = torch::ones({B, w.N}, bools);
  b.node_geometry = torch::zeros({B, w.N, kNodeGeometry});
  b.node_cues = torch::zeros({B, w.N, kCueFeatures});
  b.node_image = torch::zeros({B, w.N, w.Dv});
  b.object_image = torch::zeros({B, w.M, w.Do});
  b.node_type = torch::zeros({B, w.N}, longs);
  b.node_pad = torch::ones({B, w.N}, bools);
  b.selectable = torch::zeros({B, w.N}, bools);
  b.object_index = torch::zeros({B, w.M}, longs);
  b.object_feats = torch::zeros({B, w.M, 2});
  b.object_name_pad = torch::ones({B, w.M}, bools);
  b.object_geometry = torch::zeros({B, w.M, kObjectGeometry});
  b.object_pad = torch::ones({B, w.M}, bools);
  b.object_target_match = torch::zeros({B, w.M});
  b.current = torch::zeros({B}, longs);
  return b;
}

void fill_texts(Batch& b, const TextTable& texts) {
  auto t = b.text.accessor<int64_t, 2>(), sg = b.segment.accessor<int64_t, 2>();
  auto tp = b.text_pad.accessor<bool, 2>();
  for (size_t i = 0; i < texts.rows().size(); ++i) {
    const Text& text = *texts.rows()[i];
    for (size_t k = 0; k < text.ids.size(); ++k) {
      t[i][k] = text.ids[k];
      sg[i][k] = text.segment[k];
      tp[i][k] = false;
    }
  }
}

// Row i's nodes: their labels packed one after the other, rooms, geometry, cues, types.
void fill_nodes(Batch& b, int64_t i, const StepInput& s, LabelTable& table, const Widths& w) {
  auto lw = b.label_index.accessor<int64_t, 2>(), lo = b.label_owner.accessor<int64_t, 2>();
  auto lf = b.label_feats.accessor<float, 3>();
  auto lp = b.label_pad.accessor<bool, 2>();
  auto rw = b.room_index.accessor<int64_t, 2>(), nt = b.node_type.accessor<int64_t, 2>();
  auto rf = b.room_feats.accessor<float, 3>(), ng = b.node_geometry.accessor<float, 3>();
  auto nc = b.node_cues.accessor<float, 3>();
  auto rp = b.room_pad.accessor<bool, 2>(), np = b.node_pad.accessor<bool, 2>(), sel = b.selectable.accessor<bool, 2>();
  int64_t r = 0;
  for (size_t n = 0; n < s.nodes.size(); ++n) {
    const StepInput::Node& node = s.nodes[n];
    for (const Label& label : node.labels) {
      lw[i][r] = table.index(label);
      put_feats(label, lf[i][r]);
      lp[i][r] = false;
      lo[i][r++] = static_cast<int64_t>(n);
    }
    rw[i][n] = table.index(node.room);
    put_feats(node.room, rf[i][n]);
    rp[i][n] = node.room.empty();
    for (int g = 0; g < kNodeGeometry; ++g) ng[i][n][g] = node.geometry[g];
    for (int c = 0; c < kCueFeatures; ++c) nc[i][n][c] = node.cues[c];
    if (!node.image.empty()) node.image.write(b.node_image.data_ptr<float>() + (i * w.N + static_cast<int64_t>(n)) * w.Dv);
    nt[i][n] = node.type;
    np[i][n] = false;
    sel[i][n] = node.selectable;
    if (node.type == kCurrentNode) b.current.accessor<int64_t, 1>()[i] = static_cast<int64_t>(n);
  }
}

void fill_objects(Batch& b, int64_t i, const StepInput& s, LabelTable& table, const Widths& w) {
  auto ow = b.object_index.accessor<int64_t, 2>();
  auto of = b.object_feats.accessor<float, 3>(), og = b.object_geometry.accessor<float, 3>();
  auto onp = b.object_name_pad.accessor<bool, 2>(), op = b.object_pad.accessor<bool, 2>();
  auto otm = b.object_target_match.accessor<float, 2>();
  for (size_t m = 0; m < s.objects.size(); ++m) {
    const StepInput::Object& obj = s.objects[m];
    ow[i][m] = table.index(obj.name);
    put_feats(obj.name, of[i][m]);
    onp[i][m] = obj.name.empty();
    for (int g = 0; g < kObjectGeometry; ++g) og[i][m][g] = obj.geometry[g];
    op[i][m] = false;
    otm[i][m] = obj.target_match;
    if (!obj.image.empty()) obj.image.write(b.object_image.data_ptr<float>() + (i * w.M + static_cast<int64_t>(m)) * w.Do);
  }
}
}  // namespace

Batch collate(const std::vector<const StepInput*>& steps, const torch::Device& device) {
  TextTable texts;
  std::vector<int64_t> text_row;
  for (const auto* s : steps) text_row.push_back(texts.index(*s->text));
  const Widths w = measure(steps);
  const int64_t B = static_cast<int64_t>(steps.size());
  Batch b = allocate(B, static_cast<int64_t>(texts.rows().size()), w);
  b.text_row = torch::tensor(text_row, torch::TensorOptions().dtype(torch::kLong));
  fill_texts(b, texts);
  LabelTable table;
  for (int64_t i = 0; i < B; ++i) {
    fill_nodes(b, i, *steps[i], table, w);
    fill_objects(b, i, *steps[i], table, w);
  }
  b.label_table = table.tensor();
  if (device.is_cpu()) return b;
  for (auto& [name, x] : named_tensors(b)) *x = x->to(device);
  return b;
}

std::vector<std::pair<std::string, torch::Tensor*>> named_tensors(Batch& b) {
  return {{"text", &b.text},
          {"segment", &b.segment},
          {"text_pad", &b.text_pad},
          {"text_row", &b.text_row},
          {"label_table", &b.label_table},
          {"label_index", &b.label_index},
          {"label_feats", &b.label_feats},
          {"label_pad", &b.label_pad},
          {"label_owner", &b.label_owner},
          {"room_index", &b.room_index},
          {"room_feats", &b.room_feats},
          {"room_pad", &b.room_pad},
          {"node_geometry", &b.node_geometry},
          {"node_type", &b.node_type},
          {"node_pad", &b.node_pad},
          {"selectable", &b.selectable},
          {"node_cues", &b.node_cues},
          {"node_image", &b.node_image},
          {"object_image", &b.object_image},
          {"object_index", &b.object_index},
          {"object_feats", &b.object_feats},
          {"object_name_pad", &b.object_name_pad},
          {"object_geometry", &b.object_geometry},
          {"object_pad", &b.object_pad},
          {"object_target_match", &b.object_target_match},
          {"current", &b.current}};
}

c10::Dict<std::string, torch::Tensor> as_dict(Batch& b) {
  c10::Dict<std::string, torch::Tensor> named;
  for (const auto& [name, tensor] : named_tensors(b)) named.insert(name, *tensor);
  return named;
}

int best_object(const StepInput& input, const torch::Tensor& object_scores) {
  if (input.objects.empty()) return -1;
  const int64_t obj = object_scores.slice(0, 0, static_cast<int64_t>(input.objects.size())).argmax().item<int64_t>();
  return input.objects[static_cast<size_t>(obj)].obj_id;
}

mic::Action decide(Decider& decider, const StepInput& input, const torch::Tensor& action_scores,
                   const torch::Tensor& object_scores) {
  const torch::Tensor probs = torch::softmax(action_scores.to(torch::kCPU, torch::kDouble), 0).contiguous();
  const double* p = probs.data_ptr<double>();
  return decider.decide(input, std::vector<double>(p, p + probs.numel()), best_object(input, object_scores));
}

}  // namespace mic_learned
