// libs/base: file errors, reading and atomic writes, hashing, shortest
// paths, evenly spaced items, the percent metrics JSON.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <thread>
#include <vector>

#include "mic/base/evenly_spaced.hpp"
#include "mic/base/hash.hpp"
#include "mic/base/io.hpp"
#include "mic/base/metrics_json.hpp"
#include "mic/base/shortest_paths.hpp"

namespace fs = std::filesystem;

TEST(CommonIo, MissingFileNamesIt) {
  try {
    mic::base::read_json("/nonexistent/x.json");
    FAIL();
  } catch (const mic::base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.json"), std::string::npos);
  }
}

TEST(CommonIo, AtomicWriteThenRead) {
  fs::path p = fs::temp_directory_path() / ("mic_io_test_" + std::to_string(::getpid())) / "a.json";
  mic::base::write_atomic(p, "{\"a\": [1, 2]}");
  auto j = mic::base::read_json(p);
  EXPECT_EQ(j["a"][1], 2);
  EXPECT_THROW(mic::base::require(j, "b", nlohmann::json::value_t::array, p, "$"), mic::base::InputError);
  try {
    mic::base::require(j, "a", nlohmann::json::value_t::string, p, "$");
    FAIL() << "an array was accepted as a string";
  } catch (const mic::base::InputError& e) {
    EXPECT_EQ(e.field(), "$.a");
    EXPECT_NE(std::string(e.what()).find("expected a string, found an array"), std::string::npos);
  }
  fs::remove_all(p.parent_path());
}

// A write that fails midway (here: the file size limit, as a full disk
// would) leaves the old content whole and no temporary behind. The write
// runs in a child process so that the limit and SIGXFSZ stay there.
TEST(CommonIo, AFailedAtomicWriteKeepsTheOldContentAndLeavesNoTemporary) {
  const fs::path dir = fs::temp_directory_path() / ("mic_io_fail_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path p = dir / "results.json";
  const std::string old_content = "{\"kept\": true}";
  mic::base::write_atomic(p, old_content);
  const pid_t child = ::fork();
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);  // write() then fails with EFBIG instead of killing
    const rlimit limit{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    try {
      mic::base::write_atomic(p, std::string(64 * 1024, 'x'));
    } catch (const std::runtime_error& e) {
      ::_exit(std::string(e.what()).find("write failed") != std::string::npos ? 0 : 2);
    }
    ::_exit(1);  // the write "succeeded"
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "1: the oversized write did not throw; 2: the error does not say 'write failed'";
  EXPECT_EQ(mic::base::read_text(p), old_content) << "the failed write damaged the old file";
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir)) left.push_back(entry.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"results.json"}) << "a temporary was left behind";
  fs::remove_all(dir);
}

TEST(CommonIo, ErrorWithoutFieldReadsFileThenMessage) {
  const mic::base::InputError e("a.json", "", "expected a list");
  EXPECT_STREQ(e.what(), "a.json: expected a list");
  EXPECT_EQ(e.file(), "a.json");
  EXPECT_EQ(e.field(), "");
}

// Writers on several threads of one process never share a temporary: the
// file ends as one writer's whole content and no temporary is left behind.
TEST(CommonIo, ConcurrentAtomicWritesOfOneFile) {
  const fs::path dir = fs::temp_directory_path() / ("mic_io_threads_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path p = dir / "sub" / "out.txt";
  std::vector<std::string> contents;
  for (int t = 0; t < 8; ++t) contents.push_back(std::string(100000, static_cast<char>('a' + t)));
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < 20; ++k) mic::base::write_atomic(p, contents[t]);
    });
  }
  for (auto& th : threads) th.join();
  const std::string final_text = mic::base::read_text(p);
  EXPECT_NE(std::find(contents.begin(), contents.end(), final_text), contents.end());
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(p.parent_path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 1u);
  fs::remove_all(dir);
}

TEST(Hash, Fnv1aOfBytesAndOfStringsAgree) {
  EXPECT_EQ(mic::fnv1a(std::string()), mic::kFnv1aOffset);
  // One step of FNV-1a (xor, then multiply by the 64-bit FNV prime). The seed
  // is mic's own (mic::kFnv1aOffset), which every stored cache key was made with.
  EXPECT_EQ(mic::fnv1a(std::string("a")), (mic::kFnv1aOffset ^ 0x61u) * 1099511628211ull);
  const std::string text = "foobar";
  EXPECT_EQ(mic::fnv1a(text), mic::fnv1a(text.data(), text.size()));
  EXPECT_EQ(mic::fnv1a(std::string("bar"), mic::fnv1a(std::string("foo"))), mic::fnv1a(text));
  EXPECT_EQ(mic::base::hex64(0xaf63dc4c8601ec8cull), "af63dc4c8601ec8c");
  EXPECT_EQ(mic::base::hex64(1), "0000000000000001");
}

