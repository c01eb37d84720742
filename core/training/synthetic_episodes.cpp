#include "training/synthetic_episodes.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include "mic/reverie/navigation_goal.hpp"
#include "mic/text/text.hpp"

namespace mic::core {

namespace {

// REVERIE's action phrases ("... and <verb> the <object>").
const std::vector<std::string> kVerbs = {"clean", "touch", "bring me", "wipe", "pick up", "check", "dust", "look at"};
// Annotated classes that are no object to fetch or clean.
const std::vector<std::string> kNotTargets = {"wall", "floor", "ceiling", "unknown", "misc", "objects", "void"};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// The words of `instruction` before its first " and ", when they name a room
// and not `target` (the source episode's object): the human room phrase.
std::string room_phrase(const std::string& instruction, const std::string& target) {
  const std::string low = lower(instruction);
  const size_t cut = low.find(" and ");
  if (cut == std::string::npos) return "";
  std::string phrase = instruction.substr(0, cut);
  while (!phrase.empty() && (std::isspace(static_cast<unsigned char>(phrase.back())) || phrase.back() == ','))
    phrase.pop_back();
  if (phrase.empty() || mic_support::first_room_in_text(phrase).empty()) return "";
  const std::vector<std::string> clause = mic_support::words(phrase);
  for (const std::string& w : mic_support::words(target)) {
    for (const std::string& c : clause)
      if (mic_support::singular(c) == mic_support::singular(w)) return "";
  }
  return phrase;
}

// Viewpoints whose shortest path to `goal` has 4 to 6 moves.
std::vector<int> starts_for(const Scan& scan, int goal) {
  std::vector<int> out;
  for (int v = 0; v < scan.graph.size(); ++v) {
    const size_t moves = scan.paths.path(v, goal).size();
    if (moves >= 5 && moves <= 7) out.push_back(v);
  }
  return out;
}

template <class T>
const T& pick(const std::vector<T>& v, std::mt19937_64& rng) {
  return v[static_cast<size_t>(rng() % v.size())];
}

}  // namespace

std::vector<Episode> synthetic_episodes(const World& world, const std::vector<const Episode*>& sources, int per_path) {
  std::vector<Episode> out;
  if (per_path <= 0) return out;
  // Paths in first-occurrence order, each with its instructions.
  std::vector<std::string> order;
  std::map<std::string, std::vector<const Episode*>> by_path;
  for (const Episode* e : sources) {
    if (!e->has_goal() || !world.has_scan(e->scan)) continue;
    auto [it, added] = by_path.emplace(e->id, std::vector<const Episode*>{});
    if (added) order.push_back(e->id);
    it->second.push_back(e);
  }
  for (const std::string& id : order) {
    const std::vector<const Episode*>& instructions = by_path.at(id);
    const Episode& src = *instructions.front();
    const Scan& scan = world.scan(src.scan);
    const std::string& goal_id = src.path.back();
    const int goal = scan.graph.index(goal_id);
    if (goal < 0) continue;
    const std::string target_name = world.objects().name(src.scan, goal_id, src.obj_id);
    std::vector<std::string> phrases;
    for (const Episode* e : instructions) {
      std::string p = room_phrase(e->instruction, target_name);
      if (!p.empty()) phrases.push_back(std::move(p));
    }
    std::vector<int> others;  // objects at the goal that can be targets
    for (const auto& o : world.objects().visible(src.scan, goal_id)) {
      const std::string& name = world.objects().name(src.scan, goal_id, o.obj_id);
      if (o.obj_id != src.obj_id && !name.empty() &&
          std::find(kNotTargets.begin(), kNotTargets.end(), lower(name)) == kNotTargets.end())
        others.push_back(o.obj_id);
    }
    const std::vector<int> starts = starts_for(scan, goal);
    if (phrases.empty() || others.empty() || starts.empty()) continue;
    for (int k = 0; k < per_path && k < static_cast<int>(others.size()); ++k) {
      std::mt19937_64 rng(mic::fnv1a(id + "#" + std::to_string(k)));
      // The k-th object of a shuffle, so a path's episodes have distinct targets.
      std::vector<int> targets = others;
      std::shuffle(targets.begin(), targets.end(), rng);
      Episode e;
      e.id = "syn" + std::to_string(k) + "-" + id;
      e.instr_id = e.id + "_0";
      e.scan = src.scan;
      e.obj_id = targets[static_cast<size_t>(k)];
      for (int v : scan.paths.path(pick(starts, rng), goal)) e.path.push_back(scan.graph.id(v));
      e.heading = static_cast<double>(rng() % 3600) / 3600.0 * 2 * M_PI;
      e.instruction = pick(phrases, rng) + " and " + pick(kVerbs, rng) + " the " +
                      world.objects().name(src.scan, goal_id, e.obj_id);
      out.push_back(std::move(e));
    }
  }
  return out;
}

}  // namespace mic::core
