// The duet policy's training fixture: learned's three small grid houses
// (learned_fixture.hpp, grid_houses.hpp) with the files DUET reads, written
// here in their real formats: connectivity files matching the graphs,
// random view features and object features (HDF5, duet_hdf5_writer.hpp;
// each object's feature fixed by its id), and a small model config.
// Vocabulary: the real bert-base-uncased one from the data root.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "duet_hdf5_writer.hpp"
#include "grid_houses.hpp"
#include "learned_fixture.hpp"
#include "plugin_loader.hpp"
#include "training/training_world.hpp"

namespace mic::testing::duet {

namespace fs = std::filesystem;

constexpr int kFeat = 16;

inline const char* const kSmallConfig = R"({"hidden_size": 32, "num_attention_heads": 2, "intermediate_size": 64,
  "num_l_layers": 1, "num_pano_layers": 1, "num_x_layers": 1, "vocab_size": 30522, "type_vocab_size": 2,
  "max_position_embeddings": 512, "image_feat_size": 16, "angle_feat_size": 4, "obj_feat_size": 16,
  "layer_norm_eps": 1e-12, "hidden_dropout_prob": 0.1, "attention_probs_dropout_prob": 0.1,
  "graph_sprels": true, "glocal_fuse": true, "hidden_act": "gelu"})";

// What the core offers the policy (learned's test context: the model folder,
// the action limit; absolute paths stay as they are).
using DuetContext = mic::testing::learned::LearnedContext;

inline std::vector<float> random_row(std::mt19937& rng, int n) {
  std::normal_distribution<float> normal(0.f, 1.f);
  std::vector<float> row(n);
  for (auto& x : row) x = normal(rng);
  return row;
}

struct Fixture {
  std::shared_ptr<const mic::core::World> world;
  fs::path dir;
  DuetContext ctx;

  explicit Fixture(const std::string& name)
      : world(mic::testing::learned::fixture_world()),
        dir(fs::temp_directory_path() / ("mic_test_duet_" + name + "_" + std::to_string(::getpid()))),
        ctx(dir / "model", nullptr) {
    fs::remove_all(dir);
    fs::create_directories(dir / "connectivity");
    write_files();
  }
  ~Fixture() { fs::remove_all(dir); }

  // The graphs as connectivity files (translation at pose[3], [7], [11]),
  // view features per viewpoint, and per viewpoint its objects (grid_houses).
  void write_files() {
    std::mt19937 rng(3);
    std::map<std::string, std::vector<std::vector<float>>> views;
    std::map<std::string, DuetObjects> objects;
    std::map<int, std::vector<float>> object_feature;
    for (const std::string scan : {"scanA", "scanB", "scanC"}) {
      nlohmann::json records = nlohmann::json::array();
      for (int i = 0; i < 9; ++i) {
        std::vector<double> pose(16, 0.0);
        pose[0] = pose[5] = pose[10] = pose[15] = 1.0;
        pose[3] = 2.0 * (i % 3), pose[7] = 2.0 * (i / 3), pose[11] = 1.5;
        std::vector<bool> linked(9, false);
        for (int j = 0; j < 9; ++j)
          linked[j] = (i / 3 == j / 3 && std::abs(i % 3 - j % 3) == 1) || (i % 3 == j % 3 && std::abs(i / 3 - j / 3) == 1);
        records.push_back({{"image_id", scan + "_v" + std::to_string(i)}, {"pose", pose}, {"included", true},
                           {"unobstructed", linked}, {"height", 1.5}});
        const std::string key = scan + "_" + scan + "_v" + std::to_string(i);
        for (int v = 0; v < 36; ++v) views[key].push_back(random_row(rng, kFeat));
        const mic::core::ObjectIndex& index = world->objects();
        DuetObjects& o = objects[key];
        for (const mic::VisibleObject& obj : index.visible(scan, scan + "_v" + std::to_string(i))) {
          const int id = obj.obj_id;
          if (!object_feature.count(id)) object_feature[id] = random_row(rng, kFeat);
          o.features.push_back(object_feature[id]);
          o.obj_ids.push_back(id);
          o.bboxes.push_back({10, 10, 60, 60});
          o.directions.push_back({0.5f * static_cast<float>(id % 5), 0.f});
          o.sizes.push_back({50, 50});
        }
      }
      std::ofstream(dir / "connectivity" / (scan + "_connectivity.json")) << records.dump();
    }
    write_duet_view_features(dir / "views.hdf5", views);
    write_duet_object_features(dir / "objects.hdf5", objects);
    std::ofstream(dir / "config.json") << kSmallConfig;
  }

  // The plugin's parameters: the files above, then `extra` (YAML map entries).
  std::string params(const std::string& extra) const {
    return "{model_config: " + (dir / "config.json").string() + ", view_features: " + (dir / "views.hdf5").string() +
           ", object_features: " + (dir / "objects.hdf5").string() + ", connectivity: " + (dir / "connectivity").string() +
           ", image_feat_size: 16, obj_feat_size: 16, device: cpu" + (extra.empty() ? "" : ", " + extra) + "}";
  }

  std::unique_ptr<mic::core::CellTrainingWorld> training(const fs::path& model_dir, const std::string& config = "{}") {
    mic::core::TrainingOptions o;
    o.checkpoint_dir = model_dir;
    o.config_json = config;
    o.seed = 7;
    o.device = "cpu";
    o.threads = 1;
    o.heldout_scans = 1;
    o.log = [](const std::string& line) { std::cerr << line << "\n"; };
    auto planners = [this] { return mic::core::PlannerChain{load_plugin<mic::Planner>("hli", "", ctx)}; };
    return std::make_unique<mic::core::CellTrainingWorld>(world, planners, std::make_shared<GridRoomPerceiver>(), o);
  }
};

inline nlohmann::json read_json_file(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

}  // namespace mic::testing::duet
