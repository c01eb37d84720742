#include "report/map_svg.hpp"

#include <algorithm>
#include <map>
#include <numeric>
#include <sstream>

#include "report/html.hpp"

namespace mic::core::report {

namespace {
// SVG user units are metres, y up in the world, down in SVG.
std::string xy(const Position& p, const char* xa = "x", const char* ya = "y") {
  return std::string(" ") + xa + "='" + num(p.x) + "' " + ya + "='" + num(-p.y) + "'";
}

// The house: edges within the floor as one path, viewpoints as dots.
void draw_house(const NavGraph& g, Floors& f, int floor) {
  std::ostringstream edges, dots;
  Floors::Box& b = f.box[floor];
  for (int i = 0; i < g.size(); ++i) {
    if (f.floor_of[i] != floor) continue;
    const Position& a = g.position(i);
    b.min_x = std::min(b.min_x, a.x), b.max_x = std::max(b.max_x, a.x);
    b.min_y = std::min(b.min_y, a.y), b.max_y = std::max(b.max_y, a.y);
    dots << "M" << num(a.x) << " " << num(-a.y) << "h0";
    for (const auto& e : g.neighbors(i)) {
      if (e.to < i || f.floor_of[e.to] != floor) continue;
      const Position& c = g.position(e.to);
      edges << "M" << num(a.x) << " " << num(-a.y) << "L" << num(c.x) << " " << num(-c.y);
    }
  }
  f.house[floor] = "<path class='house' stroke-width='0.06' d='" + edges.str() +
                   "'/><path class='vps' stroke-width='0.22' d='" + dots.str() + "'/>";
}
}  // namespace

Floors split_floors(const NavGraph& graph) {
  Floors f;
  const int n = graph.size();
  f.floor_of.assign(n, 0);
  if (n == 0) return f;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return graph.position(a).z < graph.position(b).z; });
  std::vector<std::vector<int>> levels(1);
  for (int k = 0; k < n; ++k) {
    if (k > 0 && graph.position(order[k]).z - graph.position(order[k - 1]).z > 1.0) levels.emplace_back();
    levels.back().push_back(order[k]);
  }
  auto mean = [&](const std::vector<int>& l) {
    double s = 0;
    for (int i : l) s += graph.position(i).z;
    return s / static_cast<double>(l.size());
  };
  const size_t min_size = std::max<size_t>(2, static_cast<size_t>(0.05 * n));
  std::vector<std::vector<int>> kept;
  std::vector<int> loose;
  for (auto& l : levels) {
    if (l.size() >= min_size) {
      kept.push_back(std::move(l));
    } else {
      loose.insert(loose.end(), l.begin(), l.end());
    }
  }
  if (kept.empty()) kept.push_back(std::move(loose)), loose.clear();
  for (const auto& l : kept) f.mean_z.push_back(mean(l));
  for (size_t k = 0; k < kept.size(); ++k) {
    for (int i : kept[k]) f.floor_of[i] = static_cast<int>(k);
  }
  for (int i : loose) {
    size_t best = 0;
    for (size_t k = 1; k < f.mean_z.size(); ++k) {
      if (std::abs(graph.position(i).z - f.mean_z[k]) < std::abs(graph.position(i).z - f.mean_z[best])) best = k;
    }
    f.floor_of[i] = static_cast<int>(best);
  }
  f.house.resize(f.mean_z.size());
  f.box.resize(f.mean_z.size());
  for (int k = 0; k < f.count(); ++k) draw_house(graph, f, k);
  return f;
}

