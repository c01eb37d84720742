// Experiments from Python: run a matrix as `mic run` does and read its
// results (table, per-episode records) as Python objects; and an Agent, the
// C++ plugins of one cell made through the core's CellContext, to call them
// from Python or to step episodes with the core's EpisodeStepper.
#include <dlfcn.h>

#include "bindings.hpp"
#include "runner/cell_context.hpp"
#include "runner/episode_loop.hpp"
#include "runner/results_store.hpp"
#include "runner/runner.hpp"
#include "runner/table.hpp"
#include "training/train_cell.hpp"

namespace mic::python {
namespace {
using namespace mic::core;
using mic::base::kMetricCount;
using mic::base::kMetrics;
using namespace pybind11::literals;
namespace fs = std::filesystem;

// The plugins beside this module: build/python/mic/_mic.so -> build/plugins,
// <prefix>/lib/python3/dist-packages/mic/_mic.so -> <prefix>/lib/mic/plugins;
// then $MIC_PLUGIN_PATH, as for `mic`.
std::vector<fs::path> plugin_search_path() {
  std::vector<fs::path> out;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&plugin_search_path), &info) && info.dli_fname) {
    const fs::path dir = fs::absolute(info.dli_fname).parent_path();  // .../mic
    for (const fs::path& d : {dir.parent_path().parent_path() / "plugins",
                              dir.parent_path().parent_path().parent_path() / "mic" / "plugins"})
      if (fs::is_directory(d)) out.push_back(d.lexically_normal());
  }
  const auto usual = PluginRegistry::default_search_path();  // [the executable's folder, $MIC_PLUGIN_PATH...]
  out.insert(out.end(), usual.begin() + 1, usual.end());
  return out;
}

py::dict outcome_dict(const CellOutcome& c) {
  return py::dict("name"_a = c.name, "dir"_a = c.dir.string(), "episodes"_a = c.episodes, "reused"_a = c.reused,
                  "ran"_a = c.ran, "failed"_a = c.failed, "unfinished"_a = c.unfinished, "finished"_a = c.finished,
                  "error"_a = c.error, "infrastructure"_a = c.infrastructure, "lm"_a = to_python(c.lm.to_json()));
}

py::dict run(const fs::path& experiment, int jobs, const std::string& out, const std::string& data,
             const std::string& lm, bool dry_run, bool train) {
  RunOptions o;
  o.experiment = experiment;
  o.out = out;
  o.jobs = jobs;
  o.dry_run = dry_run;
  o.data_root = data;
  o.lm_override = lm;
  o.plugin_search_path = plugin_search_path();
  o.tty = false;
  PluginRegistry registry;
  TrainCellOptions t;
  t.train = train;
  t.threads = jobs > 0 ? jobs : 2;
  o.prepare_policy = model_preparer(registry, t);
  RunResult r;
  {
    py::gil_scoped_release unlocked;  // Python plugins of the run take it per call
    r = run_experiment(o, registry);
  }
  py::list cells;
  for (const auto& c : r.cells) cells.append(outcome_dict(c));
  return py::dict("out"_a = r.out.string(), "table"_a = r.table, "exit_code"_a = r.exit_code(),
                  "interrupted"_a = r.interrupted, "cells"_a = cells, "lm"_a = to_python(r.lm_usage.to_json()));
}

py::dict table_row(const TableRow& r) {
  py::dict d("cell"_a = r.cell, "marks"_a = r.marks, "split"_a = r.split, "folder"_a = r.folder,
             "aggregate"_a = r.aggregate, "scored"_a = r.scored, "seeds"_a = r.seeds, "episodes"_a = r.episodes,
             "errors"_a = r.failed, "lm_answers"_a = r.lm_answers, "lm_prompt_tokens"_a = r.lm_prompt_tokens,
             "lm_completion_tokens"_a = r.lm_completion_tokens,
             "lm_cost"_a = r.lm_cost >= 0 ? py::object(py::float_(r.lm_cost)) : py::none());
  for (std::size_t k = 0; k < kMetricCount; ++k) {
    const std::string key = kMetrics[k].key;
    d[key.c_str()] = r.mean[k];
    if (r.aggregate) d[(key + "_std").c_str()] = r.std[k];
    d[(key + "_interval").c_str()] = r.has_interval ? py::object(py::make_tuple(r.ci[k].lo, r.ci[k].hi)) : py::none();
  }
  return d;
}

