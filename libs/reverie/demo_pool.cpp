#include "mic/reverie/demo_pool.hpp"

#include <algorithm>
#include <cctype>
#include <sstream>
#include <unordered_set>

#include "mic/base/hash.hpp"
#include "mic/base/io.hpp"
#include "mic/formats/pyliteral.hpp"
#include "mic/reverie/ranking.hpp"

namespace mic_support {

using mic::base::InputError;
using mic::fnv1a;
using mic::base::read_json;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

void add_unique(DemoPool& pool, std::unordered_set<std::string>& keys, mic::Demonstration demo) {
  if (!keys.insert(demo.key).second) return;
  demo.origin = pool.origin();
  demo.index = static_cast<int>(pool.demos.size());
  pool.demos.push_back(std::move(demo));
}

}  // namespace

std::string step_text(const std::string& step) {
  if (step.rfind("Step ", 0) != 0) return step;
  std::size_t k = 5;
  while (k < step.size() && std::isdigit(static_cast<unsigned char>(step[k]))) ++k;
  if (k == 5 || k >= step.size() || step[k] != ':') return step;
  return trim(step.substr(k + 1));
}

std::uint64_t DemoPool::content_hash() const {
  std::uint64_t h = fnv1a(name);
  for (const auto& d : demos) {
    h = fnv1a(d.key + '\x1f', h);
    for (const auto& s : d.steps) h = fnv1a(s + '\x1e', h);
  }
  return h;
}

DemoPool load_mic_pool(const std::string& path, const std::string& shown_file) {
  const nlohmann::json j = read_json(path);
  if (!j.is_array()) throw InputError(path, "", "expected a list of demonstrations (\"\\nStep 1: ...\")");
  DemoPool pool;
  pool.name = "mic";
  pool.file = shown_file;
  pool.entries_read = j.size();
  std::unordered_set<std::string> keys;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string where = "[" + std::to_string(i) + "]";
    if (!j[i].is_string()) throw InputError(path, where, "expected a string of steps, found " + j[i].dump());
    mic::Demonstration demo;
    std::istringstream lines(j[i].get<std::string>());
    std::string line;
    while (std::getline(lines, line)) {
      line = trim(line);
      if (line.empty()) continue;
      if (!demo.key.empty()) demo.key += ' ';
      demo.key += step_text(line);
      demo.steps.push_back(line);
    }
    if (demo.steps.empty()) throw InputError(path, where, "empty demonstration");
    add_unique(pool, keys, std::move(demo));
  }
  if (pool.demos.empty()) throw InputError(path, "", "no demonstrations");
  return pool;
}

DemoPool load_fgr2r_pool(const std::string& path, const std::string& shown_file) {
  const nlohmann::json j = read_json(path);
  if (!j.is_array()) throw InputError(path, "", "expected a list of FGR2R episodes");
  DemoPool pool;
  pool.name = "fgr2r";
  pool.file = shown_file;
  std::unordered_set<std::string> keys;
  for (std::size_t e = 0; e < j.size(); ++e) {
    const std::string where = "[" + std::to_string(e) + "]";
    const auto& ep = j[e];
    if (!ep.is_object() || !ep.contains("instructions") || !ep["instructions"].is_array())
      throw InputError(path, where + ".instructions", "missing; expected a list of instructions");
    if (!ep.contains("new_instructions") || !ep["new_instructions"].is_string())
      throw InputError(path, where + ".new_instructions", "missing; expected a Python-literal string");
    const auto& instructions = ep["instructions"];
    const nlohmann::json subs =
        parse_python_literal(ep["new_instructions"].get<std::string>(), path + ": " + where + ".new_instructions");
    if (!subs.is_array()) throw InputError(path, where + ".new_instructions", "expected a list per instruction");
    pool.entries_read += instructions.size();
    // Sub-instruction lists pair with instructions by position; an episode
    // may list fewer (path 757 of val_seen has 3 for 4): the rest is skipped.
    if (subs.size() < instructions.size()) pool.skipped += instructions.size() - subs.size();
    for (std::size_t k = 0; k < std::min(subs.size(), instructions.size()); ++k) {
      const std::string field = where + ".new_instructions[" + std::to_string(k) + "]";
      if (!instructions[k].is_string()) throw InputError(path, where + ".instructions", "expected strings");
      if (!subs[k].is_array()) throw InputError(path, field, "expected a list of sub-instructions");
      mic::Demonstration demo;
      demo.key = trim(instructions[k].get<std::string>());
      for (const auto& sub : subs[k]) {
        std::string text;
        if (sub.is_string()) {
          text = trim(sub.get<std::string>());
        } else if (sub.is_array()) {
          for (const auto& w : sub) {
            if (!w.is_string()) throw InputError(path, field, "expected words (strings), found " + w.dump());
            if (!text.empty()) text += ' ';
            text += w.get<std::string>();
          }
        } else {
          throw InputError(path, field, "expected a sub-instruction (word list or string), found " + sub.dump());
        }
        if (text.empty()) continue;
        demo.steps.push_back("Step " + std::to_string(demo.steps.size() + 1) + ": " + text);
      }
      if (demo.steps.empty() || demo.key.empty()) {
        ++pool.skipped;
        continue;
      }
      add_unique(pool, keys, std::move(demo));
    }
  }
  if (pool.demos.empty()) throw InputError(path, "", "no demonstrations");
  return pool;
}

mic::ParamSpec pool_param() {
  return mic::param("pool", "mic", "demonstration pool: mic (the MiC set) or fgr2r (an FGR2R file)");
}
mic::ParamSpec pool_file_param() {
  return mic::param("pool_file", "",
                    "pool file under the data root; empty = mic/Demonstration Set.json or "
                    "fgr2r/FGR2R_val_seen.json (a sample: evaluate on other houses)");
}

DemoPool load_pool(const mic::Params& params, const mic::PluginContext& ctx) {
  const std::string& kind = params.get_string("pool");
  std::string file = params.get_string("pool_file");
  if (kind == "mic") {
    if (file.empty()) file = kMicPoolFile;
    return load_mic_pool(ctx.data_path(file), file);
  }
  if (kind == "fgr2r") {
    if (file.empty()) file = kFgr2rPoolFile;
    return load_fgr2r_pool(ctx.data_path(file), file);
  }
  throw std::runtime_error("parameter 'pool': '" + kind + "': expected mic or fgr2r");
}

std::vector<mic::DemoMatch> best_matches(const DemoPool& pool, const Eigen::VectorXd& scores, std::size_t n) {
  if (static_cast<std::size_t>(scores.size()) != pool.demos.size())
    throw std::logic_error("best_matches: one score per demonstration expected");
  std::vector<mic::DemoMatch> out;
  for (int i : top_indices(scores, n)) out.push_back({pool.demos[i], scores[i]});
  return out;
}

}  // namespace mic_support
