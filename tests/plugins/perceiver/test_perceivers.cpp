// The perceiver plugins, loaded as `mic` loads them: roasp-clip-labels and
// annotations on real viewpoints, roasp-clip on features this test generates
// (TSV and .npy) against an independent computation, and none.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mic/formats/npy.hpp"
#include "plugin_loader.hpp"
#include "scratch.hpp"
#include "test_context.hpp"

namespace fs = std::filesystem;
using mic::testing::load_plugin;
using mic::testing::TestContext;

namespace {

const char* kScan = "17DRP5sb8fy";
const char* kViewpoint = "10c252c90fa24ef3b698c6f54d984c5c";

mic::Observation at(const std::string& scan, const std::string& viewpoint) {
  mic::Observation obs;
  obs.scan = scan;
  obs.viewpoint = viewpoint;
  return obs;
}

fs::path scratch_dir(const std::string& name) {
  fs::path dir = mic::testing::process_scratch() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST(NonePerceiver, PerceivesNothing) {
  TestContext ctx;
  auto p = load_plugin<mic::Perceiver>("none", "", ctx);
  auto obs = at(kScan, kViewpoint);
  obs.candidates.push_back({"x", 0, 0, 1, 12});
  obs.objects.push_back({1, {12}, {{0, 0, 10, 10}}});
  const auto out = p->perceive(obs);
  EXPECT_TRUE(out.room.empty());
  EXPECT_TRUE(out.objects.empty());
  EXPECT_TRUE(out.toward_candidates.empty());
}

TEST(ClipLabelsPerceiver, ReadsTheAuthorsOutputsForKnownViewpoints) {
  TestContext ctx;
  auto p = load_plugin<mic::Perceiver>("roasp-clip-labels", "", ctx);
  // Values as in room-VitB32.json / obj_type_top3-VitB32.json.
  auto out = p->perceive(at(kScan, kViewpoint));
  EXPECT_EQ(out.room, "lounge");
  EXPECT_DOUBLE_EQ(out.room_score, 1.0);
  ASSERT_EQ(out.objects.size(), 3u);
  EXPECT_EQ(out.objects[0].label, "ceiling bedroom entry");
  EXPECT_EQ(out.objects[1].label, "ceiling inset for fan");
  EXPECT_EQ(out.objects[2].label, "floor room above");
  EXPECT_DOUBLE_EQ(out.objects[1].score, 0.5);
  EXPECT_TRUE(out.toward_candidates.empty());

  out = p->perceive(at(kScan, "0e92a69a50414253a23043758f111cec"));
  EXPECT_EQ(out.room, "diningbooth");
  EXPECT_EQ(out.objects[1].label, "kitchen center island");
  out = p->perceive(at(kScan, "51857544c192476faebf212acb1b3d90"));
  EXPECT_EQ(out.room, "bedroom");
  EXPECT_EQ(out.objects[1].label, "room divider");
}

TEST(ClipLabelsPerceiver, TopKAndUnknownViewpoint) {
  TestContext ctx;
  auto p = load_plugin<mic::Perceiver>("roasp-clip-labels", "{top_k: 1}", ctx);
  EXPECT_EQ(p->perceive(at(kScan, kViewpoint)).objects.size(), 1u);
  try {
    p->perceive(at(kScan, "not-a-viewpoint"));
    FAIL() << "an unknown viewpoint was perceived";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("room-VitB32.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not-a-viewpoint"), std::string::npos) << e.what();
  }
}

TEST(AnnotationsPerceiver, RanksByBoxAreaHereAndTowardCandidates) {
  mic::testing::MapAnnotations names;
  names.set("s", "v", 1, "kitchen cabinet");
  names.set("s", "v", 2, "bed");
  names.set("s", "v", 3, "window#frame");
  names.set("s", "v", 4, "bed");
  TestContext ctx;
  ctx.annotations_ = &names;
  const auto& info = mic::testing::find_plugin(mic::PluginKind::Perceiver, "annotations");
  ctx.grant_declared(info.descriptor, mic::testing::plugin_params(info, ""));
  EXPECT_EQ(info.descriptor.possible_capabilities(), unsigned{mic::kReadsAnnotations});
  auto p = load_plugin<mic::Perceiver>("annotations", "", ctx);
  auto obs = at("s", "v");
  obs.objects.push_back({1, {3, 4}, {{0, 0, 10, 10}, {0, 0, 10, 20}}});  // 300
  obs.objects.push_back({2, {12}, {{0, 0, 20, 20}}});                    // 400
  obs.objects.push_back({3, {4}, {{0, 0, 5, 10}}});                      // 50
  obs.objects.push_back({4, {13}, {{0, 0, 5, 10}}});                     // +50 (same name)
  obs.candidates.push_back({"a", 0, 0, 1, 4});
  obs.candidates.push_back({"b", 0, 0, 1, 30});
  const auto out = p->perceive(obs);
  ASSERT_EQ(out.objects.size(), 3u);
  EXPECT_EQ(out.objects[0].label, "bed");
  EXPECT_NEAR(out.objects[0].score, 450.0 / 800.0, 1e-12);
  EXPECT_EQ(out.objects[1].label, "kitchen cabinet");
  EXPECT_EQ(out.objects[2].label, "window frame");  // via the codebook
  ASSERT_EQ(out.toward_candidates.size(), 2u);
  ASSERT_EQ(out.toward_candidates[0].size(), 2u);  // view 4: the cabinet (200) and the window frame (50)
  EXPECT_EQ(out.toward_candidates[0][0].label, "kitchen cabinet");
  EXPECT_NEAR(out.toward_candidates[0][0].score, 0.8, 1e-12);
  EXPECT_TRUE(out.toward_candidates[1].empty());
  EXPECT_TRUE(out.room.empty());  // no room table named
  // An object the annotations do not name is an error, not an empty label.
  obs.objects.push_back({5, {4}, {{0, 0, 1, 1}}});
  EXPECT_THROW(p->perceive(obs), std::runtime_error);
}

TEST(AnnotationsPerceiver, WithoutTheNamesGrantedItRefusesToStart) {
  mic::testing::MapAnnotations names;
  TestContext ctx;
  ctx.annotations_ = &names;
  ctx.granted_ = mic::testing::kAllCapabilities & ~unsigned{mic::kReadsAnnotations};
  try {
    load_plugin<mic::Perceiver>("annotations", "", ctx);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("kReadsAnnotations"), std::string::npos) << e.what();
  }
}