py::dict read_table(const fs::path& out) {
  const MatrixTable t = read_matrix_table(out);
  py::list rows;
  for (const auto& r : t.rows) rows.append(table_row(r));
  return py::dict("experiment"_a = t.experiment, "rows"_a = rows, "unfinished"_a = t.unfinished,
                  "markdown"_a = t.markdown(), "json"_a = to_python(t.to_json()));
}

py::list read_episodes(const fs::path& cell_dir) {
  py::list out;
  for (const auto& record : read_episode_log(cell_dir / "episodes.jsonl")) out.append(to_python(record.to_json()));
  return out;
}

// One cell's plugins, made as `mic run` makes a worker's (plugins live as long as the agent).
struct PyAgent {
  PluginRegistry registry;
  Experiment experiment;
  const CellConfig* cell = nullptr;
  std::shared_ptr<PyWorld> world;
  std::unique_ptr<LanguageModelPool> lms;
  std::unique_ptr<CellContext> context;
  Agent agent;
};

const CellConfig& find_cell(const Experiment& ex, const py::object& which) {
  if (py::isinstance<py::int_>(which)) {
    const auto i = which.cast<std::size_t>();
    if (i < ex.cells.size()) return ex.cells[i];
    throw py::index_error("the experiment has " + std::to_string(ex.cells.size()) + " cells");
  }
  const std::string name = py::str(which);
  std::string known;
  for (const auto& c : ex.cells) {
    if (c.name == name) return c;
    known += (known.empty() ? "" : ", ") + c.name;
  }
  throw py::key_error("no cell '" + name + "'; the cells: " + known);
}

std::shared_ptr<PyAgent> make_agent(const fs::path& file, const py::object& cell, const std::string& data,
                                    const std::string& lm, std::shared_ptr<PyWorld> world) {
  auto a = std::make_shared<PyAgent>();
  ExperimentOptions options;
  options.data_root = data;
  options.plugin_search_path = plugin_search_path();
  options.lm_override = lm;
  a->experiment = load_experiment(file, a->registry, options);
  a->cell = &find_cell(a->experiment, cell);
  const CellConfig& c = *a->cell;
  if (c.policy.has(mic::kTrainable))
    throw std::runtime_error("cell '" + c.name + "': a trainable policy runs through mic.run (it finds or trains its model)");
  a->world = world ? std::move(world) : load_world(a->experiment.data.root.string(), {c.split}, false);
  const fs::path cache = default_cache_root();
  a->lms = std::make_unique<LanguageModelPool>(a->registry, a->experiment.data, cache,
                                               a->experiment.lm_cache.empty() ? "" : a->experiment.lm_cache);
  a->context = std::make_unique<CellContext>(c, *a->world->world, a->experiment.data, cache, *a->lms, a->registry);
  py::gil_scoped_release unlocked;  // Python plugins of the cell take it as they are made
  a->agent.perceiver = a->context->create<mic::Perceiver>(c.perceiver);
  a->agent.perceiver_name = c.perceiver.label();
  for (const auto& p : c.planners) {
    a->agent.planners.push_back(a->context->create<mic::Planner>(p));
    a->agent.planner_names.push_back(p.label());
  }
  a->agent.policy = a->context->create<mic::Policy>(c.policy);
  a->agent.policy_name = c.policy.label();
  a->agent.moves = c.policy.global_moves();
  a->agent.seed = c.seed;
  return a;
}

// An episode in progress: the core's stepper with the agent it belongs to.
struct PyStepper {
  std::shared_ptr<PyAgent> agent;
  std::unique_ptr<EpisodeStepper> stepper;
};

std::unique_ptr<PyStepper> start(const std::shared_ptr<PyAgent>& a, const std::string& instr_id) {
  const Episode& e = a->world->episode(instr_id);
  py::gil_scoped_release unlocked;
  auto s = std::make_unique<PyStepper>(
      PyStepper{a, std::make_unique<EpisodeStepper>(*a->world->world, e, a->cell->max_actions, a->agent)});
  EpisodeStepper& st = *s->stepper;  // as run_episode begins the policy's episode
  st.policy_call("begin_episode", [&] { a->agent.policy->begin_episode(st.view(), st.instruction()); });
  return s;
}

