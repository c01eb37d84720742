// `mic eval` and `mic data check` as a user runs them (the built binary).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>

#include "duet_hdf5_writer.hpp"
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

// DUET's prediction files (issue 18): one episode whose annotated path A,D,C
// (5 + sqrt(10) m) is longer than the shortest A..C (7 m), so that DUET's SPL
// (annotated length) and the official SPL (shortest distance) differ.
namespace {
struct DuetRoot : TinyDataRoot {
  DuetRoot() {
    write_file(root / "reverie" / "REVERIE_val_seen.json",
               json::array({{{"id", "3_7"}, {"path_id", 3}, {"objId", 7}, {"scan", "tiny"}, {"heading", 0.0},
                             {"path", {"A", "D", "C"}}, {"instructions", {"Clean the coffee table"}}}})
                   .dump());
  }
  CliResult eval(const json& predictions, const std::string& flags = "") const {
    write_file(root / "pred.json", predictions.dump());
    return run("eval --data " + quoted(root) + " --submission " + quoted(root / "pred.json") + " " + flags);
  }
};
const double kAnnotated = 5 + std::sqrt(10.0);
}  // namespace

TEST(WorldCli, EvalReadsDuetPredictionsAndSaysSo) {
  DuetRoot data;
  const json duet = json::array({{{"instr_id", "3_7_0"}, {"trajectory", {{"A"}, {"D", "C"}}}, {"pred_objid", 7},
                                  {"details", json::object()}}});
  CliResult r = data.eval(duet, "--json --duet-metrics");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("DUET prediction format (pred_objid, a list of viewpoints per step), 1 entries"), std::string::npos)
      << r.out;
  const json m = json::parse(r.out.substr(r.out.find("{\"")));
  EXPECT_DOUBLE_EQ(m["official"]["TL"].get<double>(), kAnnotated);
  EXPECT_DOUBLE_EQ(m["official"]["SPL"].get<double>(), 100 * 7 / kAnnotated) << "shortest distance / TL";
  EXPECT_DOUBLE_EQ(m["official"]["RGS"].get<double>(), 100);
  EXPECT_DOUBLE_EQ(m["duet"]["spl"].get<double>(), 100) << "annotated length / max(TL, annotated)";
  EXPECT_DOUBLE_EQ(m["duet"]["rgspl"].get<double>(), 100);
  EXPECT_DOUBLE_EQ(m["duet"]["lengths"].get<double>(), kAnnotated);
  EXPECT_DOUBLE_EQ(m["duet"]["sr"].get<double>(), 100);

  // The shortest walk: the official 7 / max(7, 7) and DUET's 8.16 / max(7, 8.16) are both 1.
  r = data.eval(json::array({{{"instr_id", "3_7_0"}, {"trajectory", {{"A"}, {"B"}, {"C"}}}, {"pred_objid", nullptr}}}),
                "--duet-metrics");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("TL 7.00  OSR 100.00  SR 100.00  SPL 100.00  RGS 0.00  RGSPL 0.00"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("DUET's definitions: lengths 7.00  oracle_sr 100.00  sr 100.00  spl 100.00  rgs 0.00  rgspl 0.00"),
            std::string::npos)
      << r.out;
}

TEST(WorldCli, EvalRefusesMixedOrMalformedDuetFiles) {
  DuetRoot data;
  const json duet_entry = {{"instr_id", "3_7_0"}, {"trajectory", {{"A"}, {"D", "C"}}}, {"pred_objid", 7}};
  const json leaderboard_entry = {{"instr_id", "3_7_0"}, {"trajectory", {{"A", 0, 0}}}, {"predObjId", 7}};
  CliResult r = data.eval(json::array({duet_entry, leaderboard_entry}));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("pred.json: $[1]: is in the leaderboard format but the file's first entry is in the duet format"),
            std::string::npos)
      << r.out;
  json bad = duet_entry;
  bad["trajectory"][1] = "C";
  r = data.eval(json::array({bad}));
  EXPECT_NE(r.out.find("$[0].trajectory[1]: expected a list of viewpoints, one DUET action step (instr_id \"3_7_0\")"),
            std::string::npos)
      << r.out;
  bad = duet_entry;
  bad["pred_objid"] = "chair";
  r = data.eval(json::array({bad}));
  EXPECT_NE(r.out.find("$[0].pred_objid: expected an object id"), std::string::npos) << r.out;
  bad = duet_entry;
  bad.erase("pred_objid");
  r = data.eval(json::array({bad}));
  EXPECT_NE(r.out.find("$[0].predObjId: missing; expected predObjId (leaderboard format) or pred_objid (DUET"),
            std::string::npos)
      << r.out;
}

