// The pages above the episodes (core/report/cell_pages.cpp): goal-distance
// bins, the episodes one cell solves and another does not (linked to their
// side-by-side pages), SR per scan, the outcome chart and the seeds' spread.
#include <gtest/gtest.h>

#include "report/cell_pages.hpp"
#include "report_fixtures.hpp"

namespace {
using namespace mic::core::report;

EpisodeFacts fact(const std::string& id, const std::string& scan, bool success, double distance, Outcome o) {
  EpisodeFacts f;
  f.instr_id = id, f.scan = scan, f.success = success, f.goal_distance = distance, f.outcome = o;
  return f;
}

struct Cells {
  CellRun a, b, c;
  CellAnalysis aa, ab, ac;
  Cells() {
    a.name = "hli", a.folder = "hli-1", a.group = "hli";
    b.name = "hli seed 1", b.folder = "hli-2", b.group = "hli";
    c.name = "random", c.folder = "random-3", c.group = "random";
    for (CellRun* cell : {&a, &b, &c}) cell->episodes.resize(3);
    aa = {&a, {fact("e1", "s1", true, 3, Outcome::Solved), fact("e2", "s1", true, 5, Outcome::WrongObject),
               fact("e3", "s2", false, 5, Outcome::NeverSaw)}};
    ab = {&b, {fact("e1", "s1", false, 3, Outcome::WalkedOn), fact("e2", "s1", true, 5, Outcome::Solved),
               fact("e3", "s2", true, 5, Outcome::Solved)}};
    ac = {&c, {fact("e1", "s1", false, 3, Outcome::PluginError), fact("e2", "s1", false, 5, Outcome::OutOfActions),
               fact("e3", "s2", false, 5, Outcome::StoppedElsewhere)}};
  }
};

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

TEST(CellPages, DistanceBins) {
  EXPECT_EQ(distance_bin(0), 0);
  EXPECT_EQ(distance_bin(3.99), 0);
  EXPECT_EQ(distance_bin(4), 1);
  EXPECT_EQ(distance_bin(7.5), 2);
  EXPECT_EQ(distance_bin(11.9), 4);
  EXPECT_EQ(distance_bin(12), 5);
  EXPECT_EQ(distance_bin(1e9), 5);
  EXPECT_EQ(distance_bin_labels().size(), 6u);
}

TEST(CellPages, CompareListsWhatEachSolvesAloneWithSideBySideLinks) {
  Cells c;
  EXPECT_EQ(solved_only_by(c.aa, c.ab), (std::vector<std::string>{"e1"}));
  EXPECT_EQ(solved_only_by(c.ab, c.aa), (std::vector<std::string>{"e3"}));
  const std::string html = compare_page(c.aa, c.ab, "<p>paired</p>");
  EXPECT_NE(html.find("</h1><p>paired</p>"), std::string::npos) << "the paired tests open the page";
  EXPECT_NE(html.find("Solved by hli, not by hli seed 1 (1)</h3><p class='ids'><a href='hli-1--hli-2/e1.html'>e1</a>"),
            std::string::npos) << html;
  EXPECT_NE(html.find("<a href='hli-1--hli-2/e3.html'>e3</a>"), std::string::npos);
  // SR per scan: s1 is 2/2 for hli, 1/2 for its seed 1.
  EXPECT_NE(html.find("<tr><td>s1</td><td class='n'>100.0 <small>(2/2)</small></td><td class='n'>50.0 <small>(1/2)</small></td></tr>"),
            std::string::npos) << html;
}

TEST(CellPages, CellPageLinksEveryEpisode) {
  Cells c;
  const std::string html = cell_page(c.aa, true);
  for (const char* id : {"e1", "e2", "e3"}) EXPECT_NE(html.find(std::string("<a href='") + id + ".html'>"), std::string::npos);
  EXPECT_EQ(count(cell_page(c.aa, false), ".html'>e"), 0u);
}

TEST(CellPages, AnalysisChartsOutcomesAndTheSeedsSpread) {
  Cells c;
  const std::string html = analysis_page("exp", {c.aa, c.ab, c.ac}, {{0, 1}, {0, 2}});
  EXPECT_EQ(count(html, "<rect class='outcome "), 3u + 2u + 3u) << "one rect per outcome present per cell";
  EXPECT_NE(html.find("<rect class='outcome plugin_error'"), std::string::npos);
  EXPECT_NE(html.find("href='compare/hli-1--random-3.html'"), std::string::npos);
  // The hli group (2 seeds): SR under 4 m is 100 and 0 -> 50 ± 70.7; 4-6 m is 50 and 100 -> 75 ± 35.4.
  EXPECT_NE(html.find("SR per goal distance: hli (mean ± std over 2 seeds)"), std::string::npos);
  EXPECT_NE(html.find(">50.0 ± 70.7%</text>"), std::string::npos) << html;
  EXPECT_NE(html.find(">75.0 ± 35.4%</text>"), std::string::npos);
  EXPECT_EQ(count(html, "<line class='err'"), 2u) << "error bars for the seed group only";
  EXPECT_EQ(html.find("SR per goal distance: random"), std::string::npos) << "one cell: no spread chart";
  EXPECT_NE(analysis_page("exp", {c.aa, c.ac}, {}).find("No cells here differ only in their seed"), std::string::npos);
}

TEST(CellPages, PairedTestsTableShowsDifferencesIntervalsAndTheDiscordantCounts) {
  mic::core::EpisodeScores a, b;
  for (int i = 0; i < 8; ++i) {
    for (auto* s : {&a, &b}) {
      s->ids.push_back("e" + std::to_string(i));
      s->scans.push_back("s" + std::to_string(i % 4));
    }
    // SR: A solves e0, e1; B solves e1, e2, e3.
    const double sa = i < 2 ? 100 : 0, sb = (i >= 1 && i <= 3) ? 100 : 0;
    for (std::size_t k = 0; k < 6; ++k) {
      a.values[k].push_back(k == 0 ? 10.0 : sa);
      b.values[k].push_back(k == 0 ? 12.0 : sb);
    }
  }
  mic::core::stats::BootstrapOptions o;
  o.resamples = 200;
  const std::string html = paired_html(mic::core::compare_scores("A", a, "B", b, o));
  EXPECT_NE(html.find("8 paired episodes in 4 scans"), std::string::npos) << html;
  EXPECT_NE(html.find("<td>SR</td><td>25.00</td><td>37.50</td><td>+12.50</td>"), std::string::npos) << html;
  EXPECT_NE(html.find("exact McNemar (A only 1, B only 2)"), std::string::npos) << html;
  EXPECT_NE(html.find("<td>TL</td><td>10.00</td><td>12.00</td><td>+2.00</td><td>[2.00, 2.00]</td>"), std::string::npos)
      << html;
}
