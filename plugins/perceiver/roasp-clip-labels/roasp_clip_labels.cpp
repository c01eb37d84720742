// roasp-clip-labels: ROASP as the MiC authors computed it, read from their
// released CLIP ViT-B/32 outputs (room-VitB32.json: the room per viewpoint;
// obj_type_top3-VitB32.json: the top-3 objects per viewpoint), keyed
// "{scan}_{viewpoint}". The files carry labels without probabilities, so the
// scores are rank-based: room 1.0, the object at rank r (from 0) 1 / (r + 1).
// Only per-viewpoint outputs exist: toward_candidates stays empty.
#include <stdexcept>

#include "mic/mic.hpp"
#include "mic/reverie/codebook.hpp"

namespace {

class ClipLabelPerceiver : public mic::Perceiver {
 public:
  ClipLabelPerceiver(const mic::Params& p, mic::PluginContext& ctx)
      : room_file_(ctx.data_path(p.get_string("room_file"))),
        objects_file_(ctx.data_path(p.get_string("objects_file"))),
        rooms_(mic_support::read_viewpoint_labels(room_file_)),
        objects_(mic_support::read_viewpoint_labels(objects_file_)),
        top_k_(static_cast<std::size_t>(p.get_int("top_k"))) {
    if (p.get_int("top_k") < 0) throw std::runtime_error("parameter 'top_k': expected a value >= 0");
  }

  mic::Perception perceive(const mic::Observation& obs) const override {
    const std::string key = mic_support::viewpoint_key(obs.scan, obs.viewpoint);
    mic::Perception out;
    const auto& room = lookup(rooms_, room_file_, key);
    if (!room.empty()) {
      out.room = room.front();
      out.room_score = 1.0;
    }
    const auto& objects = lookup(objects_, objects_file_, key);
    for (std::size_t r = 0; r < objects.size() && r < top_k_; ++r)
      out.objects.push_back({objects[r], 1.0 / static_cast<double>(r + 1)});
    return out;
  }

 private:
  // The release covers every viewpoint of the 90 scans; a miss means the
  // wrong file (or another dataset), which must not pass for "no objects".
  static const std::vector<std::string>& lookup(const mic_support::ViewpointLabels& table, const std::string& file,
                                                const std::string& key) {
    auto it = table.find(key);
    if (it == table.end()) throw std::runtime_error(file + ": no entry for viewpoint '" + key + "'");
    return it->second;
  }

  std::string room_file_, objects_file_;
  mic_support::ViewpointLabels rooms_, objects_;
  std::size_t top_k_;
};

}  // namespace

MIC_PLUGIN(ClipLabelPerceiver, "roasp-clip-labels", "1.0.0",
           "ROASP from the MiC authors' CLIP ViT-B/32 outputs (room, top-3 objects per viewpoint)",
           mic::param("room_file", mic_support::kRoomLabelsFile, "room per viewpoint, under the data root"),
           mic::param("objects_file", mic_support::kObjectLabelsFile, "top objects per viewpoint, under the data root"),
           mic::param("top_k", 3, "objects reported (the files hold 3)"));
