#include "batch.hpp"

#include <algorithm>

namespace mic_learned {

namespace {
// Writes one label into row `at` of words [.., kLabelWords] and feats [.., 2].
template <class W, class F>
void put_label(const Label& l, W words, F feats) {
  for (int k = 0; k < kLabelWords; ++k) words[k] = l.words[k];
  feats[0] = l.score;
  feats[1] = static_cast<float>(l.source);
}
}  // namespace

Batch collate(const std::vector<const StepInput*>& steps, const torch::Device& device) {
  const int64_t B = static_cast<int64_t>(steps.size());
  int64_t L = 1, N = 1, M = 1, P = 1;
  for (const auto* s : steps) {
    L = std::max<int64_t>(L, s->text->ids.size());
    N = std::max<int64_t>(N, s->nodes.size());
    M = std::max<int64_t>(M, s->objects.size());
    for (const auto& n : s->nodes) P = std::max<int64_t>(P, n.labels.size());
  }
  const auto longs = torch::TensorOptions().dtype(torch::kLong);
  const auto bools = torch::TensorOptions().dtype(torch::kBool);
  Batch b;
  b.text = torch::zeros({B, L}, longs);
  b.segment = torch::zeros({B, L}, longs);
  b.text_pad = torch::ones({B, L}, bools);
  b.label_words = torch::zeros({B, N, P, kLabelWords}, longs);
  b.label_feats = torch::zeros({B, N, P, 2});
  b.label_pad = torch::ones({B, N, P}, bools);
  b.room_words = torch::zeros({B, N, kLabelWords}, longs);
  b.room_feats = torch::zeros({B, N, 2});
  b.room_pad = torch::ones({B, N}, bools);
  b.node_geometry = torch::zeros({B, N, kNodeGeometry});
  b.node_type = torch::zeros({B, N}, longs);
  b.node_pad = torch::ones({B, N}, bools);
  b.selectable = torch::zeros({B, N}, bools);
  b.object_words = torch::zeros({B, M, kLabelWords}, longs);
  b.object_feats = torch::zeros({B, M, 2});
  b.object_name_pad = torch::ones({B, M}, bools);
  b.object_geometry = torch::zeros({B, M, kObjectGeometry});
  b.object_pad = torch::ones({B, M}, bools);
  b.current = torch::zeros({B}, longs);
  auto t = b.text.accessor<int64_t, 2>(), sg = b.segment.accessor<int64_t, 2>();
  auto tp = b.text_pad.accessor<bool, 2>();
  auto lw = b.label_words.accessor<int64_t, 4>();
  auto lf = b.label_feats.accessor<float, 4>();
  auto lp = b.label_pad.accessor<bool, 3>();
  auto rw = b.room_words.accessor<int64_t, 3>();
  auto rf = b.room_feats.accessor<float, 3>();
  auto rp = b.room_pad.accessor<bool, 2>();
  auto ng = b.node_geometry.accessor<float, 3>();
  auto nt = b.node_type.accessor<int64_t, 2>();
  auto np = b.node_pad.accessor<bool, 2>(), sel = b.selectable.accessor<bool, 2>();
  auto ow = b.object_words.accessor<int64_t, 3>();
  auto of = b.object_feats.accessor<float, 3>();
  auto onp = b.object_name_pad.accessor<bool, 2>();
  auto og = b.object_geometry.accessor<float, 3>();
  auto op = b.object_pad.accessor<bool, 2>();
  auto cur = b.current.accessor<int64_t, 1>();
  for (int64_t i = 0; i < B; ++i) {
    const StepInput& s = *steps[i];
    for (size_t k = 0; k < s.text->ids.size(); ++k) {
      t[i][k] = s.text->ids[k];
      sg[i][k] = s.text->segment[k];
      tp[i][k] = false;
    }
    for (size_t n = 0; n < s.nodes.size(); ++n) {
      const StepInput::Node& node = s.nodes[n];
      for (size_t p = 0; p < node.labels.size(); ++p) {
        put_label(node.labels[p], lw[i][n][p], lf[i][n][p]);
        lp[i][n][p] = false;
      }
      put_label(node.room, rw[i][n], rf[i][n]);
      rp[i][n] = node.room.empty();
      for (int g = 0; g < kNodeGeometry; ++g) ng[i][n][g] = node.geometry[g];
      nt[i][n] = node.type;
      np[i][n] = false;
      sel[i][n] = node.selectable;
      if (node.type == kCurrentNode) cur[i] = static_cast<int64_t>(n);
    }
    for (size_t m = 0; m < s.objects.size(); ++m) {
      const StepInput::Object& obj = s.objects[m];
      put_label(obj.name, ow[i][m], of[i][m]);
      onp[i][m] = obj.name.empty();
      for (int g = 0; g < kObjectGeometry; ++g) og[i][m][g] = obj.geometry[g];
      op[i][m] = false;
    }
  }
  if (device.is_cpu()) return b;
  for (torch::Tensor* x : {&b.text, &b.segment, &b.text_pad, &b.label_words, &b.label_feats, &b.label_pad, &b.room_words,
                           &b.room_feats, &b.room_pad, &b.node_geometry, &b.node_type, &b.node_pad, &b.selectable,
                           &b.object_words, &b.object_feats, &b.object_name_pad, &b.object_geometry, &b.object_pad,
                           &b.current})
    *x = x->to(device);
  return b;
}

}  // namespace mic_learned