TEST(Perceivers, OnlyTheAnnotationsPerceiverIsGrantedNames) {
  // Through the loader as the core grants: what the descriptor declares for the parameters.
  mic::testing::MapAnnotations names;
  for (const char* name : {"none", "roasp-clip-labels", "annotations"}) {
    TestContext ctx;
    ctx.annotations_ = &names;
    const auto& info = mic::testing::find_plugin(mic::PluginKind::Perceiver, name);
    ctx.grant_declared(info.descriptor, mic::testing::plugin_params(info, ""));
    load_plugin<mic::Perceiver>(name, "", ctx);
    EXPECT_EQ(ctx.annotations() != nullptr, std::string(name) == "annotations") << name;
  }
}

TEST(AnnotationsPerceiver, RealViewpointMatchesTheBBoxFile) {
  // The observation as the environment builds it, from the published BBox file.
  const std::string vp = "00ebbf3782c64d74aaf7dd39cd561175";  // a bathroom with 12 annotated objects
  const std::string file = std::string(MIC_TEST_DATA) + "/reverie/BBox/" + kScan + "_" + vp + ".json";
  const auto j = nlohmann::json::parse(std::ifstream(file));
  auto obs = at(kScan, vp);
  mic::testing::MapAnnotations names;
  std::map<std::string, double> area;
  for (const auto& [id, o] : j.at(vp).items()) {
    mic::VisibleObject v;
    v.obj_id = std::stoi(id);
    std::string name = o.at("name").get<std::string>();
    std::replace(name.begin(), name.end(), '#', ' ');
    names.set(kScan, vp, v.obj_id, name);
    for (std::size_t k = 0; k < o.at("visible_pos").size(); ++k) {
      const auto& b = o.at("bbox2d")[k];
      v.view_indices.push_back(o.at("visible_pos")[k].get<int>());
      v.boxes.push_back({b[0].get<int>(), b[1].get<int>(), b[2].get<int>(), b[3].get<int>()});
      area[name] += b[2].get<double>() * b[3].get<double>();
    }
    if (!v.view_indices.empty()) obs.objects.push_back(v);
  }
  ASSERT_FALSE(obs.objects.empty());
  const auto largest = std::max_element(area.begin(), area.end(), [](auto& a, auto& b) { return a.second < b.second; });
  TestContext ctx;
  ctx.annotations_ = &names;
  auto p = load_plugin<mic::Perceiver>("annotations", "{clean_names: false, top_k: 5, room_file: "
                                                      "mic/ROASP/room-VitB32.json}",
                                       ctx);
  const auto out = p->perceive(obs);
  ASSERT_FALSE(out.objects.empty());
  EXPECT_EQ(out.objects[0].label, largest->first);
  EXPECT_EQ(out.objects[0].label, "mirror");
  EXPECT_LE(out.objects.size(), 5u);
  for (std::size_t k = 1; k < out.objects.size(); ++k) EXPECT_GE(out.objects[k - 1].score, out.objects[k].score);
  EXPECT_EQ(out.room, "bathroom");  // the user-given room table
}

