// `mic data check`: what a data root holds and what is missing. Every file is
// read with the same loaders `mic` uses, so a file that is present but
// malformed is reported with the loader's error (file, JSON path, expectation).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <regex>
#include <set>
#include <sstream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "mic/base/io.hpp"
#include "mic/features/duet_hdf5.hpp"
#include "world/parallel.hpp"
#include "world/world.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;
using namespace mic::core;
using mic::base::InputError;
using mic::base::read_json;
using mic::base::read_text;
using nlohmann::json;

namespace {

struct Report {
  int missing = 0, errors = 0;
  void line(const char* status, const std::string& what, const std::string& detail) {
    std::printf("%-8s %-26s %s\n", status, what.c_str(), detail.c_str());
  }
  void ok(const std::string& what, const std::string& detail) { line("ok", what, detail); }
  void absent(const std::string& what, const fs::path& where, bool required = true) {
    if (required) ++missing;
    line(required ? "MISSING" : "absent", what, where.string() + (required ? "" : " (optional)"));
  }
  void error(const std::string& what, const std::string& message) {
    ++errors;
    line("ERROR", what, message);
  }
  // Runs `body` for an existing file, reporting absence and loader errors.
  template <class F>
  void check(const std::string& what, const fs::path& file, bool required, F&& body) {
    if (!fs::exists(file)) return absent(what, file, required);
    try {
      ok(what, body());
    } catch (const std::exception& e) {
      error(what, e.what());
    }
  }
};

std::string count_of(size_t n, const char* noun) { return std::to_string(n) + " " + noun; }

size_t json_size(const fs::path& file, json::value_t expected) {
  const json doc = read_json(file);
  if (doc.type() != expected)
    throw InputError(file.string(), "$", expected == json::value_t::array ? "expected a list" : "expected an object");
  return doc.size();
}

size_t line_count(const fs::path& file) {
  std::ifstream in(file);
  size_t n = 0;
  for (std::string line; std::getline(in, line);) n += !line.empty();
  return n;
}

// The shape in a .npy header ("{'descr': '<f8', ..., 'shape': (1144, 300), }").
std::string npy_shape(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char head[10] = {};
  in.read(head, 10);
  if (!in || std::string(head + 1, 5) != "NUMPY") throw InputError(file.string(), "", "not a .npy file (no NUMPY magic)");
  const size_t len = static_cast<unsigned char>(head[8]) | (static_cast<unsigned char>(head[9]) << 8);
  std::string header(len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(len));
  std::smatch m;
  if (!std::regex_search(header, m, std::regex("'shape':\\s*\\(([^)]*)\\)")))
    throw InputError(file.string(), "header", "no shape in the .npy header");
  return "shape (" + m[1].str() + ")";
}

using Splits = std::map<std::string, std::vector<Episode>>;
using Graphs = std::map<std::string, std::unique_ptr<NavGraph>>;

// Episodes: val_unseen is optional (held out in some copies).
Splits check_episodes(Report& r, const DataPaths& paths) {
  Splits splits;
  for (const std::string split : {"train", "val_seen", "val_unseen", "test"}) {
    r.check("episodes " + split, paths.episodes(split), split != "val_unseen", [&] {
      auto eps = load_episodes(paths.episodes(split));
      std::set<std::string> ids, scans;
      for (const auto& e : eps) ids.insert(e.id), scans.insert(e.scan);
      splits[split] = std::move(eps);
      return count_of(ids.size(), "paths, ") + count_of(splits[split].size(), "instructions, ") +
             count_of(scans.size(), "scans");
    });
  }

  return splits;
}

// Navigation graphs of every scan in scans.txt, and of every episode's scan.
Graphs check_graphs(Report& r, const DataPaths& paths, const Splits& splits) {
  const fs::path conn = paths.get("connectivity");
  Graphs graphs;
  r.check("connectivity", conn / "scans.txt", true, [&]() -> std::string {
    std::set<std::string> names;
    std::istringstream in(read_text(conn / "scans.txt"));
    for (std::string s; in >> s;) names.insert(s);
    for (const auto& [_, eps] : splits)
      for (const auto& e : eps) names.insert(e.scan);
    std::vector<std::string> list(names.begin(), names.end()), failures(list.size());
    std::vector<std::unique_ptr<NavGraph>> built(list.size());
    parallel_for(list.size(), [&](size_t i) {
      try {
        built[i] = std::make_unique<NavGraph>(NavGraph::load(conn / (list[i] + "_connectivity.json"), list[i]));
      } catch (const std::exception& e) {
        failures[i] = e.what();
      }
    });
    size_t viewpoints = 0, edges = 0, bad = 0;
    for (size_t i = 0; i < list.size(); ++i) {
      if (!built[i]) {
        ++bad;
        r.error("connectivity " + list[i], failures[i]);
        continue;
      }
      viewpoints += built[i]->size();
      for (int v = 0; v < built[i]->size(); ++v) edges += built[i]->neighbors(v).size();
      graphs[list[i]] = std::move(built[i]);
    }
    size_t off_graph = 0;
    for (const auto& [_, eps] : splits)
      for (const auto& e : eps)
        for (const auto& vp : e.path) off_graph += !graphs.count(e.scan) || !graphs[e.scan]->contains(vp);
    if (off_graph) r.error("episodes vs graphs", count_of(off_graph, "episode viewpoints are in no navigation graph"));
    return count_of(graphs.size(), "graphs of ") + std::to_string(list.size()) + " scans, " +
           count_of(viewpoints, "viewpoints, ") + count_of(edges / 2, "edges") +
           (bad ? " (" + std::to_string(bad) + " failed)" : "");
  });

  return graphs;
}

// Object annotations: the published folder and/or DUET's merged file.
void check_objects(Report& r, const DataPaths& paths, const Splits& splits) {
  const fs::path bbox_dir = paths.get("bbox_dir"), bbox_merged = paths.get("bbox_merged");
  const bool have_merged = fs::exists(bbox_merged);
  auto describe = [&](const ObjectIndex& objects) {
    size_t goals = 0, listed = 0;  // goal viewpoints that list their target (the official success)
    for (const auto& [_, eps] : splits) {
      std::set<std::string> seen;
      for (const auto& e : eps)
        if (e.has_goal() && seen.insert(e.id).second) ++goals, listed += objects.is_visible(e.scan, e.path.back(), e.obj_id);
    }
    return count_of(objects.viewpoint_count(), "viewpoints with annotations, ") +
           count_of(objects.visible_count(), "visible objects; ") + std::to_string(listed) + " of " +
           std::to_string(goals) + " paths' goal viewpoints list their target";
  };
  r.check("objects (BBox/)", bbox_dir, !have_merged, [&] { return describe(ObjectIndex::load_dir(bbox_dir)); });
  r.check("objects (BBoxes.json)", bbox_merged, false, [&] { return describe(ObjectIndex::load_merged(bbox_merged)); });

}

// MiC's ROASP predictions, keyed "{scan}_{viewpoint}", checked against the graphs.
void check_roasp(Report& r, const DataPaths& paths, const Graphs& graphs) {
  size_t graph_viewpoints = 0;
  for (const auto& [_, g] : graphs) graph_viewpoints += g->size();
  for (const std::string key : {"roasp_room", "roasp_objects"}) {
    r.check(key, paths.get(key), true, [&] {
      const json doc = read_json(paths.get(key));
      if (!doc.is_object()) throw InputError(paths.get(key).string(), "$", "expected an object keyed by {scan}_{viewpoint}");
      size_t covered = 0;
      for (const auto& [k, _] : doc.items()) {
        auto cut = k.find('_');
        auto g = cut == std::string::npos ? graphs.end() : graphs.find(k.substr(0, cut));
        covered += g != graphs.end() && g->second->contains(k.substr(cut + 1));
      }
      return count_of(doc.size(), "viewpoints (") + std::to_string(covered) + " of " + std::to_string(graph_viewpoints) +
             " graph viewpoints)";
    });
  }
}

// The single files: codebook, demonstrations, R2R, GloVe, GPT-2 BPE.
void check_files(Report& r, const DataPaths& paths) {
  r.check("codebook", paths.get("codebook"), true,
          [&] { return count_of(json_size(paths.get("codebook"), json::value_t::object), "labels"); });
  r.check("demonstrations", paths.get("demonstrations"), true,
          [&] { return count_of(json_size(paths.get("demonstrations"), json::value_t::array), "demonstrations"); });
  r.check("fgr2r", paths.get("fgr2r"), true,
          [&] { return count_of(json_size(paths.get("fgr2r"), json::value_t::array), "episodes"); });
  r.check("r2r_train", paths.get("r2r_train"), true,
          [&] { return count_of(json_size(paths.get("r2r_train"), json::value_t::array), "episodes"); });
  r.check("glove_vocab", paths.get("glove_vocab"), true,
          [&] { return count_of(line_count(paths.get("glove_vocab")), "words"); });
  r.check("glove_npy", paths.get("glove_npy"), true, [&] { return npy_shape(paths.get("glove_npy")); });
  const fs::path gpt2 = paths.get("gpt2_tokenizer");
  r.check("gpt2_tokenizer encoder", gpt2 / "encoder.json", true,
          [&] { return count_of(json_size(gpt2 / "encoder.json", json::value_t::object), "tokens"); });
  r.check("gpt2_tokenizer merges", gpt2 / "vocab.bpe", true,
          [&] { return count_of(line_count(gpt2 / "vocab.bpe"), "lines"); });

}

// DUET's feature files, when given (--view-features, --object-features).
struct FeatureFiles {
  std::string views, objects;
  int image_feat_size = 768;
};

// "N of M graph viewpoints" for keys "{scan}_{viewpoint}".
std::string graph_coverage(const std::vector<std::string>& keys, const Graphs& graphs) {
  size_t covered = 0, total = 0;
  for (const auto& [_, g] : graphs) total += g->size();
  for (const auto& k : keys) {
    const auto cut = k.find('_');
    const auto g = cut == std::string::npos ? graphs.end() : graphs.find(k.substr(0, cut));
    covered += g != graphs.end() && g->second->contains(k.substr(cut + 1));
  }
  return std::to_string(covered) + " of " + std::to_string(total) + " graph viewpoints";
}

void check_view_features(Report& r, const FeatureFiles& f, const Graphs& graphs) {
  r.check("view features", f.views, true, [&] {
    const mic::features::ViewFeatureStore store(f.views, f.image_feat_size);
    size_t wrong = 0;
    std::string example;
    long long columns = 0;
    for (const auto& key : store.keys()) {
      const auto [rows, cols] = store.shape(key);
      columns = cols;
      if (rows == 36 && cols >= f.image_feat_size) continue;
      if (!wrong++) example = key + " is (" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
    }
    if (wrong)
      throw InputError(f.views, example.substr(0, example.find(' ')),
                       count_of(wrong, "keys are not (36, >= image_feat_size ") + std::to_string(f.image_feat_size) +
                           "), e.g. " + example);
    return count_of(store.keys().size(), "keys (") + graph_coverage(store.keys(), graphs) + "), 36 x " +
           std::to_string(columns) + " (the first " + std::to_string(f.image_feat_size) + " used)";
  });
}

void check_object_features(Report& r, const DataPaths& paths, const FeatureFiles& f, const Graphs& graphs) {
  r.check("object features", f.objects, true, [&] {
    const mic::features::ObjectFeatureStore store(f.objects, 16);
    const ObjectIndex objects = fs::exists(paths.get("bbox_merged")) ? ObjectIndex::load_merged(paths.get("bbox_merged"))
                                                                     : ObjectIndex::load_dir(paths.get("bbox_dir"));
    size_t count = 0, unknown = 0;
    std::string example;
    for (const auto& key : store.keys()) {
      const auto cut = key.find('_');
      if (cut == std::string::npos) throw InputError(f.objects, key, "expected a key {scan}_{viewpoint}");
      const std::string scan = key.substr(0, cut), viewpoint = key.substr(cut + 1);
      for (int id : store.get(scan, viewpoint)->obj_ids) {
        ++count;
        if (objects.is_visible(scan, viewpoint, id)) continue;
        if (!unknown++) example = key + " object " + std::to_string(id);
      }
    }
    if (unknown)
      throw InputError(f.objects, example.substr(0, example.find(' ')),
                       count_of(unknown, "object ids are not visible objects of their viewpoint in the BBox annotations, e.g. ") + example);
    return count_of(store.keys().size(), "keys (") + graph_coverage(store.keys(), graphs) + "), " +
           count_of(count, "objects, each visible there in the BBox annotations");
  });
}

void check_data(const DataPaths& paths, const FeatureFiles& features) {
  Report r;
  std::printf("data root: %s\n", paths.root.string().c_str());
  const Splits splits = check_episodes(r, paths);
  const Graphs graphs = check_graphs(r, paths, splits);
  check_objects(r, paths, splits);
  check_roasp(r, paths, graphs);
  check_files(r, paths);
  if (!features.views.empty()) check_view_features(r, features, graphs);
  if (!features.objects.empty()) check_object_features(r, paths, features, graphs);
  std::printf("\n%d missing, %d error(s)\n", r.missing, r.errors);
  if (r.missing || r.errors) throw std::runtime_error("the data root is incomplete (see above; scripts/fetch_data.sh DIR fetches it)");
}

int run_data(const std::vector<std::string>& args) {
  std::string data, config;
  FeatureFiles features;
  po::options_description opts(
      "mic data check [--data ROOT] [--config FILE] [--view-features FILE] [--object-features FILE]\n\n"
      "Says what a data root holds (episodes per split, scans, viewpoints with object\n"
      "annotations, ROASP predictions, demonstrations, FGR2R, GloVe, GPT-2 tokenizer) and\n"
      "what is missing; every file is parsed. Exits non-zero when anything required is\n"
      "missing or malformed. With DUET's feature files (HDF5), also what they cover:\n"
      "keys of graph viewpoints, shapes, and object ids not in the BBox annotations.\n\noptions");
  opts.add_options()("help,h", "this text")
      ("data", po::value(&data), "data root (default: $MIC_DATA, else ../shared/data beside the source checkout)")
      ("config", po::value(&config), "YAML file whose `data:` section overrides data paths")
      ("view-features", po::value(&features.views), "DUET's view features, e.g. pth_vit_base_patch16_224_imagenet.hdf5")
      ("image-feat-size", po::value(&features.image_feat_size)->default_value(768), "columns of a view feature used")
      ("object-features", po::value(&features.objects),
       "DUET's object features, e.g. obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5");
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::cout << opts << "\n";
    return args.empty() ? 2 : 0;
  }
  if (args[0] != "check") {
    std::cerr << "mic data: unknown subcommand '" << args[0] << "' (mic data check --help)\n";
    return 2;
  }
  po::variables_map vm;
  if (!mic::cli::parse_options(std::vector<std::string>(args.begin() + 1, args.end()), opts, vm)) return 0;
  check_data(DataPaths::from_cli(data, config), features);
  return 0;
}
}  // namespace
MIC_COMMAND("data", "check a data root: what it holds and what is missing (mic data check)", run_data);
