// The world cache (core/world/world_cache.hpp) on the tiny fixture world:
// a second load reads it, and a stale, corrupt, truncated or foreign-format
// file is rebuilt, never trusted; an unwritable folder only warns. Then the
// same on the real val_seen world: the cached world equals the parsed one.
#include <gtest/gtest.h>

#include <fstream>

#include "world/world.hpp"
#include "world_fixtures.hpp"

using namespace mic::core;
using namespace mic::world_test;

namespace {

struct CacheFixture : ::testing::Test {
  TinyDataRoot data;
  fs::path cache_root = data.root.string() + "_cache";
  ~CacheFixture() override { fs::remove_all(cache_root); }

  std::shared_ptr<const World> load(WorldCacheStats& stats, bool enabled = true) {
    return World::load(DataPaths::under(data.root), {"val_seen"}, false, {cache_root, enabled}, &stats);
  }
  fs::path cache_file() const {
    for (const auto& e : fs::recursive_directory_iterator(cache_root))
      if (e.path().filename() == "tiny.bin") return e.path();
    return {};
  }
  std::string read_cache() const {
    std::ifstream in(cache_file(), std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  void write_cache(const std::string& bytes) const { std::ofstream(cache_file(), std::ios::binary | std::ios::trunc) << bytes; }
};

// Everything a reader of the world sees, compared between two worlds.
void expect_same_world(const World& a, const World& b) {
  ASSERT_EQ(a.scans().size(), b.scans().size());
  for (const auto& [name, sa] : a.scans()) {
    const Scan& sb = b.scan(name);
    ASSERT_EQ(sa->graph.size(), sb.graph.size()) << name;
    for (int i = 0; i < sa->graph.size(); ++i) {
      ASSERT_EQ(sa->graph.id(i), sb.graph.id(i));
      const auto &na = sa->graph.neighbors(i), &nb = sb.graph.neighbors(i);
      ASSERT_EQ(na.size(), nb.size());
      for (size_t k = 0; k < na.size(); ++k) {
        EXPECT_EQ(na[k].to, nb[k].to);
        EXPECT_EQ(na[k].length, nb[k].length);
      }
    }
    EXPECT_EQ(sa->graph.record_nodes(), sb.graph.record_nodes()) << name;  // the file's records (MatterSim's ix)
    EXPECT_EQ(sa->graph.excluded_ids(), sb.graph.excluded_ids()) << name;
    EXPECT_EQ(sa->paths.distance_table(), sb.paths.distance_table()) << name;
    EXPECT_EQ(sa->paths.next_hop_table(), sb.paths.next_hop_table()) << name;
    for (int i = 0; i < sa->graph.size(); ++i) {
      const std::string& vp = sa->graph.id(i);
      const auto &oa = a.objects().visible(name, vp), &ob = b.objects().visible(name, vp);
      ASSERT_EQ(oa.size(), ob.size()) << name << " " << vp;
      for (size_t k = 0; k < oa.size(); ++k) {
        EXPECT_EQ(oa[k].obj_id, ob[k].obj_id);
        EXPECT_EQ(oa[k].view_indices, ob[k].view_indices);
        ASSERT_EQ(oa[k].boxes.size(), ob[k].boxes.size());
        for (size_t j = 0; j < oa[k].boxes.size(); ++j) EXPECT_EQ(oa[k].boxes[j].w, ob[k].boxes[j].w);
        EXPECT_EQ(a.objects().name(name, vp, oa[k].obj_id), b.objects().name(name, vp, ob[k].obj_id));
      }
    }
  }
  EXPECT_EQ(a.objects().viewpoint_count(), b.objects().viewpoint_count());
  EXPECT_EQ(a.objects().visible_count(), b.objects().visible_count());
}

TEST_F(CacheFixture, SecondLoadReadsTheCacheAndEqualsTheParsedWorld) {
  WorldCacheStats first, second, off;
  auto built = load(first);
  EXPECT_EQ(first.missing, 1u);
  EXPECT_EQ(first.hits, 0u);
  ASSERT_FALSE(cache_file().empty()) << "no cache file under " << cache_root;
  auto cached = load(second);
  EXPECT_EQ(second.hits, 1u);
  EXPECT_EQ(second.missing + second.stale + second.corrupt, 0u);
  auto parsed = load(off, /*enabled=*/false);
  EXPECT_EQ(off.hits + off.missing, 0u);
  expect_same_world(*parsed, *cached);
  expect_same_world(*parsed, *built);
  EXPECT_EQ(cached->objects().name("tiny", "B", 7), "coffee table");
  EXPECT_DOUBLE_EQ(cached->scan("tiny").paths.distance(cached->scan("tiny").graph.index("A"), cached->scan("tiny").graph.index("C")), 7.0);
}

TEST_F(CacheFixture, ChangedBBoxFileIsStaleAndRebuilt) {
  WorldCacheStats s;
  load(s);
  // A new visible object at A: same scan, different source file contents (and size).
  write_file(data.root / "reverie" / "BBox" / "tiny_A.json", json{{"A", {{"11", object_entry("chair", {5})}}}}.dump());
  auto w = load(s);
  EXPECT_EQ(s.stale, 1u);
  EXPECT_EQ(s.hits, 0u);
  EXPECT_TRUE(w->objects().is_visible("tiny", "A", 11));
  load(s);
  EXPECT_EQ(s.hits, 1u);  // the rebuilt file is used from then on
}

TEST_F(CacheFixture, SameSizeNewerFileIsStale) {
  WorldCacheStats s;
  load(s);
  const fs::path f = data.root / "connectivity" / "tiny_connectivity.json";
  fs::last_write_time(f, fs::last_write_time(f) + std::chrono::seconds(5));
  load(s);
  EXPECT_EQ(s.stale, 1u);
}

TEST_F(CacheFixture, AddedBBoxFileIsStale) {
  WorldCacheStats s;
  load(s);
  write_file(data.root / "reverie" / "BBox" / "tiny_E.json", json{{"E", {{"12", object_entry("sofa", {1})}}}}.dump());
  auto w = load(s);
  EXPECT_EQ(s.stale, 1u);
  EXPECT_TRUE(w->objects().is_visible("tiny", "E", 12));
}

TEST_F(CacheFixture, ChangedGraphIsStaleAndRebuilt) {
  WorldCacheStats s;
  auto before = load(s);
  json doc = tiny_connectivity();
  doc[1]["unobstructed"][2] = false;  // drop B-C both ways: A..C now goes A-D-C
  doc[2]["unobstructed"][1] = false;
  write_file(data.root / "connectivity" / "tiny_connectivity.json", doc.dump());
  auto after = load(s);
  EXPECT_EQ(s.stale, 1u);
  const Scan& sc = after->scan("tiny");
  EXPECT_NEAR(sc.paths.distance(sc.graph.index("A"), sc.graph.index("C")), 5.0 + std::sqrt(10.0), 1e-12);
}

TEST_F(CacheFixture, FlippedByteIsCorruptAndRebuilt) {
  WorldCacheStats s;
  auto parsed = load(s);
  std::string bytes = read_cache();
  bytes[bytes.size() - 3] ^= 0x5a;
  write_cache(bytes);
  auto w = load(s);
  EXPECT_EQ(s.corrupt, 1u);
  EXPECT_EQ(s.hits, 0u);
  expect_same_world(*parsed, *w);
  load(s);
  EXPECT_EQ(s.hits, 1u);
}

TEST_F(CacheFixture, TruncatedFileIsCorruptAndRebuilt) {
  WorldCacheStats s;
  auto parsed = load(s);
  const std::string bytes = read_cache();
  for (size_t keep : {bytes.size() - 1, bytes.size() / 2, size_t(20), size_t(0)}) {
    write_cache(bytes.substr(0, keep));
    auto w = load(s);
    EXPECT_EQ(s.corrupt, 1u) << "kept " << keep << " of " << bytes.size() << " bytes";
    expect_same_world(*parsed, *w);
  }
}

TEST_F(CacheFixture, OtherFormatVersionIsNotTrusted) {
  WorldCacheStats s;
  load(s);
  std::string bytes = read_cache();
  bytes[8] = static_cast<char>(bytes[8] + 1);  // the format field follows the 8-byte magic
  write_cache(bytes);
  load(s);
  EXPECT_EQ(s.corrupt, 1u);
}

TEST_F(CacheFixture, UnwritableFolderWarnsAndLoadsWithoutIt) {
  cache_root = data.root.string() + "_cache_is_a_file";
  write_file(cache_root, "not a folder");
  WorldCacheStats s;
  testing::internal::CaptureStderr();
  auto w = load(s);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(s.unwritten, 1u);
  EXPECT_NE(err.find("cannot be written"), std::string::npos) << err;
  EXPECT_EQ(w->objects().name("tiny", "D", 9), "lamp");
}

TEST(WorldCacheEncoding, OtherSourcesDecodeAsStale) {
  ScanParts parts;
  parts.scan = std::make_shared<const Scan>(NavGraph::from_edges("s", {"a", "b"}, {{0, 0, 0}, {1, 0, 0}}, {{0, 1}}));
  const std::string bytes = encode_scan_parts("fingerprint-1", parts);
  EXPECT_NE(decode_scan_parts(bytes, "fingerprint-1"), nullptr);
  EXPECT_EQ(decode_scan_parts(bytes, "fingerprint-2"), nullptr);
  EXPECT_THROW(decode_scan_parts("MICWORLD", "fingerprint-1"), std::runtime_error);
}

TEST(WorldCacheReal, CachedValSeenEqualsParsed) {
  const fs::path cache = fs::temp_directory_path() / ("mic_world_cache_real_" + std::to_string(::getpid()));
  const auto paths = DataPaths::under(MIC_TEST_DATA);
  WorldCacheStats first, second, off;
  World::load(paths, {"val_seen"}, false, {cache}, &first);
  auto cached = World::load(paths, {"val_seen"}, false, {cache}, &second);
  auto parsed = World::load(paths, {"val_seen"}, false, {cache, false}, &off);
  fs::remove_all(cache);
  EXPECT_EQ(first.missing, 46u);
  EXPECT_EQ(second.hits, 46u);
  expect_same_world(*parsed, *cached);
}

}  // namespace

// Tests given no cache folder cache in their process's temporary scratch
// folder (tests/support/scratch_cache.cpp), never in the build or the source
// tree, so that parallel ctest runs and read-only trees work (issue 19).
TEST(WorldCacheRoot, ATestsDefaultCacheIsOutsideTheBuildAndSourceTrees) {
  const fs::path root = default_cache_root();
  const auto inside = [](const fs::path& p, const fs::path& tree) {
    const fs::path rel = fs::weakly_canonical(p).lexically_relative(fs::weakly_canonical(tree));
    return !rel.empty() && *rel.begin() != "..";
  };
  EXPECT_FALSE(inside(root, MIC_TEST_BINARY_DIR)) << root;
  EXPECT_FALSE(inside(root, MIC_TEST_SOURCE_DIR)) << root;
  TinyDataRoot data;
  World::load(DataPaths::under(data.root), {"val_seen"});  // the default cache options
  EXPECT_TRUE(fs::is_directory(root / "world-v2")) << "the default load cached elsewhere than " << root;
}