// ---- roasp-clip on generated features -------------------------------------------

namespace {

std::string base64(const std::string& bytes) {
  static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (unsigned char)bytes[i] << 16 | (unsigned char)bytes[i + 1] << 8 | (unsigned char)bytes[i + 2];
    out += {a[v >> 18], a[(v >> 12) & 63], a[(v >> 6) & 63], a[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = (unsigned char)bytes[i] << 16;
    out += {a[v >> 18], a[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (unsigned char)bytes[i] << 16 | (unsigned char)bytes[i + 1] << 8;
    out += {a[v >> 18], a[(v >> 12) & 63], a[(v >> 6) & 63], '='};
  }
  return out;
}

using Matrix = std::vector<std::vector<double>>;

Matrix random_matrix(std::mt19937& rng, int rows, int cols) {
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix m(rows, std::vector<double>(cols));
  for (auto& r : m)
    for (auto& x : r) x = n(rng);
  return m;
}

mic_support::MatrixRF to_eigen(const Matrix& m) {
  mic_support::MatrixRF e(m.size(), m[0].size());
  for (std::size_t r = 0; r < m.size(); ++r)
    for (std::size_t c = 0; c < m[0].size(); ++c) e(r, c) = static_cast<float>(m[r][c]);
  return e;
}

// p[v][c] = softmax_c(100 cos(text_c, view_v)), the paper's formula, in double.
Matrix view_probabilities(const Matrix& views, const Matrix& text) {
  auto cosine = [](const std::vector<double>& a, const std::vector<double>& b) {
    double ab = 0, aa = 0, bb = 0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      ab += a[k] * b[k];
      aa += a[k] * a[k];
      bb += b[k] * b[k];
    }
    return ab / std::sqrt(aa * bb);
  };
  Matrix p;
  for (const auto& v : views) {
    std::vector<double> logits;
    for (const auto& t : text) logits.push_back(100.0 * cosine(t, v));
    const double mx = *std::max_element(logits.begin(), logits.end());
    double sum = 0;
    for (auto& l : logits) sum += (l = std::exp(l - mx));
    for (auto& l : logits) l /= sum;
    p.push_back(logits);
  }
  return p;
}

std::vector<double> mean_over_views(const Matrix& p) {
  std::vector<double> m(p[0].size(), 0.0);
  for (const auto& row : p)
    for (std::size_t c = 0; c < row.size(); ++c) m[c] += row[c] / p.size();
  return m;
}

std::vector<int> order_of(const std::vector<double>& s) {
  std::vector<int> idx(s.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](int a, int b) { return s[a] > s[b]; });
  return idx;
}

struct ClipFixture {
  fs::path dir;
  std::vector<std::string> rooms{"bathroom", "bedroom", "kitchen", "hallway"};
  std::vector<std::string> objects{"bed", "sink", "sofa", "lamp", "oven", "towel"};
  Matrix room_text, object_text;
  std::map<std::string, Matrix> views;  // viewpoint -> [36 x D]
};

// Two viewpoints whose views lean toward room 2 ("kitchen") and room 1
// ("bedroom"), written as a CLIP-ViL TSV and as a folder of .npy files.
ClipFixture make_clip_fixture(const std::string& name) {
  ClipFixture f;
  f.dir = scratch_dir(name);
  std::mt19937 rng(7);
  const int dim = 16;
  f.room_text = random_matrix(rng, 4, dim);
  f.object_text = random_matrix(rng, 6, dim);
  std::normal_distribution<double> noise(0.0, 0.05);
  const std::map<std::string, int> lean{{"vpA", 2}, {"vpB", 1}};
  for (const auto& [vp, room] : lean) {
    Matrix m = random_matrix(rng, 36, dim);
    for (int v = 0; v < 36; ++v)
      for (int d = 0; d < dim; ++d) m[v][d] = 0.02 * m[v][d] + f.room_text[room][d] + 0.3 * f.object_text[v % 6][d];
    f.views[vp] = m;
  }
  mic_support::write_npy((f.dir / "rooms.npy").string(), to_eigen(f.room_text));
  mic_support::write_npy((f.dir / "objects.npy").string(), to_eigen(f.object_text));
  std::ofstream(f.dir / "rooms.txt") << "bathroom\nbedroom\nkitchen\nhallway\n";
  std::ofstream(f.dir / "objects.json") << nlohmann::json(f.objects).dump();
  std::ofstream tsv(f.dir / "features.tsv");
  fs::create_directories(f.dir / "npy");
  for (const auto& [vp, m] : f.views) {
    const auto e = to_eigen(m);
    const std::string bytes(reinterpret_cast<const char*>(e.data()), e.size() * sizeof(float));
    tsv << "scanX\t" << vp << "\t640\t480\t60\t" << base64(bytes) << "\n";
    mic_support::write_npy((f.dir / "npy" / ("scanX_" + vp + ".npy")).string(), e);
  }
  return f;
}

std::string clip_params(const ClipFixture& f, const std::string& features) {
  return "{features: '" + (f.dir / features).string() + "', room_embeddings: '" + (f.dir / "rooms.npy").string() +
         "', room_classes: '" + (f.dir / "rooms.txt").string() + "', object_embeddings: '" +
         (f.dir / "objects.npy").string() + "', object_classes: '" + (f.dir / "objects.json").string() + "'}";
}

}  // namespace

TEST(ClipPerceiver, MatchesAnIndependentComputationFromTsvAndNpy) {
  const ClipFixture f = make_clip_fixture("clip_match");
  TestContext ctx;
  for (const char* features : {"features.tsv", "npy"}) {
    SCOPED_TRACE(features);
    auto p = load_plugin<mic::Perceiver>("roasp-clip", clip_params(f, features), ctx);
    for (const auto& [vp, views] : f.views) {
      SCOPED_TRACE(vp);
      auto obs = at("scanX", vp);
      obs.candidates.push_back({"n1", 0, 0, 1, 5});
      obs.candidates.push_back({"n2", 0, 0, 1, 20});
      const auto out = p->perceive(obs);

      const auto room_mean = mean_over_views(view_probabilities(views, f.room_text));
      const int room = order_of(room_mean)[0];
      EXPECT_EQ(out.room, f.rooms[room]);
      EXPECT_NEAR(out.room_score, room_mean[room], 1e-4);

      const Matrix object_p = view_probabilities(views, f.object_text);
      const auto object_mean = mean_over_views(object_p);
      const auto order = order_of(object_mean);
      ASSERT_EQ(out.objects.size(), 3u);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(out.objects[k].label, f.objects[order[k]]);
        EXPECT_NEAR(out.objects[k].score, object_mean[order[k]], 1e-4);
      }
      ASSERT_EQ(out.toward_candidates.size(), 2u);
      for (int c = 0; c < 2; ++c) {
        const int view = obs.candidates[c].view_index;
        const auto view_order = order_of(object_p[view]);
        ASSERT_EQ(out.toward_candidates[c].size(), 3u);
        EXPECT_EQ(out.toward_candidates[c][0].label, f.objects[view_order[0]]);
        EXPECT_NEAR(out.toward_candidates[c][0].score, object_p[view][view_order[0]], 1e-4);
      }
    }
    EXPECT_EQ(p->perceive(at("scanX", "vpA")).room, "kitchen");  // the known answer the fixture builds in
    EXPECT_EQ(p->perceive(at("scanX", "vpB")).room, "bedroom");
  }
}

TEST(ClipPerceiver, RefusesMismatchedInputs) {
  const ClipFixture f = make_clip_fixture("clip_refuse");
  TestContext ctx;
  std::ofstream(f.dir / "rooms.txt") << "bathroom\nbedroom\nkitchen\n";  // 3 names for 4 rows
  try {
    load_plugin<mic::Perceiver>("roasp-clip", clip_params(f, "features.tsv"), ctx);
    FAIL() << "3 names for 4 embedding rows were accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("rooms.npy"), std::string::npos) << e.what();
  }
  std::ofstream(f.dir / "rooms.txt") << "bathroom\nbedroom\nkitchen\nhallway\n";
  auto p = load_plugin<mic::Perceiver>("roasp-clip", clip_params(f, "features.tsv"), ctx);
  EXPECT_THROW(p->perceive(at("scanX", "unknown")), std::runtime_error);
}
