// The duet policy on a hand-built scan: the feature files (DUET's HDF5
// layout), the connectivity file, a small model config and random weights
// (save_weights) are written by the test. Whole episodes run through the
// core's stepper and end with stop_at the visited node with the best stop
// probability; a change of W re-encodes the text; bad files and parameters
// are refused naming them.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>

#include "checkpoint.hpp"
#include "duet_hdf5_writer.hpp"
#include "error_of.hpp"
#include "mic/mic.hpp"
#include "plugin_loader.hpp"
#include "policy_harness.hpp"
#include "rollout.hpp"
#include "runner/episode_loop.hpp"
#include "scratch.hpp"
#include "test_context.hpp"
#include "world/environment.hpp"

namespace {

namespace fs = std::filesystem;
using mic::core::Episode;

constexpr int kCols = 4, kRows = 3, kImage = 16, kObject = 12;
const char* kScan = "gridScan";

std::string vp(int i) { return "vp" + std::to_string(i); }
mic::core::Position position(int i) {  // a jittered grid: no ties between views
  const int r = i / kCols, c = i % kCols;
  return {2.0 * c + 0.13 * r, 2.0 * r + 0.11 * c * c, 0.05 * (r + c)};
}

nlohmann::json small_config() {
  return {{"hidden_size", 32}, {"num_attention_heads", 2}, {"intermediate_size", 48}, {"hidden_act", "gelu"},
          {"layer_norm_eps", 1e-12}, {"hidden_dropout_prob", 0.1}, {"attention_probs_dropout_prob", 0.1},
          {"vocab_size", 30522}, {"type_vocab_size", 2}, {"max_position_embeddings", 512},
          {"image_feat_size", kImage}, {"angle_feat_size", 4}, {"obj_feat_size", kObject},
          {"num_l_layers", 1}, {"num_pano_layers", 1}, {"num_x_layers", 1},
          {"graph_sprels", true}, {"glocal_fuse", true}};
}

// Everything a duet cell reads, written once per test process.
struct Files {
  fs::path root, config, weights, views, objects;
  std::shared_ptr<const mic::core::World> world;
  std::vector<Episode> episodes;
};

const Files& files() {
  static const Files f = [] {
    Files f;
    f.root = mic::testing::process_scratch() / "duet_agent";
    fs::create_directories(f.root / "connectivity");
    std::vector<std::string> ids;
    std::vector<mic::core::Position> pos;
    std::vector<std::pair<int, int>> edges;
    nlohmann::json records = nlohmann::json::array();
    for (int i = 0; i < kCols * kRows; ++i) {
      ids.push_back(vp(i));
      pos.push_back(position(i));
      if (i % kCols < kCols - 1) edges.push_back({i, i + 1});
      if (i + kCols < kCols * kRows) edges.push_back({i, i + kCols});
      std::vector<double> pose(16, 0.0);
      pose[3] = pos.back().x, pose[7] = pos.back().y, pose[11] = pos.back().z;
      records.push_back({{"image_id", ids.back()}, {"pose", pose}, {"included", true}});
    }
    std::ofstream(f.root / "connectivity" / (std::string(kScan) + "_connectivity.json")) << records.dump();
    auto scan = std::make_shared<mic::core::Scan>(mic::core::NavGraph::from_edges(kScan, ids, pos, edges));

    std::mt19937 rng(7);
    std::normal_distribution<float> normal;
    std::map<std::string, std::vector<std::vector<float>>> views;
    std::map<std::string, mic::testing::DuetObjects> objects;
    mic::core::ObjectIndex index;
    for (int i = 0; i < kCols * kRows; ++i) {
      const std::string key = std::string(kScan) + "_" + vp(i);
      for (int v = 0; v < 36; ++v) {
        views[key].emplace_back();
        for (int k = 0; k < kImage + 2; ++k) views[key].back().push_back(normal(rng));
      }
      if (i % 3 == 2) continue;  // no objects here
      mic::testing::DuetObjects o;
      for (int k = 0; k < 1 + i % 4; ++k) {  // up to 4: above max_objects 3
        o.features.emplace_back();
        for (int d = 0; d < kObject; ++d) o.features.back().push_back(normal(rng));
        o.obj_ids.push_back(100 * i + k);
        o.bboxes.push_back({0, 0, 10, 10});
        o.directions.push_back({0.5f * k, 0.1f});
        o.sizes.push_back({40.f + k, 30.f});
      }
      objects[key] = o;
      index.add(kScan, vp(i), {{{100 * i, {12}, {{0, 0, 10, 10}}}, "thing"}});
    }
    f.views = f.root / "views.hdf5";
    f.objects = f.root / "objects.hdf5";
    mic::testing::write_duet_view_features(f.views, views);
    mic::testing::write_duet_object_features(f.objects, objects);

    f.config = f.root / "config.json";
    std::ofstream(f.config) << small_config().dump();
    torch::manual_seed(3);
    mic_duet::GlocalTextPathNavCMT model(mic_duet::DuetConfig::from_json_file(f.config.string()));
    f.weights = f.root / "weights.safetensors";
    mic_duet::save_weights(model, f.weights.string());

    for (int start : {0, 5, 11}) {
      Episode e;
      e.scan = kScan;
      e.id = "p" + std::to_string(start) + "_600";
      e.instr_id = e.id + "_0";
      e.path = {vp(start), vp(6)};
      e.obj_id = 600;
      e.heading = 0.4 * start;
      e.instruction = "Go to the kitchen and clean the large mirror above the sink";
      f.episodes.push_back(e);
    }
    f.world = std::make_shared<mic::core::World>(std::map<std::string, std::shared_ptr<const mic::core::Scan>>{{kScan, scan}},
                                                 std::map<std::string, std::vector<Episode>>{{"val_seen", f.episodes}},
                                                 std::move(index));
    return f;
  }();
  return f;
}

// The cell's parameters, some replaced: "key: value, key: value".
std::string params(const std::string& replace = "") {
  const Files& f = files();
  std::map<std::string, std::string> p = {
      {"model_config", f.config.string()}, {"checkpoint", f.weights.string()},
      {"view_features", f.views.string()}, {"object_features", f.objects.string()},
      {"vocab", std::string(MIC_TEST_DATA) + "/tokenizers/bert-base-uncased/vocab.txt"},
      {"connectivity", (f.root / "connectivity").string()}, {"image_feat_size", "16"}, {"obj_feat_size", "12"},
      {"max_objects", "3"}, {"device", "cpu"}};
  std::stringstream in(replace);
  for (std::string item; std::getline(in, item, ',');) {
    const auto colon = item.find(':');
    auto trim = [](std::string t) { return t.substr(t.find_first_not_of(' '), t.find_last_not_of(' ') - t.find_first_not_of(' ') + 1); };
    p[trim(item.substr(0, colon))] = trim(item.substr(colon + 1));
  }
  std::string out = "{";
  for (const auto& [k, v] : p) out += (out.size() > 1 ? ", " : "") + k + ": " + v;
  return out + "}";
}

std::shared_ptr<mic::Policy> duet(const std::string& replace = "") {
  static mic::testing::TestContext ctx;
  return mic::testing::load_plugin<mic::Policy>("duet", params(replace), ctx);
}

TEST(DuetAgent, EpisodesRunAndStopAtTheBestStopNode) {
  const Files& f = files();
  auto policy = duet();
  for (const Episode& e : f.episodes) {
    mic::core::Agent agent;
    agent.planners.push_back(std::make_shared<mic::testing::FixedInstruction>(mic::Instruction{}));
    agent.planner_names.push_back("fixed-w");
    agent.policy = policy;
    agent.policy_name = "duet";
    agent.perceiver = std::make_shared<mic::testing::FunctionPerceiver>([](const mic::Observation&) { return mic::Perception{}; });
    agent.perceiver_name = "none";
    const auto r = mic::core::run_episode(*f.world, e, 15, agent);
    EXPECT_EQ(r.error, "") << e.instr_id;
    EXPECT_EQ(r.end_reason, "stop") << e.instr_id;
    ASSERT_FALSE(r.steps.empty());
    EXPECT_EQ(r.steps.back().action.kind, mic::Action::Kind::Stop);
    EXPECT_FALSE(r.steps.back().action.viewpoint.empty()) << "DUET names its stop node";
  }
}

// The rollout on the core's environment: the stop node is the visited node
// whose last stop probability is the highest (recomputed here from the
// step outputs), and the object is that node's best grounding logit.
TEST(DuetAgent, RolloutStopsAtTheHighestStopProbability) {
  const Files& f = files();
  mic_duet::ScanPositions positions((f.root / "connectivity").string());
  mic::features::ViewFeatureStore views(f.views, kImage);
  mic::features::ObjectFeatureStore objects(f.objects);
  mic_duet::DuetConfig config = mic_duet::DuetConfig::from_json_file(f.config.string());
  mic_duet::GlocalTextPathNavCMT model(config);
  mic_duet::load_weights(model, f.weights.string());
  model->eval();
  mic_duet::AgentOptions options;
  options.image_feat_size = kImage;
  options.obj_feat_size = kObject;
  options.max_objects = 3;
  options.max_action_len = 6;
  mic_duet::Rollout rollout(model, {&views, &objects, &positions}, options, torch::kCPU);
  torch::NoGradGuard no_grad;
  for (const Episode& e : f.episodes) {
    mic::core::Environment env(*f.world, 15);
    env.reset(e);
    rollout.reset({{e.scan, e.path.front(), e.heading}});
    rollout.set_text(0, {101, 2000 + static_cast<int64_t>(e.heading * 10), 2175, 102});
    std::map<std::string, std::pair<double, int>> last;  // node -> (stop prob, object)
    std::vector<std::string> order;
    mic::Action action;
    do {
      const mic::Observation obs = env.observe();
      const auto s = rollout.forward({&obs});
      ASSERT_EQ(s.nav_vpids[0][0], "");
      const double p = s.nav_probs[0][0].item<double>();
      int obj = -1;
      if (!s.obj_ids[0].empty())
        obj = s.obj_ids[0][s.outputs.obj_logits[0].narrow(0, s.view_lens[0] + 1, s.obj_ids[0].size()).argmax().item<int64_t>()];
      EXPECT_LE(s.obj_ids[0].size(), 3u) << "max_objects";
      if (!last.count(obs.viewpoint)) order.push_back(obs.viewpoint);
      last[obs.viewpoint] = {p, obj};
      action = rollout.act(s, mic_duet::argmax_decisions(s)).at(0);
      ASSERT_EQ(env.step(action), "") << e.instr_id;
    } while (action.kind == mic::Action::Kind::Move);
    std::string best = order.front();
    for (const auto& vp : order)
      if (last[vp].first > last[best].first) best = vp;
    EXPECT_EQ(action.viewpoint, best) << e.instr_id;
    EXPECT_EQ(action.obj_id, last[best].second) << e.instr_id;
    EXPECT_LE(rollout.step(0), options.max_action_len);
    EXPECT_EQ(rollout.duet_paths(0).front(), std::vector<std::string>{e.path.front()});
  }
}

TEST(DuetAgent, ChangedTextIsEncodedAgain) {
  const Files& f = files();
  const Episode& e = f.episodes[1];
  mic::core::Environment env(*f.world, 15);
  env.reset(e);
  const mic::Observation obs = env.observe();
  mic::Instruction w1{e.instruction, {}, {}};
  auto first_action = [&](const mic::Instruction& begin_w, const mic::Instruction& act_w) {
    auto p = duet();
    p->begin_episode(e.view(), begin_w);
    const mic::Action a = p->act(obs, {}, act_w);
    return a.viewpoint + "/" + std::to_string(a.obj_id) + "/" + (a.kind == mic::Action::Kind::Move ? "move" : "stop");
  };
  const std::string a1 = first_action(w1, w1);
  // A W_S that changes the first decision (random weights: try a few).
  std::optional<mic::Instruction> w2;
  const char* texts[] = {"Walk up the stairs", "Turn left into the bedroom", "Go down the hall past the sofa",
                         "Exit the bathroom", "Stop at the red chair", "Enter the garage", "Climb up", "Go right"};
  for (const char* t : texts) {
    mic::Instruction w = w1;
    w.steps.push_back({t, "test"});
    if (first_action(w, w) != a1) {
      w2 = w;
      break;
    }
  }
  ASSERT_TRUE(w2.has_value()) << "no W_S changed the first action; the text does not reach the model";
  EXPECT_EQ(first_action(w1, *w2), first_action(*w2, *w2)) << "W changed after begin_episode but was not re-encoded";
}

TEST(DuetAgent, RefusesBadFilesAndParameters) {
  auto error = [](const std::string& replace) { return mic::testing::error_of([&] { duet(replace); }); };
  // The message names the parameter and, for a file, the path given.
  auto names = [](const std::string& message, const std::string& param) {
    return message.find("'" + param + "'") != std::string::npos && message.find("given twice") == std::string::npos &&
           (message.find("/nonexistent/") != std::string::npos || message.find("expected") != std::string::npos ||
            message.find("wider") != std::string::npos);
  };
  EXPECT_PRED2(names, error("checkpoint: /nonexistent/w.safetensors"), "checkpoint");
  EXPECT_PRED2(names, error("view_features: /nonexistent/v.hdf5"), "view_features");
  EXPECT_PRED2(names, error("object_features: /nonexistent/o.hdf5"), "object_features");
  EXPECT_PRED2(names, error("model_config: /nonexistent/c.json"), "model_config");
  EXPECT_PRED2(names, error("vocab: /nonexistent/vocab.txt"), "vocab");
  EXPECT_PRED2(names, error("fusion: sideways"), "fusion");
  EXPECT_PRED2(names, error("device: tpu"), "device");
  EXPECT_PRED2(names, error("angle_feat_size: 6"), "angle_feat_size");
  EXPECT_PRED2(names, error("image_feat_size: 64"), "image_feat_size");
  // Weights of another shape: the key is named.
  const Files& f = files();
  nlohmann::json other = small_config();
  other["intermediate_size"] = 40;
  const fs::path config = f.root / "other_config.json";
  std::ofstream(config) << other.dump();
  const std::string wrong = error("model_config: " + config.string());
  EXPECT_NE(wrong.find("intermediate"), std::string::npos) << wrong;
  // A config without a field names the file and the field.
  nlohmann::json missing = small_config();
  missing.erase("hidden_size");
  const fs::path bad = f.root / "missing_config.json";
  std::ofstream(bad) << missing.dump();
  const std::string no_field = error("model_config: " + bad.string());
  EXPECT_NE(no_field.find("hidden_size"), std::string::npos) << no_field;
  EXPECT_NE(no_field.find("missing_config.json"), std::string::npos) << no_field;
}

}  // namespace