struct TestEdge {
  int to;
  double length;
};

TEST(ShortestPaths, DistancesPredecessorsAndTies) {
  // 0-1-3 and 0-2-3 are equally long: the path found first (via 1) is kept.
  // 4 is cut off; 2-3 also has a longer parallel edge.
  std::vector<std::vector<TestEdge>> adj(5);
  auto edge = [&adj](int a, int b, double len) {
    adj[a].push_back({b, len});
    adj[b].push_back({a, len});
  };
  edge(0, 1, 1.0);
  edge(0, 2, 1.0);
  edge(1, 3, 1.5);
  edge(2, 3, 1.5);
  edge(2, 3, 4.0);
  const auto edges_of = [&adj](int v) -> const std::vector<TestEdge>& { return adj[v]; };
  std::vector<double> dist;
  std::vector<int> previous;
  mic::base::shortest_paths(5, 0, edges_of, dist, previous);
  EXPECT_EQ(dist, (std::vector<double>{0.0, 1.0, 1.0, 2.5, std::numeric_limits<double>::infinity()}));
  EXPECT_EQ(previous, (std::vector<int>{-1, 0, 0, 1, -1}));
  mic::base::shortest_paths(5, 3, edges_of, dist, previous);
  EXPECT_EQ(dist[0], 2.5);
  EXPECT_EQ(previous[0], 1);
  mic::base::shortest_paths(5, 7, edges_of, dist, previous);  // no such source
  EXPECT_EQ(dist, std::vector<double>(5, std::numeric_limits<double>::infinity()));
  EXPECT_EQ(previous, std::vector<int>(5, -1));
}

TEST(EvenlySpaced, SpreadsOverTheWholeList) {
  EXPECT_EQ(mic::base::evenly_spaced(12, 5), (std::vector<std::size_t>{0, 2, 4, 7, 9}));
  EXPECT_EQ(mic::base::evenly_spaced(3, 5), (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_EQ(mic::base::evenly_spaced(4, 4), (std::vector<std::size_t>{0, 1, 2, 3}));
  EXPECT_TRUE(mic::base::evenly_spaced(5, 0).empty());
  EXPECT_TRUE(mic::base::evenly_spaced(0, 3).empty());
}

TEST(MetricsJson, RatesInPercentAndExactlyTheSixKeys) {
  mic::NavMetrics m;
  m.tl = 11.5;
  m.osr = 0.5;
  m.sr = 0.25;
  m.spl = 0.125;
  m.rgs = 0.2;
  m.rgspl = 0.1;
  m.episodes = 8;
  const nlohmann::json j = mic::base::percent_metrics_json(m);
  EXPECT_EQ(j, nlohmann::json({{"TL", 11.5}, {"OSR", 50.0}, {"SR", 25.0}, {"SPL", 12.5},
                               {"RGS", 100 * 0.2}, {"RGSPL", 100 * 0.1}}));
}

TEST(MetricsJson, TheTableNamesEachMetricsFieldUnitAndPerEpisodeScore) {
  mic::NavMetrics m;
  m.tl = 1, m.osr = 2, m.sr = 3, m.spl = 4, m.rgs = 5, m.rgspl = 6, m.episodes = 7;
  std::vector<std::string> keys, episode_keys;
  for (const auto& c : mic::base::kMetrics) {
    keys.push_back(c.key);
    episode_keys.push_back(c.episode_key);
    EXPECT_EQ(std::string(c.unit), c.scale == 1 ? "m" : "%") << c.key;
    EXPECT_EQ(c.binary, std::string(c.key) == "OSR" || std::string(c.key) == "SR" || std::string(c.key) == "RGS") << c.key;
  }
  EXPECT_EQ(keys, (std::vector<std::string>{"TL", "OSR", "SR", "SPL", "RGS", "RGSPL"}));
  EXPECT_EQ(episode_keys,
            (std::vector<std::string>{"trajectory_length", "oracle_success", "success", "spl", "rgs", "rgspl"}));
  // Each key reads its own field: TL 1 m, OSR 2 -> 200 %, ..., RGSPL 6 -> 600 %.
  const nlohmann::json j = mic::base::scored_metrics_json(m);
  EXPECT_EQ(j, nlohmann::json({{"TL", 1.0}, {"OSR", 200.0}, {"SR", 300.0}, {"SPL", 400.0}, {"RGS", 500.0},
                               {"RGSPL", 600.0}, {"episodes", 7}}));
}
