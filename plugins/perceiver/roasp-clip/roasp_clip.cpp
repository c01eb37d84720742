// roasp-clip: the ROASP computation itself (paper, Sec. 3.3), for users who
// have CLIP features. Inputs, all under the data root:
// - features: the 36 view features of each viewpoint, a CLIP-ViL TSV or a
//   folder of {scan}_{viewpoint}.npy (see mic/reverie/view_features.hpp);
// - room_embeddings / object_embeddings: .npy [C x D] text embeddings of
//   "a photo of a {class}", one row per class, with the class-name lists
//   room_classes / object_classes beside them (same order, one per row).
// With L2-normalised features, p_v(c) = softmax_c(scale * f_text(c) . f_view(v))
// for each view v; room = argmax_c mean_v p_v(c), objects = the top-k classes
// of mean_v p_v(c) over the object codebook. Scores are those mean
// probabilities; toward_candidates holds the top-k of p_v for the view v
// facing each candidate. A viewpoint is computed on first use, then kept.
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Dense>

#include "mic/base/io.hpp"
#include "mic/mic.hpp"
#include "mic/reverie/codebook.hpp"
#include "mic/reverie/ranking.hpp"
#include "mic/reverie/view_features.hpp"

namespace {

using mic_support::MatrixRF;

// Class names and their L2-normalised text embeddings.
struct Codebook {
  std::vector<std::string> names;
  MatrixRF text;  // [C x D]

  static Codebook load(const std::string& npy, const std::string& names_file) {
    Codebook c;
    c.names = mic_support::read_class_names(names_file);
    c.text = mic_support::read_npy_float(npy);
    if (static_cast<std::size_t>(c.text.rows()) != c.names.size())
      throw mic::base::InputError(npy, "shape", std::to_string(c.text.rows()) + " rows, but " + names_file +
                                                     " names " + std::to_string(c.names.size()) + " classes");
    c.text.rowwise().normalize();
    return c;
  }
};

struct ViewpointResult {
  std::string room;
  double room_score = 0.0;
  std::vector<mic::ScoredLabel> objects;
  std::vector<std::vector<mic::ScoredLabel>> per_view;  // [36][top-k]
};

class ClipPerceiver : public mic::Perceiver {
 public:
  ClipPerceiver(const mic::Params& p, mic::PluginContext& ctx)
      : features_(mic_support::ViewFeatures::open(ctx.data_path(p.get_string("features")))),
        rooms_(Codebook::load(ctx.data_path(p.get_string("room_embeddings")), ctx.data_path(p.get_string("room_classes")))),
        objects_(Codebook::load(ctx.data_path(p.get_string("object_embeddings")),
                                ctx.data_path(p.get_string("object_classes")))),
        scale_(static_cast<float>(p.get_double("logit_scale"))),
        top_k_(static_cast<std::size_t>(std::max<std::int64_t>(0, p.get_int("top_k")))) {
    if (p.get_int("top_k") < 0) throw std::runtime_error("parameter 'top_k': expected a value >= 0");
    if (rooms_.text.cols() != objects_.text.cols())
      throw std::runtime_error("roasp-clip: room embeddings have " + std::to_string(rooms_.text.cols()) +
                               " dimensions, object embeddings " + std::to_string(objects_.text.cols()));
  }

  mic::Perception perceive(const mic::Observation& obs) const override {
    const auto result = at(obs.scan, obs.viewpoint);
    mic::Perception out;
    out.room = result->room;
    out.room_score = result->room_score;
    out.objects = result->objects;
    for (const auto& c : obs.candidates) {
      if (c.view_index < 0 || c.view_index >= mic_support::kViewsPerViewpoint)
        throw std::runtime_error("roasp-clip: candidate " + c.viewpoint + " has view index " +
                                 std::to_string(c.view_index) + ", expected 0..35");
      out.toward_candidates.push_back(result->per_view[static_cast<std::size_t>(c.view_index)]);
    }
    return out;
  }

 private:
  std::shared_ptr<const ViewpointResult> at(const std::string& scan, const std::string& viewpoint) const {
    const std::string key = mic_support::viewpoint_key(scan, viewpoint);
    {
      std::shared_lock<std::shared_mutex> lock(mutex_);
      auto it = memo_.find(key);
      if (it != memo_.end()) return it->second;
    }
    auto result = std::make_shared<const ViewpointResult>(compute(scan, viewpoint));
    std::unique_lock<std::shared_mutex> lock(mutex_);
    return memo_.emplace(key, std::move(result)).first->second;
  }

  // Row-wise softmax of scale * views . text^T: [36 x C] probabilities.
  MatrixRF probabilities(const MatrixRF& views, const Codebook& book) const {
    MatrixRF logits = scale_ * (views * book.text.transpose());
    logits.colwise() -= logits.rowwise().maxCoeff();
    logits = logits.array().exp().matrix();
    logits.array().colwise() /= logits.rowwise().sum().array();
    return logits;
  }

  std::vector<mic::ScoredLabel> top(const Eigen::VectorXd& scores, const Codebook& book, std::size_t k) const {
    std::vector<mic::ScoredLabel> out;
    for (int i : mic_support::top_indices(scores, k)) out.push_back({book.names[static_cast<std::size_t>(i)], scores[i]});
    return out;
  }

  ViewpointResult compute(const std::string& scan, const std::string& viewpoint) const {
    MatrixRF views = features_.read(scan, viewpoint);
    if (views.cols() != rooms_.text.cols())
      throw std::runtime_error(features_.path() + ": " + mic_support::viewpoint_key(scan, viewpoint) + ": features have " +
                               std::to_string(views.cols()) + " dimensions, the text embeddings " +
                               std::to_string(rooms_.text.cols()));
    views.rowwise().normalize();
    ViewpointResult r;
    const Eigen::VectorXd room_mean = probabilities(views, rooms_).colwise().mean().transpose().cast<double>();
    const auto best_room = top(room_mean, rooms_, 1);
    r.room = best_room.front().label;
    r.room_score = best_room.front().score;
    const MatrixRF object_p = probabilities(views, objects_);
    r.objects = top(object_p.colwise().mean().transpose().cast<double>(), objects_, top_k_);
    for (Eigen::Index v = 0; v < object_p.rows(); ++v)
      r.per_view.push_back(top(object_p.row(v).transpose().cast<double>(), objects_, top_k_));
    return r;
  }

  mic_support::ViewFeatures features_;
  Codebook rooms_, objects_;
  float scale_;
  std::size_t top_k_;
  mutable std::shared_mutex mutex_;
  mutable std::unordered_map<std::string, std::shared_ptr<const ViewpointResult>> memo_;
};

}  // namespace

MIC_PLUGIN(ClipPerceiver, "roasp-clip", "1.0.0",
           "ROASP from CLIP view features: room = argmax of mean softmax over 36 views, top-k objects",
           mic::required("features", mic::ParamType::String,
                         "36 view features per viewpoint: a CLIP-ViL .tsv or a folder of {scan}_{viewpoint}.npy"),
           mic::required("room_embeddings", mic::ParamType::String, "room text embeddings, .npy [C x D]"),
           mic::required("room_classes", mic::ParamType::String, "room names, one per row of room_embeddings"),
           mic::required("object_embeddings", mic::ParamType::String, "object text embeddings, .npy [C x D]"),
           mic::required("object_classes", mic::ParamType::String, "object names, one per row of object_embeddings"),
           mic::param("top_k", 3, "objects reported (3 in the paper)"),
           mic::param("logit_scale", 100.0, "CLIP's logit scale applied to the cosine similarities"));
