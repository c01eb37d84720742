#include "report/site.hpp"

#include <chrono>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <unistd.h>

#include "mic/base/io.hpp"
#include "report/cell_pages.hpp"
#include "report/episode_page.hpp"
#include "report/html.hpp"
#include "runner/comparison.hpp"
#include "runner/report.hpp"
#include "runner/results_store.hpp"
#include "runner/table.hpp"
#include "world/parallel.hpp"

namespace mic::core::report {

namespace fs = std::filesystem;

namespace {

const char* kMarker = ".mic-report";  // a folder holding it was written here, and may be replaced

class Writer {
 public:
  explicit Writer(fs::path root) : root_(std::move(root)) {}
  void write(const std::string& rel, const std::string& content) {
    const fs::path file = root_ / rel;
    fs::create_directories(file.parent_path());
    std::ofstream f(file, std::ios::binary);
    f << content;
    if (!f.flush()) throw std::runtime_error(file.string() + ": cannot write");
    std::lock_guard<std::mutex> lock(mutex_);
    stats.pages++, stats.bytes += content.size();
  }
  SiteStats stats;

 private:
  fs::path root_;
  std::mutex mutex_;
};

// Floors per scan, computed once.
class FloorCache {
 public:
  explicit FloorCache(const World& world) {
    for (const auto& [name, scan] : world.scans()) floors_.emplace(name, split_floors(scan->graph));
  }
  const Floors& at(const std::string& scan) const { return floors_.at(scan); }