namespace {

struct Panel {
  int floor;
  Floors::Box box;
  std::ostringstream body;
};

void draw_marker(const Position& a, const char* cls, double r, const std::string& title, Panel& p) {
  p.body << "<circle class='" << cls << "'" << xy(a, "cx", "cy") << " r='" << num(r) << "' stroke-width='0.05'><title>"
         << esc(title) << "</title></circle>";
}

// The walked hops on this floor: solid between consecutive decisions, dashed
// along a global move's path, purple when the hop changes floor.
void draw_trajectory(const NavGraph& g, const Floors& floors, const MapOverlay& o, Panel& p) {
  std::vector<bool> jump(o.trajectory.size(), false);
  for (size_t s = 0; s < o.decision_index.size(); ++s) {
    const int from = o.decision_index[s];
    const int to = s + 1 < o.decision_index.size() ? o.decision_index[s + 1] : static_cast<int>(o.trajectory.size()) - 1;
    if (to - from > 1) {
      for (int k = from + 1; k <= to; ++k) jump[k] = true;
    }
  }
  for (size_t k = 1; k < o.trajectory.size(); ++k) {
    const int a = g.index(o.trajectory[k - 1]), b = g.index(o.trajectory[k]);
    if (floors.floor_of[a] != p.floor && floors.floor_of[b] != p.floor) continue;
    const bool stairs = floors.floor_of[a] != floors.floor_of[b];
    p.body << "<line class='traj" << (jump[k] ? " jump" : "") << (stairs ? " stairs" : "") << "' data-hop='" << k
           << "' data-from='" << esc(o.trajectory[k - 1]) << "' data-to='" << esc(o.trajectory[k]) << "'"
           << xy(g.position(a), "x1", "y1") << xy(g.position(b), "x2", "y2") << " stroke-width='0.09' marker-end='url(#"
           << o.id << "arrow)'/>";
  }
}

// Step numbers at the viewpoints where the steps decided ("3,7" on a revisit).
void draw_steps(const NavGraph& g, const Floors& floors, const MapOverlay& o, Panel& p) {
  std::map<std::string, std::string> labels;
  for (size_t s = 0; s < o.decision_index.size(); ++s) {
    std::string& l = labels[o.trajectory[o.decision_index[s]]];
    l += (l.empty() ? "" : ",") + std::to_string(s);
  }
  for (const auto& [vp, label] : labels) {
    const int i = g.index(vp);
    if (floors.floor_of[i] != p.floor) continue;
    Position at = g.position(i);
    draw_marker(at, "step", 0.16, "step " + label + " at " + vp, p);
    at.x += 0.22, at.y += 0.22;
    p.body << "<text class='step-no'" << xy(at) << " font-size='0.5'>" << esc(label) << "</text>";
  }
}

void draw_points(const NavGraph& g, const Floors& floors, const MapOverlay& o, Panel& p) {
  auto on_floor = [&](const std::string& vp) { return floors.floor_of[g.index(vp)] == p.floor; };
  for (const auto& vp : o.goal_viewpoints) {
    if (g.contains(vp) && on_floor(vp)) draw_marker(g.position(g.index(vp)), "goal", 0.3, "sees the target: " + vp, p);
  }
  for (const auto& vp : o.grounded_viewpoints) {
    if (!g.contains(vp) || !on_floor(vp)) continue;
    const Position& a = g.position(g.index(vp));
    p.body << "<rect class='grounded' x='" << num(a.x - 0.14) << "' y='" << num(-a.y - 0.14)
           << "' width='0.28' height='0.28' stroke-width='0.04'><title>sees the grounded object: " << esc(vp)
           << "</title></rect>";
  }
  if (o.trajectory.empty()) return;
  if (on_floor(o.trajectory.front())) draw_marker(g.position(g.index(o.trajectory.front())), "start", 0.26, "start", p);
  draw_trajectory(g, floors, o, p);
  draw_steps(g, floors, o, p);
  const std::string& last = o.trajectory.back();
  if (on_floor(last)) {
    const Position& a = g.position(g.index(last));
    p.body << "<path class='stop' stroke-width='0.12' stroke='#d0312d' d='M" << num(a.x - 0.3) << " " << num(-a.y - 0.3)
           << "l0.6 0.6m0 -0.6l-0.6 0.6'><title>" << (o.stopped ? "stopped here" : "ended here (no stop)")
           << "</title></path>";
  }
}

}  // namespace

std::string map_svg(const NavGraph& g, const Floors& floors, const MapOverlay& o) {
  std::set<int> touched;
  for (const auto& vp : o.trajectory) touched.insert(floors.floor_of[g.index(vp)]);
  for (const auto& vp : o.goal_viewpoints) {
    if (g.contains(vp)) touched.insert(floors.floor_of[g.index(vp)]);
  }
  if (touched.empty() && floors.count() > 0) touched.insert(0);
  std::ostringstream s;
  s << "<div class='floors'>";
  for (int floor : touched) {
    Panel p;
    p.floor = floor;
    p.box = floors.box[floor];
    draw_points(g, floors, o, p);
    const double pad = 1.0, w = p.box.max_x - p.box.min_x + 2 * pad, h = p.box.max_y - p.box.min_y + 2 * pad;
    const double scale = std::min(40.0, 520.0 / std::max(w, h));
    s << "<figure class='floor'><figcaption>floor " << floor + 1 << " of " << floors.count() << " (z ≈ "
      << num(floors.mean_z[floor], 1) << " m)</figcaption><svg class='map' xmlns='http://www.w3.org/2000/svg' width='"
      << static_cast<int>(w * scale) << "' height='" << static_cast<int>(h * scale) << "' viewBox='"
      << num(p.box.min_x - pad) << " " << num(-p.box.max_y - pad) << " " << num(w) << " " << num(h)
      << "'><defs><marker id='" << o.id << "arrow' viewBox='0 0 10 10' refX='9' refY='5' markerWidth='4' "
      << "markerHeight='4' orient='auto'><path d='M0 0L10 5L0 10z' fill='#1f5fbf'/></marker></defs>" << floors.house[floor]
      << p.body.str()
      << "</svg></figure>";
  }
  s << "</div>";
  if (!o.caption.empty()) s << "<p class='meta'>" << esc(o.caption) << "</p>";
  s << "<p class='legend meta'><span><i class='sw' style='background:#2e9b3a'></i>start</span>"
       "<span><i class='sw' style='background:#f5c400'></i>sees the target</span>"
       "<span><i class='sw' style='background:#a04bd1'></i>sees the grounded object</span>"
       "<span><i class='sw' style='background:#d0312d'></i>where it ended</span>"
       "<span>blue: walked (dashed: a global move's path, purple: between floors), numbers: steps</span></p>";
  return s.str();
}

}  // namespace mic::core::report
