// `mic eval` and `mic data check` as a user runs them (the built binary).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>

#include "world_fixtures.hpp"

using namespace mic::world_test;

namespace {
struct CliResult {
  int rc;
  std::string out;  // stdout and stderr together
};

CliResult run(const std::string& args) {
  std::string cmd = std::string(MIC_TEST_CLI) + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// The hand-worked submission of test_world_unit (MetricsWorkedOutByHand).
json tiny_submission() {
  auto e = [](const char* id, std::vector<std::string> vps, json pred) {
    json t = json::array();
    for (auto& v : vps) t.push_back({v, 0.0, 0.0});
    return json{{"instr_id", id}, {"trajectory", t}, {"predObjId", pred}};
  };
  return json::array({e("1_7_0", {"A", "B", "C"}, 7), e("1_7_1", {"A", "D", "C"}, 8), e("2_9_0", {"A", "B"}, nullptr),
                      e("2_9_1", {"A", "C", "A"}, 9)});
}
}  // namespace

TEST(WorldCli, EvalPrintsTheSixMetrics) {
  TinyDataRoot data;
  write_file(data.root / "sub.json", tiny_submission().dump());
  CliResult r = run("eval --data " + quoted(data.root) + " --submission " + quoted(data.root / "sub.json") + " --json");
  ASSERT_EQ(r.rc, 0) << r.out;
  json m = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_EQ(m.size(), 6u);
  EXPECT_DOUBLE_EQ(m.at("TL").get<double>(), (7 + (5 + std::sqrt(10.0)) + 3 + 14) / 4.0);
  EXPECT_DOUBLE_EQ(m.at("OSR").get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(m.at("SR").get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(m.at("RGS").get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(m.at("RGSPL").get<double>(), 100 * (1 + 5 / 14.0) / 4.0);

  r = run("eval --data " + quoted(data.root) + " --submission " + quoted(data.root / "sub.json") + " --per-episode " +
          quoted(data.root / "per.json"));
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("SR 50.00"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("TL 8.04"), std::string::npos) << r.out;
  json per = json::parse(std::ifstream(data.root / "per.json"));
  ASSERT_EQ(per.size(), 4u);
  EXPECT_EQ(per[3]["instr_id"], "2_9_1");
  EXPECT_DOUBLE_EQ(per[3]["trajectory_length"].get<double>(), 14.0);

  // Data paths from a YAML config's data: section.
  write_file(data.root / "exp.yaml", "data:\n  root: .\n");
  r = run("eval --config " + quoted(data.root / "exp.yaml") + " " + quoted(data.root / "sub.json"));
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_EQ(run("eval --help").rc, 0);
}

TEST(WorldCli, EvalRejectsBadSubmissions) {
  TinyDataRoot data;
  auto eval = [&](const json& sub) {
    write_file(data.root / "bad.json", sub.dump());
    return run("eval --data " + quoted(data.root) + " --submission " + quoted(data.root / "bad.json"));
  };
  json sub = tiny_submission();
  sub.erase(1);
  CliResult r = eval(sub);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("missing 1 of 4 instruction ids of val_seen: 1_7_1"), std::string::npos) << r.out;

  sub = tiny_submission();
  sub.push_back(sub[0]);
  r = eval(sub);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("1 duplicate instruction id(s): 1_7_0"), std::string::npos) << r.out;

  sub = tiny_submission();
  sub[2]["trajectory"][1][0] = "nowhere";
  sub[3]["trajectory"].erase(0);
  r = eval(sub);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("viewpoint nowhere is not in scan tiny"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("not at the episode's start A"), std::string::npos) << r.out;

  sub = tiny_submission();
  sub.push_back({{"instr_id", "77_1_0"}, {"trajectory", {{"A", 0, 0}}}, {"predObjId", 1}});
  r = eval(sub);
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("warning: 1 instruction id(s) not in val_seen were ignored"), std::string::npos) << r.out;

  write_file(data.root / "bad.json", "[{\"instr_id\": ");
  r = run("eval --data " + quoted(data.root) + " --submission " + quoted(data.root / "bad.json"));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("bad.json: not valid JSON"), std::string::npos) << r.out;
  EXPECT_NE(run("eval --data " + quoted(data.root)).rc, 0);  // no submission
}

TEST(WorldCli, DataCheckReportsWhatIsMissing) {
  TinyDataRoot data;
  CliResult r = run("data check --data " + quoted(data.root));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("ok       episodes val_seen          2 paths, 4 instructions, 1 scans"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("MISSING  episodes train"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("MISSING  demonstrations"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("4 viewpoints with annotations, 3 visible objects"), std::string::npos) << r.out;

  write_file(data.root / "reverie" / "REVERIE_train.json", "{]");  // present but malformed
  r = run("data check --data " + quoted(data.root));
  EXPECT_NE(r.out.find("ERROR    episodes train"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("not valid JSON"), std::string::npos) << r.out;
  EXPECT_EQ(run("data check --help").rc, 0);
}

TEST(WorldCli, DataCheckOnTheRealData) {
  CliResult r = run("data check --data " + quoted(MIC_TEST_DATA));
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("1384 instructions, 46 scans"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("90 graphs of 90 scans"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("10567 viewpoints with annotations"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("10466 demonstrations"), std::string::npos) << r.out;
}
