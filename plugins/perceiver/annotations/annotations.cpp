// annotations: an upper-bound perceiver from the REVERIE object annotations
// (Observation::objects, the objects annotated as visible from here, named
// through PluginContext::annotations(): it declares kReadsAnnotations, so
// every row that uses it is marked "(annotations)").
// Objects: the annotated names (through the MiC codebook by default), most
// prominent first = largest box area summed over the 36 views (an object seen
// in several views counts each box; objects sharing a name are summed); the
// score is that area's share of all annotated area here. Toward a candidate:
// the same ranking over the one view facing it (Candidate::view_index).
// Room: from a user-given per-viewpoint table ({"{scan}_{viewpoint}": [room]},
// the format of room-VitB32.json) if one is named, else none; a viewpoint
// missing from that table has no room.
#include <algorithm>
#include <map>
#include <optional>
#include <stdexcept>

#include "mic/mic.hpp"
#include "mic/reverie/codebook.hpp"
#include "mic/text/text.hpp"

namespace {

class AnnotationPerceiver : public mic::Perceiver {
 public:
  AnnotationPerceiver(const mic::Params& p, mic::PluginContext& ctx)
      : top_k_(static_cast<std::size_t>(std::max<std::int64_t>(0, p.get_int("top_k")))),
        annotations_(ctx.annotations()) {
    if (!annotations_)
      throw std::runtime_error("perceiver annotations: the context offers no mic::Annotations (the descriptor "
                               "declares kReadsAnnotations; is the core granting it?)");
    if (p.get_int("top_k") < 0) throw std::runtime_error("parameter 'top_k': expected a value >= 0");
    if (p.get_bool("clean_names")) codebook_ = mic_support::ObjectCodebook::load(ctx.data_path(p.get_string("codebook")));
    if (!p.get_string("room_file").empty())
      rooms_ = mic_support::read_viewpoint_labels(ctx.data_path(p.get_string("room_file")));
  }

  mic::Perception perceive(const mic::Observation& obs) const override {
    mic::Perception out;
    if (rooms_) {
      auto it = rooms_->find(mic_support::viewpoint_key(obs.scan, obs.viewpoint));
      if (it != rooms_->end() && !it->second.empty()) {
        out.room = it->second.front();
        out.room_score = 1.0;
      }
    }
    const std::vector<std::string> names = names_of(obs);
    out.objects = ranked(obs, names, -1);
    out.toward_candidates.reserve(obs.candidates.size());
    for (const auto& c : obs.candidates) out.toward_candidates.push_back(ranked(obs, names, c.view_index));
    return out;
  }

 private:
  // The reported name of each visible object, parallel to obs.objects.
  std::vector<std::string> names_of(const mic::Observation& obs) const {
    std::vector<std::string> out;
    out.reserve(obs.objects.size());
    for (const auto& o : obs.objects) {
      const std::string name = annotations_->object_name(obs.scan, obs.viewpoint, o.obj_id);
      if (name.empty())
        throw std::runtime_error("perceiver annotations: object " + std::to_string(o.obj_id) + " visible from " +
                                 obs.scan + "/" + obs.viewpoint + " has no annotated name");
      out.push_back(codebook_ ? codebook_->clean(name) : mic_support::normalize_name(name));
    }
    return out;
  }

  // Names by summed box area, over all views (view < 0) or one view.
  std::vector<mic::ScoredLabel> ranked(const mic::Observation& obs, const std::vector<std::string>& names,
                                       int view) const {
    std::map<std::string, double> area;  // ordered: ties fall to the name, deterministically
    double total = 0.0;
    for (std::size_t i = 0; i < obs.objects.size(); ++i) {
      const auto& o = obs.objects[i];
      double a = 0.0;
      for (std::size_t k = 0; k < o.view_indices.size() && k < o.boxes.size(); ++k) {
        if (view >= 0 && o.view_indices[k] != view) continue;
        a += static_cast<double>(o.boxes[k].w) * static_cast<double>(o.boxes[k].h);
      }
      // An object seen only through zero-area boxes still counts as visible.
      const bool seen = view < 0 ? !o.view_indices.empty()
                                 : std::find(o.view_indices.begin(), o.view_indices.end(), view) != o.view_indices.end();
      if (!seen) continue;
      area[names[i]] += a;
      total += a;
    }
    std::vector<mic::ScoredLabel> out;
    for (const auto& [name, a] : area) out.push_back({name, total > 0.0 ? a / total : 0.0});
    std::stable_sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.score > y.score; });
    if (out.size() > top_k_) out.resize(top_k_);
    return out;
  }

  std::size_t top_k_;
  const mic::Annotations* annotations_;
  std::optional<mic_support::ObjectCodebook> codebook_;
  std::optional<mic_support::ViewpointLabels> rooms_;
};

}  // namespace

MIC_PLUGIN(AnnotationPerceiver, "annotations", "1.0.0",
           "upper bound: objects from the REVERIE annotations visible here (largest area first)",
           mic::capability(mic::kReadsAnnotations),
           mic::param("top_k", 3, "objects reported, here and toward each candidate"),
           mic::param("clean_names", true, "map annotated labels through the MiC codebook"),
           mic::param("codebook", mic_support::kObjectCodebookFile, "label -> clean name, under the data root"),
           mic::param("room_file", "", "optional room table {\"{scan}_{viewpoint}\": [room]}; empty = no room"));
