#include "batch.hpp"

#include <algorithm>

namespace mic_learned {

std::array<float, 3> MatchTable::match(const Label& l, const Text& text) const {
  std::array<float, 3> best{0, 0, 0};
  if (l.empty()) return best;
  const int64_t V = cos.size(0);
  const float* c = cos.data_ptr<float>();
  for (int16_t w : l.words) {
    if (w <= 0 || w >= V) continue;
    const float* row = c + static_cast<int64_t>(w) * V;
    for (size_t t = 0; t < text.ids.size(); ++t) {
      const int id = text.ids[t];
      if (id < Vocabulary::kFirstWord || id >= V) continue;  // [CLS], [SEP]
      const int s = text.segment[t];
      best[s] = std::max(best[s], row[id]);
    }
  }
  return best;
}

namespace {
// Flattened bags for embedding_bag: ids and the offset of each bag.
struct Bags {
  std::vector<int64_t> ids, offsets;
  void add(const Label* l) {
    offsets.push_back(static_cast<int64_t>(ids.size()));
    if (!l) return;
    for (int16_t w : l->words)
      if (w > 0) ids.push_back(w);
  }
  void add(const std::vector<Label>& labels) {
    offsets.push_back(static_cast<int64_t>(ids.size()));
    for (const auto& l : labels)
      for (int16_t w : l.words)
        if (w > 0) ids.push_back(w);
  }
  void pad() { offsets.push_back(static_cast<int64_t>(ids.size())); }
  std::pair<torch::Tensor, torch::Tensor> tensors() const {
    auto opt = torch::TensorOptions().dtype(torch::kLong);
    return {torch::tensor(ids.empty() ? std::vector<int64_t>{} : ids, opt), torch::tensor(offsets, opt)};
  }
};

// Best and mean per segment over a node's labels, its room's best, and how many labels it has.
std::array<float, kNodeMatch> node_match(const StepInput::Node& node, const Text& text, const MatchTable& table) {
  std::array<float, kNodeMatch> f{};
  for (const auto& l : node.labels) {
    const auto m = table.match(l, text);
    for (int s = 0; s < 3; ++s) {
      f[s] = std::max(f[s], m[s]);
      f[3 + s] += m[s] / static_cast<float>(node.labels.size());
    }
  }
  const auto room = table.match(node.room, text);
  for (int s = 0; s < 3; ++s) f[6 + s] = room[s];
  f[9] = static_cast<float>(node.labels.size()) / kNodeLabels;
  return f;
}
}  // namespace

Batch collate(const std::vector<const StepInput*>& steps, const MatchTable& table, const torch::Device& device) {
  const int64_t B = static_cast<int64_t>(steps.size());
  int64_t L = 1, N = 1, M = 1;
  for (const auto* s : steps) {
    L = std::max<int64_t>(L, s->text->ids.size());
    N = std::max<int64_t>(N, s->nodes.size());
    M = std::max<int64_t>(M, s->objects.size());
  }
  const auto longs = torch::TensorOptions().dtype(torch::kLong);
  const auto bools = torch::TensorOptions().dtype(torch::kBool);
  Batch b;
  b.text = torch::zeros({B, L}, longs);
  b.segment = torch::zeros({B, L}, longs);
  b.text_pad = torch::ones({B, L}, bools);
  b.node_match = torch::zeros({B, N, kNodeMatch});
  b.node_geometry = torch::zeros({B, N, kNodeGeometry});
  b.node_type = torch::zeros({B, N}, longs);
  b.node_pad = torch::ones({B, N}, bools);
  b.selectable = torch::zeros({B, N}, bools);
  b.current = torch::zeros({B}, longs);
  b.object_match = torch::zeros({B, M, kObjectMatch});
  b.object_geometry = torch::zeros({B, M, kObjectGeometry});
  b.object_pad = torch::ones({B, M}, bools);
  auto t = b.text.accessor<int64_t, 2>(), sg = b.segment.accessor<int64_t, 2>();
  auto tp = b.text_pad.accessor<bool, 2>();
  auto nm = b.node_match.accessor<float, 3>(), ng = b.node_geometry.accessor<float, 3>();
  auto nt = b.node_type.accessor<int64_t, 2>();
  auto np = b.node_pad.accessor<bool, 2>(), sel = b.selectable.accessor<bool, 2>();
  auto cur = b.current.accessor<int64_t, 1>();
  auto om = b.object_match.accessor<float, 3>(), og = b.object_geometry.accessor<float, 3>();
  auto op = b.object_pad.accessor<bool, 2>();
  Bags labels, rooms, names;
  for (int64_t i = 0; i < B; ++i) {
    const StepInput& s = *steps[i];
    for (size_t k = 0; k < s.text->ids.size(); ++k) {
      t[i][k] = s.text->ids[k];
      sg[i][k] = s.text->segment[k];
      tp[i][k] = false;
    }
    for (int64_t n = 0; n < N; ++n) {
      if (n >= static_cast<int64_t>(s.nodes.size())) {
        labels.pad();
        rooms.pad();
        continue;
      }
      const StepInput::Node& node = s.nodes[static_cast<size_t>(n)];
      labels.add(node.labels);
      rooms.add(&node.room);
      const auto f = node_match(node, *s.text, table);
      for (int k = 0; k < kNodeMatch; ++k) nm[i][n][k] = f[k];
      for (int g = 0; g < kNodeGeometry; ++g) ng[i][n][g] = node.geometry[g];
      nt[i][n] = node.type;
      np[i][n] = false;
      sel[i][n] = node.selectable;
      if (node.type == kCurrentNode) cur[i] = n;
    }
    for (int64_t m = 0; m < M; ++m) {
      if (m >= static_cast<int64_t>(s.objects.size())) {
        names.pad();
        continue;
      }
      const StepInput::Object& obj = s.objects[static_cast<size_t>(m)];
      names.add(&obj.name);
      const auto f = table.match(obj.name, *s.text);
      for (int k = 0; k < kObjectMatch; ++k) om[i][m][k] = f[k];
      for (int g = 0; g < kObjectGeometry; ++g) og[i][m][g] = obj.geometry[g];
      op[i][m] = false;
    }
  }
  std::tie(b.label_ids, b.label_offsets) = labels.tensors();
  std::tie(b.room_ids, b.room_offsets) = rooms.tensors();
  std::tie(b.name_ids, b.name_offsets) = names.tensors();
  if (device.is_cpu()) return b;
  for (torch::Tensor* x : {&b.text, &b.segment, &b.text_pad, &b.label_ids, &b.label_offsets, &b.room_ids, &b.room_offsets,
                           &b.node_match, &b.node_geometry, &b.node_type, &b.node_pad, &b.selectable, &b.current,
                           &b.name_ids, &b.name_offsets, &b.object_match, &b.object_geometry, &b.object_pad})
    *x = x->to(device);
  return b;
}

}  // namespace mic_learned
