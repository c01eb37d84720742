// The REVERIE world from Python: a data root, graphs, distances, objects per
// viewpoint, episodes; the core's Environment (reset, observe, step); and the
// official evaluation, the same function `mic eval` calls.
#include <stdexcept>

#include "bindings.hpp"
#include "mic/defaults.hpp"
#include "mic/base/metrics_json.hpp"
#include "world/environment.hpp"
#include "world/evaluation.hpp"
#include "world/world.hpp"

namespace mic::python {
using namespace mic::core;
namespace {
namespace fs = std::filesystem;

}  // namespace

std::shared_ptr<PyWorld> load_world(const std::string& data, const std::vector<std::string>& splits, bool all_scans) {
  auto out = std::make_shared<PyWorld>();
  out->paths = DataPaths::from_cli(data);
  {
    py::gil_scoped_release unlocked;
    out->world = World::load(out->paths, splits, all_scans);
  }
  for (const auto& s : splits) out->splits[s] = static_cast<int>(out->world->episodes(s).size());
  return out;
}

namespace {

// An Environment with the world it steps in kept alive.
struct PyEnvironment {
  PyEnvironment(std::shared_ptr<PyWorld> w, int max_actions, const std::string& moves)
      : world(std::move(w)), env(*world->world, max_actions, global_moves(moves)) {}
  static GlobalMoves global_moves(const std::string& moves) {
    if (moves == "shortest_path") return GlobalMoves::kShortestPath;
    if (moves == "seen_graph") return GlobalMoves::kSeenGraph;
    throw py::value_error("Environment: moves: expected 'shortest_path' or 'seen_graph', got '" + moves + "'");
  }
  std::shared_ptr<PyWorld> world;
  Environment env;
};

py::list trajectory_list(const std::vector<TrajectoryPoint>& trajectory) {
  py::list out;
  for (const auto& p : trajectory) out.append(py::make_tuple(p.viewpoint, p.heading, p.elevation));
  return out;
}

// The result of evaluate(): what `mic eval --json` prints and --per-episode writes.
struct Evaluation {
  py::object metrics, per_episode;
  std::vector<std::string> warnings;
  std::size_t episodes = 0, split_episodes = 0;
};

Evaluation evaluate_entries(const PyWorld& w, const std::string& split, const std::vector<SubmissionEntry>& entries,
                            bool subset) {
  EvaluationReport report;
  {
    py::gil_scoped_release unlocked;
    report = evaluate(*w.world, split, entries, subset);
  }
  return {to_python(mic::base::percent_metrics_json(report.metrics)), to_python(per_episode_to_json(report.per_episode)), report.warnings,
          report.metrics.episodes, report.split_episodes};
}

void bind_world_class(py::module_& m) {
  py::class_<Episode>(m, "Episode", "an episode with its ground truth (path, obj_id); view() is what plugins see")
      .def_readonly("instr_id", &Episode::instr_id)
      .def_readonly("id", &Episode::id)
      .def_readonly("scan", &Episode::scan)
      .def_readonly("path", &Episode::path)
      .def_readonly("obj_id", &Episode::obj_id)
      .def_readonly("heading", &Episode::heading)
      .def_readonly("instruction", &Episode::instruction)
      .def("view", &Episode::view, py::arg("seed") = 0,
           "what plugins see in a cell of this seed: instr_id is the opaque episode key (mic.episode_key)")
      .def("__repr__", [](const Episode& e) { return "Episode('" + e.instr_id + "', '" + e.instruction + "')"; });

  py::class_<PyWorld, std::shared_ptr<PyWorld>>(m, "World")
      .def_static("load", &load_world, py::arg("data") = "", py::arg("splits") = std::vector<std::string>{"val_seen"},
                  py::arg("all_scans") = false,
                  "loads the splits' episodes, their scans' graphs and the objects; data: the data root "
                  "(default $MIC_DATA, else ../shared/data beside the source checkout)")
      .def_property_readonly("data_root", [](const PyWorld& w) { return w.paths.root.string(); })
      .def_property_readonly("splits", [](const PyWorld& w) { return w.splits; })
      .def("scans", [](const PyWorld& w) {
        std::vector<std::string> out;
        for (const auto& [name, _] : w.world->scans()) out.push_back(name);
        return out;
      })
      .def("viewpoints", [](const PyWorld& w, const std::string& scan) {
        const NavGraph& g = w.scan(scan).graph;
        std::vector<std::string> out;
        for (int i = 0; i < g.size(); ++i) out.push_back(g.id(i));
        return out;
      }, py::arg("scan"))
      .def("position", [](const PyWorld& w, const std::string& scan, const std::string& vp) {
        const Position& p = w.scan(scan).graph.position(w.index(scan, vp));
        return py::make_tuple(p.x, p.y, p.z);
      }, py::arg("scan"), py::arg("viewpoint"))
      .def("neighbors", [](const PyWorld& w, const std::string& scan, const std::string& vp) {
        const NavGraph& g = w.scan(scan).graph;
        std::vector<std::pair<std::string, double>> out;
        for (const auto& e : g.neighbors(w.index(scan, vp))) out.emplace_back(g.id(e.to), e.length);
        return out;
      }, py::arg("scan"), py::arg("viewpoint"), "[(viewpoint, metres)] of the navigation graph")
      .def("distance", [](const PyWorld& w, const std::string& scan, const std::string& a, const std::string& b) {
        return w.scan(scan).paths.distance(w.index(scan, a), w.index(scan, b));
      }, py::arg("scan"), py::arg("from"), py::arg("to"), "shortest-path metres (inf when unreachable)")
      .def("shortest_path", [](const PyWorld& w, const std::string& scan, const std::string& a, const std::string& b) {
        const Scan& s = w.scan(scan);
        std::vector<std::string> out;
        for (int i : s.paths.path(w.index(scan, a), w.index(scan, b))) out.push_back(s.graph.id(i));
        return out;
      }, py::arg("scan"), py::arg("from"), py::arg("to"))
      .def("objects", [](const PyWorld& w, const std::string& scan, const std::string& vp) {
        return w.world->objects().visible(scan, vp);
      }, py::arg("scan"), py::arg("viewpoint"), "the annotated objects visible there (ids, views, boxes)")
      .def("object_name", [](const PyWorld& w, const std::string& scan, const std::string& vp, int id) {
        return w.world->objects().name(scan, vp, id);
      }, py::arg("scan"), py::arg("viewpoint"), py::arg("obj_id"))
      .def("episodes", [](const PyWorld& w, const std::string& split) { return w.world->episodes(split); },
           py::arg("split"))
      .def("episode", [](const PyWorld& w, const std::string& id) { return w.episode(id); }, py::arg("instr_id"));
}

void bind_environment(py::module_& m) {
  py::class_<PyEnvironment>(m, "Environment",
      "the core's environment (MatterSim conventions, DUET's global moves): reset(episode), observe(), step(action)")
      .def(py::init<std::shared_ptr<PyWorld>, int, const std::string&>(), py::arg("world"), py::arg("max_actions") = mic::defaults::kMaxActions,
           py::arg("moves") = "shortest_path",
           "moves: how a global move walks: 'shortest_path' (in the house) or 'seen_graph' (over the edges at "
           "viewpoints stood on, as DUET's agent walks its map)")
      .def("reset", [](PyEnvironment& e, const Episode& ep) { e.env.reset(e.world->episode(ep.instr_id)); },
           py::arg("episode"))
      .def("reset", [](PyEnvironment& e, const std::string& id) { e.env.reset(e.world->episode(id)); },
           py::arg("instr_id"))
      .def("observe", [](const PyEnvironment& e) { return e.env.observe(); })
      .def("step", [](PyEnvironment& e, const mic::Action& a) { return e.env.step(a); }, py::arg("action"),
           "'' when applied, else why the action was refused (the episode then ends as failed)")
      .def_property_readonly("done", [](const PyEnvironment& e) { return e.env.done(); })
      .def_property_readonly("viewpoint", [](const PyEnvironment& e) { return e.env.viewpoint(); })
      .def_property_readonly("actions_taken", [](const PyEnvironment& e) { return e.env.actions_taken(); })
      .def_property_readonly("trajectory", [](const PyEnvironment& e) { return trajectory_list(e.env.trajectory()); })
      .def_property_readonly("predicted_obj_id", [](const PyEnvironment& e) { return e.env.predicted_obj_id(); })
      .def_property_readonly("end_reason", [](const PyEnvironment& e) { return e.env.end_reason(); })
      .def("submission_entry", [](const PyEnvironment& e) {
        py::dict d;
        d["trajectory"] = trajectory_list(e.env.trajectory());
        d["predObjId"] = e.env.predicted_obj_id() < 0 ? py::object(py::none()) : py::int_(e.env.predicted_obj_id());
        return d;
      }, "{'trajectory', 'predObjId'} of the episode so far (add 'instr_id' for a submission)");
}

void bind_evaluation(py::module_& m) {
  py::class_<Evaluation>(m, "Evaluation")
      .def_readonly("metrics", &Evaluation::metrics, "{TL, OSR, SR, SPL, RGS, RGSPL}: what `mic eval --json` prints")
      .def_readonly("per_episode", &Evaluation::per_episode, "what `mic eval --per-episode` writes")
      .def_readonly("warnings", &Evaluation::warnings)
      .def_readonly("episodes", &Evaluation::episodes, "instructions scored")
      .def_readonly("split_episodes", &Evaluation::split_episodes, "instructions in the split")
      .def("__repr__", [](const Evaluation& e) { return "Evaluation(" + std::string(py::repr(e.metrics)) + ")"; });
  m.def("evaluate", [](const PyWorld& w, const std::string& split, const fs::path& submission, bool subset) {
    return evaluate_entries(w, split, read_submission(submission), subset);
  }, py::arg("world"), py::arg("split"), py::arg("submission"), py::arg("subset") = false,
        "scores a submission file with the official metrics, as `mic eval` does; subset=True scores exactly the "
        "instructions it holds (`mic eval --subset`; .episodes of .split_episodes)");
}

}  // namespace

void bind_world(py::module_& m) {
  bind_world_class(m);
  bind_environment(m);
  bind_evaluation(m);
}

}  // namespace mic::python