void bind_agent(py::module_& m) {
  py::class_<PyAgent, std::shared_ptr<PyAgent>>(m, "Agent",
      "the plugins of one cell of an experiment file, made as `mic run` makes them")
      .def(py::init(&make_agent), py::arg("experiment"), py::arg("cell") = py::int_(0), py::arg("data") = "",
           py::arg("lm") = "", py::arg("world") = nullptr)
      .def_property_readonly("cell", [](const PyAgent& a) { return a.cell->name; })
      .def_property_readonly("marks", [](const PyAgent& a) { return a.cell->marks(); })
      .def_property_readonly("max_actions", [](const PyAgent& a) { return a.cell->max_actions; })
      .def_property_readonly("world", [](const PyAgent& a) { return a.world; })
      .def_property_readonly("planners", [](const PyAgent& a) { return a.agent.planners; })
      .def_property_readonly("perceiver", [](const PyAgent& a) { return std::const_pointer_cast<mic::Perceiver>(a.agent.perceiver); })
      .def_property_readonly("policy", [](const PyAgent& a) { return a.agent.policy; })
      .def("language_model", [](PyAgent& a) { return a.context->language_model(); },
           "the cell's language model, behind the shared response cache")
      .def("run_episode", [](PyAgent& a, const std::string& id) {
        const Episode& e = a.world->episode(id);
        EpisodeRecord r;
        {
          py::gil_scoped_release unlocked;
          r = run_episode(*a.world->world, e, a.cell->max_actions, a.agent);
        }
        return to_python(r.to_json());
      }, py::arg("instr_id"), "one episode as `mic run` steps it: its episodes.jsonl record")
      .def("start", &start, py::arg("instr_id"), "an episode to step from Python (mic.Stepper)");

  using release = py::call_guard<py::gil_scoped_release>;
  py::class_<PyStepper>(m, "Stepper",
      "the core's episode stepper: while st.sense(): st.apply(st.act()) (or any mic.Action of your own)")
      .def("sense", [](PyStepper& s) { return s.stepper->sense(); }, release(),
           "observe, perceive, update the planners; False once the episode is over")
      .def("act", [](PyStepper& s) -> py::object {
        mic::Action action;
        bool ok = false;
        {
          py::gil_scoped_release unlocked;
          EpisodeStepper& st = *s.stepper;
          ok = st.policy_call("act", [&] { action = s.agent->agent.policy->act(st.observation(), st.perception(), st.instruction()); });
        }
        return ok ? py::cast(action) : py::object(py::none());
      }, "the cell's policy's action (None when it threw: the episode failed, see error)")
      .def("apply", [](PyStepper& s, const mic::Action& a) { s.stepper->apply(a); }, py::arg("action"), release())
      .def_property_readonly("done", [](const PyStepper& s) { return s.stepper->done(); })
      .def_property_readonly("error", [](const PyStepper& s) { return s.stepper->error(); })
      .def_property_readonly("episode", [](const PyStepper& s) { return s.stepper->view(); })
      .def_property_readonly("observation", [](const PyStepper& s) { return s.stepper->observation(); })
      .def_property_readonly("perception", [](const PyStepper& s) { return s.stepper->perception(); })
      .def_property_readonly("instruction", [](const PyStepper& s) { return s.stepper->instruction(); })
      .def("result", [](const PyStepper& s) { return to_python(s.stepper->result().to_json()); });
}

}  // namespace

void bind_running(py::module_& m) {
  m.def("run", &run, py::arg("experiment"), py::arg("jobs") = 0, py::arg("out") = "", py::arg("data") = "",
        py::arg("lm") = "", py::arg("dry_run") = false, py::arg("train") = true,
        "runs an experiment file as `mic run` does; returns {out, table, exit_code, interrupted, cells, lm} (lm: "
        "this run's LM token totals, {model, cache})");
  m.def("read_table", &read_table, py::arg("out"),
        "a run folder's matrix table: {experiment, rows: [{cell, marks, TL, TL_interval (lo, hi), OSR, ...}], "
        "unfinished, markdown, json (table.json: intervals, differences to the baseline)}");
  m.def("read_episodes", &read_episodes, py::arg("cell_dir"), "a cell folder's episodes.jsonl records");
  m.def("plugin_search_path", [] {
    std::vector<std::string> out;
    for (const auto& d : plugin_search_path()) out.push_back(d.string());
    return out;
  });
  bind_agent(m);
}

}  // namespace mic::python
