// DUET's feature files read as published, on small files written in exactly
// DUET's layout (tests/support/duet_hdf5_writer.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <thread>

#include "duet_hdf5_writer.hpp"
#include "mic/base/io.hpp"
#include "mic/features/duet_hdf5.hpp"

namespace {
namespace fs = std::filesystem;
using mic::features::ObjectFeatureStore;
using mic::features::ViewFeatureStore;
using mic::testing::DuetObjects;

class DuetHdf5 : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("mic_test_features_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // 36 views x D, value = key index * 1000 + view * 10 + column.
  static std::vector<std::vector<float>> views(int key_index, int rows, int cols) {
    std::vector<std::vector<float>> out(rows, std::vector<float>(cols));
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) out[r][c] = static_cast<float>(key_index * 1000 + r * 10 + c);
    return out;
  }
  static DuetObjects objects(std::vector<long long> ids) {
    DuetObjects o;
    for (size_t i = 0; i < ids.size(); ++i) {
      o.features.push_back(std::vector<float>(6, static_cast<float>(i + 1)));
      o.bboxes.push_back({1.f * i, 2, 3, 4});
      o.directions.push_back({0.5f * i, -0.25f});
      o.sizes.push_back({10, 20.f + i});
    }
    o.obj_ids = std::move(ids);
    return o;
  }
  template <class F>
  static std::string error_of(F&& f) {
    try {
      f();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(DuetHdf5, ViewFeaturesKeepTheFirstImageFeatSizeColumns) {
  const fs::path file = dir_ / "views.hdf5";
  mic::testing::write_duet_view_features(file, {{"scanA_vp1", views(1, 36, 8)}, {"scanA_vp2", views(2, 36, 8)}});
  ViewFeatureStore store(file, 5);
  EXPECT_EQ(store.keys(), (std::vector<std::string>{"scanA_vp1", "scanA_vp2"}));
  EXPECT_TRUE(store.contains("scanA", "vp2"));
  EXPECT_FALSE(store.contains("scanA", "vp3"));
  const auto m = store.get("scanA", "vp2");
  ASSERT_EQ(m->rows, 36);
  ASSERT_EQ(m->cols, 5);
  EXPECT_EQ(m->row(0)[0], 2000.f);
  EXPECT_EQ(m->row(35)[4], 2354.f);  // view 35, column 4: the sixth to eighth columns are cut
  EXPECT_EQ(store.get("scanA", "vp2").get(), m.get()) << "a second lookup is the cached matrix";
  EXPECT_EQ(ViewFeatureStore(file, 0).get("scanA", "vp1")->cols, 8) << "image_feat_size 0 keeps every column";
}

TEST_F(DuetHdf5, ViewErrorsNameFileKeyAndViewpoint) {
  const fs::path file = dir_ / "views.hdf5";
  mic::testing::write_duet_view_features(file, {{"scanA_vp1", views(1, 36, 4)}, {"scanA_short", views(2, 12, 8)}});
  ViewFeatureStore store(file, 6);
  EXPECT_EQ(error_of([&] { store.get("scanA", "vp9"); }),
            file.string() + ": scanA_vp9: no such key (no features for this viewpoint)");
  EXPECT_EQ(error_of([&] { store.get("scanA", "vp1"); }),
            file.string() + ": scanA_vp1: expected 36 views of at least 6 values (image_feat_size), got (36, 4) "
                            "(viewpoint vp1)");
  EXPECT_NE(error_of([&] { store.get("scanA", "short"); }).find("got (12, 8)"), std::string::npos);
  { std::ofstream(dir_ / "text.hdf5") << "not hdf5"; }
  EXPECT_EQ(error_of([&] { ViewFeatureStore(dir_ / "text.hdf5", 6); }), (dir_ / "text.hdf5").string() + ": not an HDF5 file");
  EXPECT_EQ(error_of([&] { ViewFeatureStore(dir_ / "none.hdf5", 6); }), (dir_ / "none.hdf5").string() + ": no such file");
}

TEST_F(DuetHdf5, ObjectFeaturesWithTheirAttributes) {
  const fs::path file = dir_ / "objects.hdf5";
  mic::testing::write_duet_object_features(file, {{"scanA_vp1", objects({70, 4294967})}, {"scanA_vp2", objects({})}});
  ObjectFeatureStore store(file);
  const auto o = store.get("scanA", "vp1");
  ASSERT_EQ(o->features.rows, 2);
  EXPECT_EQ(o->features.cols, 6);
  EXPECT_EQ(o->features.row(1)[5], 2.f);
  EXPECT_EQ(o->obj_ids, (std::vector<int>{70, 4294967}));
  EXPECT_EQ(o->bboxes[1], (std::array<float, 4>{1, 2, 3, 4}));
  EXPECT_EQ(o->directions[1], (std::array<float, 2>{0.5f, -0.25f}));
  EXPECT_EQ(o->sizes[1], (std::array<float, 2>{10, 21}));
  EXPECT_EQ(store.get("scanA", "vp2")->obj_ids.size(), 0u) << "a viewpoint without objects";

  DuetObjects as_strings = objects({0, 0});
  as_strings.obj_id_strings = {"12", "305"};
  mic::testing::write_duet_object_features(dir_ / "strings.hdf5", {{"scanB_vp", as_strings}});
  EXPECT_EQ(ObjectFeatureStore(dir_ / "strings.hdf5").get("scanB", "vp")->obj_ids, (std::vector<int>{12, 305}));
}

TEST_F(DuetHdf5, ObjectErrorsNameTheAttribute) {
  mic::testing::write_duet_object_features(dir_ / "no_sizes.hdf5", {{"s_v", objects({1})}}, {"sizes"});
  EXPECT_EQ(error_of([&] { ObjectFeatureStore(dir_ / "no_sizes.hdf5").get("s", "v"); }),
            (dir_ / "no_sizes.hdf5").string() + ": s_v: no attribute 'sizes'");
  DuetObjects short_ids = objects({1, 2});
  short_ids.obj_ids = {1};
  mic::testing::write_duet_object_features(dir_ / "ids.hdf5", {{"s_v", short_ids}});
  EXPECT_EQ(error_of([&] { ObjectFeatureStore(dir_ / "ids.hdf5").get("s", "v"); }),
            (dir_ / "ids.hdf5").string() + ": s_v/obj_ids: expected 2 ids (one per feature row), got 1");
  DuetObjects bad = objects({1});
  bad.obj_id_strings = {"chair"};
  mic::testing::write_duet_object_features(dir_ / "names.hdf5", {{"s_v", bad}});
  EXPECT_EQ(error_of([&] { ObjectFeatureStore(dir_ / "names.hdf5").get("s", "v"); }),
            (dir_ / "names.hdf5").string() + ": s_v/obj_ids[0]: expected an object id, got \"chair\"");
}

TEST_F(DuetHdf5, TheCacheIsBoundedAndSharedAcrossThreads) {
  const fs::path file = dir_ / "views.hdf5";
  std::map<std::string, std::vector<std::vector<float>>> many;
  for (int k = 0; k < 20; ++k) many["s_v" + std::to_string(k)] = views(k, 36, 3);
  mic::testing::write_duet_view_features(file, many);
  ViewFeatureStore store(file, 3, 4);
  const auto first = store.get("s", "v0");
  for (int k = 1; k < 5; ++k) store.get("s", "v" + std::to_string(k));
  EXPECT_NE(store.get("s", "v0").get(), first.get()) << "v0 was the oldest of 5 in a cache of 4: read again";
  EXPECT_EQ(store.get("s", "v0")->row(0)[0], 0.f);
  std::vector<std::thread> threads;
  std::vector<float> seen(8);
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      for (int k = 0; k < 20; ++k) seen[t] += store.get("s", "v" + std::to_string(k))->row(1)[2];
    });
  for (auto& th : threads) th.join();
  for (float v : seen) EXPECT_EQ(v, 190000.f + 20 * 12);  // sum over k of k*1000 + 1*10 + 2
}

}  // namespace