TEST(WorldCli, ConvertWritesTheLeaderboardFormatThatEvalScoresTheSame) {
  DuetRoot data;
  const json duet = json::array({{{"instr_id", "3_7_0"}, {"trajectory", {{"A"}, {"D", "C"}}}, {"pred_objid", "7"}}});
  write_file(data.root / "duet.json", duet.dump());
  CliResult r = run("convert " + quoted(data.root / "duet.json") + " --out " + quoted(data.root / "lb.json") +
                    " --split val_seen --data " + quoted(data.root));
  ASSERT_EQ(r.rc, 0) << r.out;
  const json lb = json::parse(std::ifstream(data.root / "lb.json"));
  EXPECT_EQ(lb, json::parse(R"([{"instr_id": "3_7_0", "predObjId": 7,
                                 "trajectory": [["A", 0.0, 0.0], ["D", 0.0, 0.0], ["C", 0.0, 0.0]]}])"));
  const CliResult from_duet = data.eval(duet, "--json");
  r = run("eval --data " + quoted(data.root) + " --submission " + quoted(data.root / "lb.json") + " --json");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("leaderboard format (predObjId, [viewpoint, heading, elevation] points)"), std::string::npos);
  EXPECT_EQ(json::parse(r.out.substr(r.out.find("{\""))), json::parse(from_duet.out.substr(from_duet.out.find("{\""))));

  r = run("convert " + quoted(data.root / "lb.json") + " --out " + quoted(data.root / "again.json"));
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("is already in the leaderboard format"), std::string::npos) << r.out;
  write_file(data.root / "wrong_start.json",
             json::array({{{"instr_id", "3_7_0"}, {"trajectory", {{"B"}, {"C"}}}, {"pred_objid", 7}}}).dump());
  r = run("convert " + quoted(data.root / "wrong_start.json") + " --out " + quoted(data.root / "x.json") +
          " --split val_seen --data " + quoted(data.root));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("instr_id 3_7_0: the trajectory does not start at the episode's start A"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(data.root / "x.json"));
}

TEST(WorldCli, DataCheckReportsWhatDuetFeatureFilesCover) {
  TinyDataRoot data;
  std::vector<std::vector<float>> views(36, std::vector<float>(10, 0.5f));
  mic::testing::write_duet_view_features(data.root / "views.hdf5",
                                         {{"tiny_A", views}, {"tiny_B", views}, {"tiny_Q", views}});
  mic::testing::DuetObjects at_c;
  for (long long id : {7, 7}) {  // 7 is visible at C (8 is listed there but not visible)
    at_c.features.push_back(std::vector<float>(4, 1));
    at_c.obj_ids.push_back(id);
    at_c.bboxes.push_back({0, 0, 1, 1});
    at_c.directions.push_back({0, 0});
    at_c.sizes.push_back({1, 1});
  }
  mic::testing::write_duet_object_features(data.root / "objects.hdf5", {{"tiny_C", at_c}});
  CliResult r = run("data check --data " + quoted(data.root) + " --view-features " + quoted(data.root / "views.hdf5") +
                    " --image-feat-size 8 --object-features " + quoted(data.root / "objects.hdf5"));
  EXPECT_NE(r.out.find("ok       view features              3 keys (2 of 6 graph viewpoints), 36 x 10 (the first 8 used)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("ok       object features            1 keys (1 of 6 graph viewpoints), 2 objects, each visible "
                       "there in the BBox annotations"),
            std::string::npos)
      << r.out;

  at_c.obj_ids[1] = 8;  // listed at C, but not visible: DUET has no features of it
  mic::testing::write_duet_object_features(data.root / "objects.hdf5", {{"tiny_C", at_c}});
  r = run("data check --data " + quoted(data.root) + " --view-features " + quoted(data.root / "views.hdf5") +
          " --image-feat-size 12 --object-features " + quoted(data.root / "objects.hdf5"));
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.out.find("views.hdf5: tiny_A: 3 keys are not (36, >= image_feat_size 12), e.g. tiny_A is (36, 10)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("objects.hdf5: tiny_C: 1 object ids are not visible objects of their viewpoint in the BBox annotations, e.g. "
                       "tiny_C object 8"),
            std::string::npos)
      << r.out;
}
