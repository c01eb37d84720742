// The learned policy's target cues (features.hpp TargetCues) on one
// hand-made observation: which node sees the target, in which room, with
// which step cue; what changes without annotated names and without cues.
#include <gtest/gtest.h>

#include <unistd.h>

#include <map>

#include "duet_hdf5_writer.hpp"
#include "mic/learned_inputs/features.hpp"
#include "scratch.hpp"

namespace {
using mic_learned::kCueFeatures;

class Names : public mic::Annotations {
 public:
  std::string object_name(const std::string&, const std::string&, int obj_id) const override {
    static const std::map<int, std::string> names = {{1, "towel"}, {2, "lamp"}};
    auto it = names.find(obj_id);
    return it == names.end() ? "" : it->second;
  }
};

struct Scene {
  mic::Observation obs;
  mic::Perception perception;
  mic::Instruction w;
  Scene() {
    obs.scan = "s";
    obs.viewpoint = "A";
    obs.candidates = {{"B", 0.0, 0.0, 2.0, 12}, {"C", 1.0, 0.5, 2.0, 25}};
    obs.objects = {{1, {12}, {{0, 0, 100, 100}}}, {2, {25}, {{0, 0, 50, 50}}}};
    perception.room = "bathroom";
    perception.objects = {{"sink", 0.9}};
    perception.toward_candidates = {{{"mirror", 0.5}}, {{"bed", 0.5}}};
    w.high_level = "Go to the bathroom and bring the towel";
    w.steps = {{"Walk up the stairs", "test"}};
  }
  mic_learned::StepInput observe(mic_learned::FeatureSources sources) const {
    mic_learned::EpisodeState state(sources);
    return state.observe(obs, perception, w, mic_learned::Vocabulary({}, 4), 32, 15);
  }
};

// Node order: STOP, then the graph memory's nodes in the order observed.
const mic_learned::StepInput::Node& node(const mic_learned::StepInput& in, const std::string& viewpoint) {
  for (size_t k = 1; k < in.nodes.size(); ++k)
    if (in.nodes[k].viewpoint == viewpoint) return in.nodes[k];
  throw std::runtime_error("no node " + viewpoint);
}

TEST(LearnedFeatures, TargetCuesMarkTheFrontierTowardTheTargetAndTheNamedRoom) {
  const Scene scene;
  const Names names;
  const mic_support::ObjectLexicon lexicon({"towel", "lamp", "sink", "bed", "mirror"});
  const auto in = scene.observe({&names, &lexicon});
  const auto& b = node(in, "B").cues;
  const auto& c = node(in, "C").cues;
  EXPECT_FLOAT_EQ(b[0], 0.0f) << "the perceived label toward B is a mirror";
  EXPECT_FLOAT_EQ(b[1], 1.0f) << "the annotated towel is in B's view";
  EXPECT_FLOAT_EQ(b[7], 1.0f);
  EXPECT_FLOAT_EQ(b[2], 1.0f) << "seen from A, where the towel is in view";
  EXPECT_FLOAT_EQ(b[3], 1.0f) << "seen from a bathroom, the room W_I names";
  EXPECT_FLOAT_EQ(b[6], 0.0f) << "B is level";
  EXPECT_FLOAT_EQ(c[1], 0.0f) << "a lamp toward C";
  EXPECT_FLOAT_EQ(c[7], 0.0f);
  EXPECT_FLOAT_EQ(c[6], 1.0f) << "C lies up, and the step says up the stairs";
  EXPECT_EQ(in.nodes[0].cues, node(in, "A").cues) << "STOP carries the current node's cues";
  ASSERT_EQ(in.objects.size(), 2u);
  EXPECT_FLOAT_EQ(in.objects[0].target_match, 1.0f);
  EXPECT_FLOAT_EQ(in.objects[1].target_match, 0.0f);
}

TEST(LearnedFeatures, WithoutNamesOnlyPerceivedLabelsCountAndWithoutCuesNothing) {
  Scene scene;
  scene.perception.toward_candidates[1] = {{"towels", 0.4}};  // CLIP names the target toward C
  const mic_support::ObjectLexicon lexicon({"towel", "lamp", "sink", "bed", "mirror"});
  const auto in = scene.observe({nullptr, &lexicon});
  EXPECT_FLOAT_EQ(node(in, "B").cues[1], 0.0f) << "no annotated names read";
  EXPECT_FLOAT_EQ(node(in, "C").cues[0], 1.0f) << "'towels' matches 'towel'";
  EXPECT_FLOAT_EQ(node(in, "C").cues[1], 0.0f);
  for (const auto& o : in.objects) EXPECT_FLOAT_EQ(o.target_match, 0.0f);

  const Names names;
  const auto plain = scene.observe({&names, nullptr});
  for (const auto& n : plain.nodes)
    for (int k = 0; k < kCueFeatures; ++k) EXPECT_FLOAT_EQ(n.cues[k], 0.0f) << n.viewpoint << " cue " << k;
}

TEST(LearnedFeatures, GoalObjectAndRoomComeFromWG) {
  Scene scene;
  scene.w.high_level = "Go to the kitchen";
  scene.w.goal.object = "towel";
  scene.w.goal.room = "bathroom";
  const Names names;
  const mic_support::ObjectLexicon lexicon({"towel", "lamp"});
  const auto in = scene.observe({&names, &lexicon});
  EXPECT_FLOAT_EQ(node(in, "B").cues[1], 1.0f) << "W_G's object is the target";
  EXPECT_FLOAT_EQ(node(in, "B").cues[3], 0.0f) << "W_I names a kitchen";
  EXPECT_FLOAT_EQ(node(in, "B").cues[4], 1.0f) << "W_G's room";
}

TEST(LearnedFeatures, ImageRefsAreARowOrThePanoramaMean) {
  auto m = std::make_shared<mic::features::Matrix>();
  m->rows = 3;
  m->cols = 2;
  m->values = {1, 2, 3, 4, 8, 12};
  float out[2];
  mic_learned::ImageRef{m, 1}.write(out);
  EXPECT_FLOAT_EQ(out[0], 3);
  EXPECT_FLOAT_EQ(out[1], 4);
  mic_learned::ImageRef{m, -1}.write(out);
  EXPECT_FLOAT_EQ(out[0], 4);
  EXPECT_FLOAT_EQ(out[1], 6);
}

// DUET's files (generated in their layout): the current node carries its
// panorama, a frontier the view the candidate is seen in, an object its row;
// an object the file lacks carries none.
TEST(LearnedFeatures, DuetViewAndObjectFeaturesReachTheirNodesAndObjects) {
  const auto dir = mic::testing::process_scratch();
  std::vector<std::vector<float>> views(36, std::vector<float>(5));
  for (int v = 0; v < 36; ++v)
    for (int k = 0; k < 5; ++k) views[v][k] = static_cast<float>(100 * v + k);
  mic::testing::write_duet_view_features(dir / "views.hdf5", {{"s_A", views}});
  mic::testing::DuetObjects objects;
  objects.features = {{7, 7, 7}};
  objects.obj_ids = {2};
  objects.bboxes = {{0, 0, 50, 50}};
  objects.directions = {{0, 0}};
  objects.sizes = {{50, 50}};
  mic::testing::write_duet_object_features(dir / "objects.hdf5", {{"s_A", objects}});
  const mic::features::ViewFeatureStore view_store(dir / "views.hdf5", 4);
  const mic::features::ObjectFeatureStore object_store(dir / "objects.hdf5");

  const Scene scene;
  mic_learned::FeatureSources sources;
  sources.views = &view_store;
  sources.objects = &object_store;
  const auto in = scene.observe(sources);
  const auto& here = node(in, "A").image;
  ASSERT_FALSE(here.empty());
  EXPECT_EQ(here.row, -1);
  EXPECT_EQ(here.dim(), 4) << "image_feat_size columns";
  EXPECT_EQ(node(in, "B").image.row, 12) << "B is seen in view 12";
  EXPECT_EQ(node(in, "C").image.row, 25);
  float row[4];
  node(in, "C").image.write(row);
  EXPECT_FLOAT_EQ(row[0], 2500);
  EXPECT_FLOAT_EQ(row[3], 2503);
  EXPECT_EQ(in.nodes[0].image.row, -1) << "STOP is the current node";
  ASSERT_EQ(in.objects.size(), 2u);
  EXPECT_TRUE(in.objects[0].image.empty()) << "object 1 is not in the file";
  ASSERT_FALSE(in.objects[1].image.empty());
  EXPECT_EQ(in.objects[1].image.dim(), 3);

  // A viewpoint the view file lacks is an error naming the file and the key.
  Scene elsewhere;
  elsewhere.obs.viewpoint = "Z";
  try {
    elsewhere.observe(sources);
    FAIL() << "a viewpoint without view features was read";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("views.hdf5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("s_Z"), std::string::npos) << e.what();
  }
}

}  // namespace