 private:
  std::map<std::string, Floors> floors_;
};

const Episode& episode_of(const World& world, const CellRun& cell, const std::string& id) {
  const Episode* ep = world.find_episode(cell.split, id);
  if (!ep) throw std::runtime_error("cell " + cell.folder + ": episode " + id + " is not in split " + cell.split);
  return *ep;
}

CellAnalysis analyse(const World& world, const CellRun& cell) {
  CellAnalysis a;
  a.cell = &cell;
  a.facts.resize(cell.episodes.size());
  parallel_for(cell.episodes.size(), [&](size_t i) {
    const EpisodeRecord& r = cell.episodes[i].record;
    a.facts[i] = episode_facts(world, episode_of(world, cell, r.instr_id), r);
  });
  return a;
}

size_t find_cell(const std::vector<CellAnalysis>& cells, const std::string& name) {
  for (size_t i = 0; i < cells.size(); ++i) {
    if (cells[i].cell->name == name || cells[i].cell->folder == name) return i;
  }
  throw std::invalid_argument("mic report: --compare: no cell named " + name);
}

std::vector<std::pair<size_t, size_t>> compared_pairs(const std::vector<CellAnalysis>& cells, const SiteOptions& opt) {
  std::vector<std::pair<size_t, size_t>> out;
  for (const auto& [a, b] : opt.pairs) out.emplace_back(find_cell(cells, a), find_cell(cells, b));
  if (!opt.pairs.empty()) return out;
  for (size_t i = 0; i < cells.size(); ++i) {
    for (size_t j = i + 1; j < cells.size(); ++j) {
      if (cells.size() <= 6 || i == 0) out.emplace_back(i, j);
    }
  }
  return out;
}

// The paired tests of two cells from their summaries (the official scores),
// or a line saying why there are none (a cell not finished, no scans).
std::string paired_section(const fs::path& run_dir, const CellAnalysis& a, const CellAnalysis& b,
                           const stats::BootstrapOptions& options) {
  try {
    const nlohmann::json sa = finished_summary(run_dir / a.cell->folder), sb = finished_summary(run_dir / b.cell->folder);
    if (sa.is_null() || sb.is_null() || sa["metrics"].is_null() || sb["metrics"].is_null())
      return "<p class='meta'>No paired tests: a cell is not finished or has no ground truth.</p>";
    return paired_html(compare_scores(a.cell->name, EpisodeScores::of_summary(sa, a.cell->folder), b.cell->name,
                                      EpisodeScores::of_summary(sb, b.cell->folder), options));
  } catch (const std::exception& e) {
    return "<p class='meta'>No paired tests: " + esc(e.what()) + "</p>";
  }
}

void write_pair(const World& world, const FloorCache& floors, const CellAnalysis& a, const CellAnalysis& b,
                const std::string& paired, Writer& w) {
  const std::string key = pair_key(*a.cell, *b.cell);
  w.write("compare/" + key + ".html", compare_page(a, b, paired));
  std::vector<std::string> ids = solved_only_by(a, b);
  for (const auto& id : solved_only_by(b, a)) ids.push_back(id);
  parallel_for(ids.size(), [&](size_t k) {
    const size_t ia = a.cell->by_id.at(ids[k]), ib = b.cell->by_id.at(ids[k]);
    const Episode& ep = episode_of(world, *a.cell, ids[k]);
    const std::vector<EpisodePanel> panels = {{a.cell, &a.cell->episodes[ia], a.facts[ia]},
                                              {b.cell, &b.cell->episodes[ib], b.facts[ib]}};
    w.write("compare/" + key + "/" + file_safe(ids[k]) + ".html", episode_page(world, ep, floors.at(ep.scan), panels, "../../"));
  });
}

void write_cell(const World& world, const FloorCache& floors, const CellAnalysis& c, bool episode_pages, Writer& w) {
  w.write(cell_dir_href(*c.cell) + "index.html", cell_page(c, episode_pages));
  if (!episode_pages) return;
  parallel_for(c.facts.size(), [&](size_t i) {
    const Episode& ep = episode_of(world, *c.cell, c.facts[i].instr_id);
    w.write(episode_href(*c.cell, ep.instr_id),
            episode_page(world, ep, floors.at(ep.scan), {{c.cell, &c.cell->episodes[i], c.facts[i]}}, "../../"));
  });
}

// Replaces `out` by `fresh` (a report folder written before, or nothing).
void move_into_place(const fs::path& fresh, const fs::path& out) {
  if (fs::exists(out)) {
    if (!fs::is_directory(out) || (!fs::is_empty(out) && !fs::exists(out / kMarker))) {
      fs::remove_all(fresh);
      throw std::runtime_error(out.string() + " exists and is not a report folder mic wrote: choose another --out");
    }
    fs::remove_all(out);
  }
  fs::rename(fresh, out);
}

}  // namespace

SiteStats write_report_site(const fs::path& run_dir, const fs::path& out, const SiteOptions& opt) {
  auto t = std::chrono::steady_clock::now();
  auto lap = [&t](double& into) {
    const auto now = std::chrono::steady_clock::now();
    into = std::chrono::duration<double>(now - t).count();
    t = now;
  };
  SiteStats times;
  const RunData run = load_run(run_dir);
  lap(times.read_s);
  const auto world = load_world(run, opt.data_root, opt.cache_dir);
  const FloorCache floors(*world);
  lap(times.world_s);
  std::vector<CellAnalysis> cells;
  for (const auto& c : run.cells) cells.push_back(analyse(*world, c));
  const auto pairs = compared_pairs(cells, opt);
  lap(times.analyse_s);

  const fs::path fresh = out.parent_path() / (out.filename().string() + ".tmp-" + std::to_string(::getpid()));
  fs::remove_all(fresh);
  Writer w(fresh);
  w.write(kMarker, "written by mic report; the folder is replaced when the report is written again\n");
  ReportOptions ro;
  ro.samples = opt.samples;
  // The index's sample episodes (the first cell's first ids), from the records in memory.
  std::vector<std::string> sample_ids;
  for (size_t k = 0; !run.cells.empty() && k < run.cells[0].episodes.size() && k < opt.samples; ++k)
    sample_ids.push_back(run.cells[0].episodes[k].record.instr_id);
  ro.read_log = [&](const fs::path& log) {
    std::vector<EpisodeRecord> out;
    for (const auto& c : run.cells) {
      if (c.folder != log.parent_path().filename().string()) continue;
      for (const auto& id : sample_ids) {
        if (const EpisodeEntry* e = c.find(id)) out.push_back(e->record);
      }
    }
    return out;
  };
  for (const auto& c : cells) ro.cell_links[c.cell->folder] = cell_dir_href(*c.cell) + "index.html";
  ro.extra_html = "<p><a href='analysis.html'>Analysis</a>: outcomes per cell, SR per goal distance and per scan, "
                  "cells compared episode by episode.</p>\n";
  try {
    w.write("index.html", render_report(run_dir, ro));
    w.write("analysis.html", analysis_page(run.experiment, cells, pairs));
    for (const auto& c : cells) write_cell(*world, floors, c, opt.episode_pages, w);
    const TableOptions table_options = table_options_of(base::read_json(run_dir / "experiment.json"));
    for (const auto& [i, j] : pairs)
      write_pair(*world, floors, cells[i], cells[j], paired_section(run_dir, cells[i], cells[j], table_options.intervals), w);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(fresh, ec);  // no half-written folder left beside the report
    throw;
  }
  move_into_place(fresh, out);
  lap(times.pages_s);
  SiteStats stats = w.stats;
  stats.read_s = times.read_s, stats.world_s = times.world_s, stats.analyse_s = times.analyse_s, stats.pages_s = times.pages_s;
  stats.cells = cells.size();
  for (const auto& c : cells) stats.episodes += c.facts.size();
  return stats;
}

ShownEpisode show_episode(const fs::path& cell_dir, const std::string& instr_id, const std::string& data_root,
                          const std::string& cache_dir, const fs::path& vs_dir, const fs::path& out) {
  fs::path dir = cell_dir.lexically_normal();  // as given: the page's path is printed relative to it
  if (!dir.has_filename()) dir = dir.parent_path();  // "RUN/CELL/"
  if (dir.filename() == "." || dir.filename() == "..") dir = fs::absolute(dir).lexically_normal();
  if (!dir.has_filename()) dir = dir.parent_path();
  const fs::path run_dir = dir.parent_path();  // "" when CELL is a folder of the current one
  RunData run;
  run.dir = run_dir;
  if (fs::exists(run_dir / "experiment.json")) run.data_root = base::read_json(run_dir / "experiment.json").value("data_root", "");
  run.cells.push_back(load_cell(dir));
  if (!vs_dir.empty()) {
    fs::path vs = vs_dir.lexically_normal();
    run.cells.push_back(load_cell(vs.has_filename() ? vs : vs.parent_path()));
  }
  const auto world = load_world(run, data_root, cache_dir);
  std::vector<EpisodePanel> panels;
  for (const auto& c : run.cells) {
    const EpisodeEntry* rec = c.find(instr_id);
    if (!rec) throw std::runtime_error(c.folder + "/episodes.jsonl: no episode " + instr_id + " (not finished, or not in this cell)");
    panels.push_back({&c, rec, episode_facts(*world, episode_of(*world, c, instr_id), rec->record)});
  }
  const Episode& ep = episode_of(*world, run.cells.front(), instr_id);
  const std::string rel = panels.size() == 1 ? episode_href(*panels[0].cell, instr_id)
                                             : "compare/" + pair_key(*panels[0].cell, *panels[1].cell) + "/" + file_safe(instr_id) + ".html";
  ShownEpisode shown;
  shown.page = out.empty() ? run_dir / "report" / rel : out;
  const Floors floors = split_floors(world->scan(ep.scan).graph);
  // Relative links reach the report folder only where `mic report` puts pages.
  if (out.empty() && !fs::exists(run_dir / "report" / kMarker)) {
    mic::base::write_atomic(run_dir / "report" / kMarker, "written by mic show; mic report replaces this folder\n");
  }
  mic::base::write_atomic(shown.page, episode_page(*world, ep, floors, panels, out.empty() ? "../../" : ""));
  for (const auto& p : panels) shown.summary += episode_summary(ep, p);
  return shown;
}

}  // namespace mic::core::report
