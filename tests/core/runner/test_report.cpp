// `mic report`'s content (core/runner/report.cpp) on a run of the fixture
// world: every row shows its cell's metrics (the oracle's are known by hand),
// the seed group its mean and sample std, and instructions with <, >, & and
// quotes are escaped, never markup.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <regex>

#include "runner/report.hpp"
#include "runner/table.hpp"
#include "runner_test_support.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::string two_digits(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

// "<td>v1</td>...<td>v6</td>" for six metrics.
std::string metric_cells(const std::vector<std::string>& values) {
  std::string s;
  for (const auto& v : values) s += "<td>" + v + "</td>";
  return s;
}

const std::string kRawInstruction = R"(Go to the <b>sink</b> & "wash" it; x < y > z)";
const std::string kEscapedInstruction = "Go to the &lt;b&gt;sink&lt;/b&gt; &amp; &quot;wash&quot; it; x &lt; y &gt; z";

}  // namespace

TEST(Report, RowsShowEachCellsMetricsAndInstructionsAreEscaped) {
  auto dir = mic::testing::scratch("report");
  // The first episode's first instruction carries markup characters.
  const fs::path split = dir / "data" / "reverie" / "REVERIE_val_seen.json";
  json episodes = mic::base::read_json(split);
  episodes[0]["instructions"][0] = kRawInstruction;
  mic::testing::write_file(split, episodes.dump());

  const fs::path file = dir / "exp.yaml";
  mic::testing::write_file(file, mic::testing::fixture_header(dir, "'report & <fixture>'") +
                                     "defaults: {perceiver: test-rooms, policy: test-walker}\n"
                                     "matrix: {seed: [0, 1]}\n"
                                     "include: [{name: oracle, policy: oracle}]\n");
  std::ostringstream log;
  mic::core::PluginRegistry registry;
  const auto r = mic::core::run_experiment(mic::testing::fixture_run_options(dir, file, "out", 1, log), registry);
  ASSERT_EQ(r.exit_code(), 0) << log.str();
  ASSERT_EQ(r.cells.size(), 3u);
  const std::string with_intervals = mic::core::render_report(dir / "out");
  // Every metric carries its interval; the checks below read the values without them.
  EXPECT_NE(with_intervals.find("<td>100.00 <small>[100.0, 100.0]</small></td>"), std::string::npos) << with_intervals;
  EXPECT_NE(with_intervals.find("cluster bootstrap by scan, 2000 resamples, seed 0"), std::string::npos);
  const std::string html = std::regex_replace(with_intervals, std::regex(" <small>\\[[^\\]]*\\]</small>"), "");

  // The oracle walks the shortest paths (6, 8, 4, 6, 8, 4 m: mean 6 m) and
  // grounds the target: TL 6.00, every rate 100.00.
  EXPECT_NE(html.find("<td>oracle <span class='mark'>(oracle)</span></td>" +
                      metric_cells({"6.00", "100.00", "100.00", "100.00", "100.00", "100.00"}) + "<td>12</td><td>0</td>"),
            std::string::npos)
      << html;
  // Each walker cell shows its own metrics.json; the group its mean and sample std.
  std::vector<std::vector<double>> seeds;
  for (const auto& cell : r.cells) {
    if (cell.name == "oracle") continue;
    const json m = mic::base::read_json(cell.dir / "metrics.json");
    std::vector<std::string> shown;
    seeds.emplace_back();
    for (const auto& metric : mic::base::kMetrics) {
      shown.push_back(two_digits(m.at(metric.key).get<double>()));
      seeds.back().push_back(m.at(metric.key).get<double>());
    }
    EXPECT_NE(html.find("<td>" + cell.name + "</td>" + metric_cells(shown)), std::string::npos) << cell.name << "\n" << html;
  }
  ASSERT_EQ(seeds.size(), 2u);
  EXPECT_NE(seeds[0], seeds[1]) << "the seeds walked alike: the std check below would be vacuous";
  std::vector<std::string> group;
  for (size_t k = 0; k < 6; ++k) {
    const double mean = (seeds[0][k] + seeds[1][k]) / 2;
    const double sd = std::abs(seeds[0][k] - seeds[1][k]) / std::sqrt(2.0);  // n - 1 = 1
    group.push_back(two_digits(mean) + " ± " + two_digits(sd));
  }
  // Two seeds of the same 12 episodes: 12 distinct episodes.
  EXPECT_NE(html.find("2 seeds</small></td>" + metric_cells(group) + "<td>12</td>"), std::string::npos) << html;

  // Markup characters in the instruction and the experiment name are text.
  EXPECT_NE(html.find("<b>W<sub>I</sub></b> " + kEscapedInstruction + "</div>"), std::string::npos) << html;
  EXPECT_EQ(html.find("<b>sink</b>"), std::string::npos);
  EXPECT_EQ(html.find(R"("wash")"), std::string::npos);
  EXPECT_NE(html.find("<h1>report &amp; &lt;fixture&gt;</h1>"), std::string::npos);
  EXPECT_EQ(html.find("<fixture>"), std::string::npos);
}
