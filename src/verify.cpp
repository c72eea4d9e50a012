#include "ftnav/verify.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <set>
#include <span>
#include <sstream>

#include "ftnav/barrier.hpp"
#include "ftnav/error.hpp"
#include "ftnav/run_dir.hpp"
#include "neighbors.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/scenario_io.hpp"
#include "verify_world.hpp"

namespace ftnav {

namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string(), "", "cannot read (is this a run directory?)");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The recorded frames: rows of agents (their ids ascending within a frame), positions and B
// (NaN if not recorded).
struct Frames {
  std::vector<double> t;            // (frames)
  std::vector<std::size_t> first;   // (frames + 1) frame k's rows are [first[k], first[k+1])
  std::vector<std::uint64_t> id;    // (rows)
  std::vector<double> x;            // (rows x dim)
  std::vector<double> B;            // (rows)
};

double parse_number(std::string_view cell, const std::string& source, std::size_t line, const char* column) {
  double v = std::numeric_limits<double>::quiet_NaN();
  if (cell.empty()) return v;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
  if (ec != std::errc() || end != cell.data() + cell.size())
    throw InputError(source, "line " + std::to_string(line) + ": " + column,
                     "expected a number, got \"" + std::string(cell) + "\"");
  return v;
}

Frames read_trajectory(const fs::path& path, int dim, bool& has_barrier) {
  const std::string source = path.string();
  std::ifstream in(path);
  if (!in) throw InputError(source, "", "cannot read (the run recorded no trajectory: --record-every 0?)");
  std::string line;
  std::getline(in, line);
  const std::string expect = dim == 2 ? "t,agent,x,y,vx,vy,B" : "t,agent,x,y,z,vx,vy,vz,B";
  if (line != expect) throw InputError(source, "line 1", "expected the header \"" + expect + "\"");
  Frames f;
  std::vector<std::string_view> cells;
  std::size_t lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    // every row ends with a newline (the writer's rule): a last row without one was cut
    if (in.eof()) throw InputError(source, "line " + std::to_string(lineno), "the file ends inside a row (truncated?)");
    if (line.empty()) continue;
    cells.clear();
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = line.find(',', start);
      cells.emplace_back(line.data() + start, (comma == std::string::npos ? line.size() : comma) - start);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (cells.size() != static_cast<std::size_t>(2 * dim + 3))
      throw InputError(source, "line " + std::to_string(lineno), "expected " + std::to_string(2 * dim + 3) + " columns");
    const double t = parse_number(cells[0], source, lineno, "t");
    const double agent = parse_number(cells[1], source, lineno, "agent");
    if (!(agent >= 0.0 && agent == std::floor(agent) && agent < 9e15))
      throw InputError(source, "line " + std::to_string(lineno) + ": agent", "expected an agent id (an integer >= 0)");
    const auto id = static_cast<std::uint64_t>(agent);
    // a frame is a run of rows of one time, ids ascending
    const bool same_frame = !f.t.empty() && t == f.t.back() && id > f.id.back();
    if (!same_frame) {
      if (!f.t.empty() && t == f.t.back())
        throw InputError(source, "line " + std::to_string(lineno) + ": agent",
                         "agent " + std::to_string(id) + " after agent " + std::to_string(f.id.back()) +
                             " at the same time (rows by frame, agents in order of their ids)");
      f.t.push_back(t);
      f.first.push_back(f.id.size());
    }
    f.id.push_back(id);
    for (int k = 0; k < dim; ++k) f.x.push_back(parse_number(cells[2 + k], source, lineno, "x"));
    const double B = parse_number(cells.back(), source, lineno, "B");
    if (!cells.back().empty()) has_barrier = true;
    f.B.push_back(B);
  }
  if (f.t.empty()) throw InputError(source, "", "no frames");
  f.first.push_back(f.id.size());
  return f;
}

// The agents of each frame, replayed from the scenario's events (events.hpp) on their own,
// apart from the simulation's edits: a frame at t shows the agents after every event at or
// before t. Only what the checks read is kept: starts, goals, radii, ids and whether an agent
// steers through route points (then its B is not checked).
struct AgentTable {
  Scenario s;
  std::vector<std::uint64_t> id;
  std::vector<std::uint8_t> routed;
  std::vector<Event> events;  // by time, ties in their order
  std::size_t next = 0;
  std::uint64_t next_id = 0;
  std::size_t ever_routed = 0;

  explicit AgentTable(const Scenario& s0) : s(s0) {
    const std::size_t n = s.N();
    for (std::size_t i = 0; i < n; ++i) {
      id.push_back(i);
      routed.push_back(s.route_length(i) > 0);
      ever_routed += routed.back();
    }
    next_id = n;
    events = s.events;
    std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
    s.events.clear();
    s.route_start.clear();
    s.route.clear();
    s.waypoint_start.clear();
    s.waypoints.clear();
  }

  std::size_t slot(std::uint64_t who) const {
    const auto it = std::find(id.begin(), id.end(), who);
    if (it == id.end()) throw InputError(s.source, "events", "no agent " + std::to_string(who) + " to change");
    return static_cast<std::size_t>(it - id.begin());
  }

  void apply(const Event& e) {
    const std::size_t dim = static_cast<std::size_t>(s.dimension);
    const bool routing = s.routing == "visibility" && (!s.obstacles.empty() || s.workspace == WorkspaceShape::box);
    if (e.kind == Event::Kind::set_goal) {
      const std::size_t i = slot(e.agent);
      std::copy(e.goal.begin(), e.goal.end(), s.goal.begin() + static_cast<long>(i * dim));
      routed[i] = !e.waypoints.empty() || routing;
      ever_routed += routed[i];
    } else if (e.kind == Event::Kind::add) {
      if (s.radius.empty()) s.radius.assign(s.N(), s.params.r);
      s.start.insert(s.start.end(), e.added.start.begin(), e.added.start.end());
      s.goal.insert(s.goal.end(), e.added.goal.begin(), e.added.goal.end());
      s.radius.push_back(e.added.radius > 0.0 ? e.added.radius : s.params.r);
      id.push_back(next_id++);
      routed.push_back(!e.added.waypoints.empty() || routing);
      ever_routed += routed.back();
    } else if (e.kind == Event::Kind::remove) {
      const std::size_t i = slot(e.agent);
      auto rows = [&](std::vector<double>& v, std::size_t w) {
        if (!v.empty()) v.erase(v.begin() + static_cast<long>(i * w), v.begin() + static_cast<long>((i + 1) * w));
      };
      rows(s.start, dim);
      rows(s.goal, dim);
      rows(s.radius, 1);
      rows(s.max_speed, 1);
      id.erase(id.begin() + static_cast<long>(i));
      routed.erase(routed.begin() + static_cast<long>(i));
    }
  }

  // applies the events up to t; true if the agents changed
  bool advance(double t) {
    bool changed = false;
    for (; next < events.size() && events[next].t <= t; ++next) {
      apply(events[next]);
      changed = true;
    }
    return changed;
  }
};

std::string num(double x) {
  std::ostringstream o;
  o << std::setprecision(4) << x;
  return o.str();
}

// Keeps the `cap` findings that come first under `before`.
template <class Before>
void keep_worst(std::vector<VerifyFinding>& v, const VerifyFinding& f, std::size_t cap, Before before) {
  if (cap == 0) return;
  if (v.size() == cap && !before(f, v.back())) return;
  auto at = std::upper_bound(v.begin(), v.end(), f, before);
  v.insert(at, f);
  if (v.size() > cap) v.pop_back();
}

// Over 80 lines: one pass over the frames that computes every check of the report together
// (distances, B, its increases, the rate), so each frame is read once. The agents of a frame
// are those the scenario's events leave at its time (AgentTable); across a frame where they
// changed, B's increase and rate are not measured.
template <int D>
void check(const Scenario& s0, const Frames& f, std::size_t worst, VerifyReport& r) {
  const std::size_t frames = f.t.size();
  const Params& p = s0.params;
  AgentTable table(s0);
  const Scenario& s = table.s;
  const bool world = verify_world::has_obstacles(s);
  r.obstacles = world;
  r.min_obstacle_clearance = std::numeric_limits<double>::infinity();
  r.min_clearance = std::numeric_limits<double>::infinity();
  std::vector<std::size_t> nearest, nearest_prev;
  std::vector<double> B, B_prev, gnorm_prev, rho_all;
  UniformGrid grid;
  r.min_distance = std::numeric_limits<double>::infinity();
  std::size_t n = s.N();
  auto position = [&](const double* x, std::size_t j) -> Vec<D> {
    return j < n ? Vec<D>(row<D>(x, j)) : Vec<D>(row<D>(s.static_position.data(), j - n));
  };
  auto by_size = [](const VerifyFinding& a, const VerifyFinding& b) { return a.value > b.value; };
  auto by_small = [](const VerifyFinding& a, const VerifyFinding& b) { return a.value < b.value; };

  for (std::size_t k = 0; k < frames; ++k) {
    const bool changed = table.advance(f.t[k]) || k == 0;
    const std::size_t m = s.M(), rows = f.first[k + 1] - f.first[k];
    n = s.N();
    if (rows != n || !std::equal(table.id.begin(), table.id.end(), f.id.begin() + static_cast<long>(f.first[k])))
      throw InputError("trajectory.csv", "t = " + num(f.t[k]),
                       "the frame's agents (" + std::to_string(rows) + ") are not those the scenario and its events "
                       "leave at that time (" + std::to_string(n) + ")");
    // agents of unequal radii: the pair of least clearance may be another than the nearest, and
    // lies within the nearest's distance + spread (the largest radius less the smallest)
    const double spread = s.radius_spread();
    const bool brute = n * (n + m) <= 4'000'000;
    nearest.resize(n);
    B.resize(n);
    if (changed) {
      nearest_prev.assign(n, 0);
      B_prev.assign(n, 0.0);
      gnorm_prev.assign(n, 0.0);
    }
    // findings name agents by id, static agents after every id (who() below)
    auto named = [&](std::size_t j) { return j < n ? table.id[j] : r.agents + (j - n); };
    const double* x = &f.x[f.first[k] * D];
    if (!brute) grid.build(D, std::span<const double>(x, n * D), s.static_position);
    bool below = false;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<D> x_i = row<D>(x, i);
      double best = std::numeric_limits<double>::infinity();
      std::size_t best_j = 0;
      if (brute) {
        for (std::size_t j = 0; j < n + m; ++j) {
          if (j == i) continue;
          const double d = (x_i - position(x, j)).norm();
          if (d < best) {
            best = d;
            best_j = j;
          }
        }
      } else {
        const Nearest q = grid.nearest(i);
        best_j = q.index;
        best = q.distance;
      }
      nearest[i] = best_j;
      double clearance = best - s.safety_distance(i, best_j);
      if (spread > 0.0) {
        auto consider = [&](std::size_t j, double d) {
          if (j != i) clearance = std::min(clearance, d - s.safety_distance(i, j));
        };
        if (brute) {
          for (std::size_t j = 0; j < n + m; ++j) consider(j, (x_i - position(x, j)).norm());
        } else {
          grid.for_each_within(x_i.data(), best + spread, [&](std::size_t j, double d2) { consider(j, std::sqrt(d2)); });
        }
      }
      // obstacles: the nearest point of any (brute force, verify_world.hpp); it is the barrier's
      // neighbour where it leaves less clearance than the nearest agent (as in the simulation)
      Vec<D> x_j = position(x, best_j);
      double sd_j = s.safety_distance(i, best_j);
      if (world) {
        const verify_world::Nearest ob = verify_world::nearest_obstacle(s, x_i.data());
        const double oc = ob.distance - s.obstacle_clearance(i);
        if (oc < r.min_obstacle_clearance) {
          r.min_obstacle_clearance = oc;
          r.closest_obstacle = {f.t[k], table.id[i], ob.obstacle, ob.distance, false};
        }
        if (oc < best - sd_j) {
          nearest[i] = n + m + ob.obstacle;  // for the switch test: an obstacle is a neighbour too
          x_j = Vec<D>(row<D>(ob.point, 0));
          sd_j = s.obstacle_clearance(i);
        }
        clearance = std::min(clearance, oc);
      }
      r.min_clearance = std::min(r.min_clearance, clearance);
      if (best < r.min_distance) {
        r.min_distance = best;
        r.closest = {f.t[k], table.id[i], named(best_j), best, false};
      }
      below |= clearance < 0.0;
      const BarrierTerms<D> b = barrier_terms<D>(x_i, row<D>(s.goal.data(), i), x_j, sd_j, p.eps);
      B[i] = b.B;
      // an agent with route points steers on B towards a target that changes between frames:
      // its B is not checked
      if (table.routed[i]) continue;
      if (r.has_barrier) {
        const double rec = f.B[f.first[k] + i];
        const double mis = std::abs(rec - b.B) / std::max(std::abs(b.B), 1e-300);
        if (!(mis <= r.max_b_mismatch)) {  // NaN counts as the worst
          r.max_b_mismatch = std::isnan(mis) ? std::numeric_limits<double>::infinity() : mis;
          r.worst_b_mismatch = {f.t[k], table.id[i], named(best_j), rec, false};
        }
      }
      if (!changed && r.has_barrier) {
        const bool moving = (row<D>(&f.x[f.first[k - 1] * D], i) - row<D>(s.goal.data(), i)).norm() > p.goal_tolerance;
        if (moving) {
          ++r.intervals;
          const bool switched = nearest[i] != nearest_prev[i];
          const double dt = f.t[k] - f.t[k - 1];
          if (B[i] > B_prev[i] * (1.0 + 1e-12)) {
            ++r.increases;
            r.increases_at_switch += switched;
            keep_worst(r.worst_increases, {f.t[k - 1], table.id[i], named(nearest_prev[i]), (B[i] - B_prev[i]) / B_prev[i], switched},
                       worst, by_size);
          }
          const double rate = p.k1 * std::pow(gnorm_prev[i], p.alpha + 1.0);
          if (rate > 0.0 && dt > 0.0) {
            const double rho = -(B[i] - B_prev[i]) / dt / rate;
            rho_all.push_back(rho);
            r.rate_met += rho >= 0.99;
            keep_worst(r.worst_rate, {f.t[k - 1], table.id[i], named(nearest_prev[i]), rho, switched}, worst, by_small);
          }
        }
      }
      gnorm_prev[i] = b.g.norm();
    }
    r.frames_below_d_c += below;
    std::swap(nearest, nearest_prev);
    std::swap(B, B_prev);
  }
  r.routed_agents = table.ever_routed;
  if (rho_all.empty()) {
    r.rate_median = std::numeric_limits<double>::quiet_NaN();
  } else {
    auto mid = rho_all.begin() + static_cast<std::ptrdiff_t>(rho_all.size() / 2);
    std::nth_element(rho_all.begin(), mid, rho_all.end());
    r.rate_median = *mid;
  }
}

std::string who(const VerifyReport& r, const VerifyFinding& f) {
  std::ostringstream o;
  o << "t = " << num(f.t) << " s, agent " << f.agent << ", nearest "
    << (f.other < r.agents                ? "agent " + std::to_string(f.other)
        : f.other < r.agents + r.statics ? "static " + std::to_string(f.other - r.agents)
                                          : "an obstacle");
  if (f.switched) o << " (switched)";
  return o.str();
}

}  // namespace

bool VerifyReport::passed() const {
  return frames_below_d_c == 0 && (!has_barrier || max_b_mismatch <= 1e-9);
}

namespace {
// The run directory as a whole, before any of it is read: it must be one finished run
// (run.json, written last, matches every file it lists), and each file verify reads must be
// among them, not left by an earlier run. A trajectory neither listed nor there is left to
// read_trajectory, which says the run recorded none.
void check_run_directory(const fs::path& dir) {
  const std::set<std::string> listed = check_manifest(dir);
  for (const char* name : {"scenario.json", "summary.json", "trajectory.csv"}) {
    std::error_code ec;
    if (!listed.count(name) && fs::exists(dir / name, ec))
      throw InputError((dir / name).string(), "",
                       "not part of the run that run.json records (left by an earlier run?)");
  }
}
}  // namespace

VerifyReport verify_run(const fs::path& dir, std::size_t worst) {
  check_run_directory(dir);
  const fs::path scenario_path = dir / "scenario.json";
  const Scenario s = scenario_from_json(parse_json(read_file(scenario_path), scenario_path.string()),
                                        scenario_path.string());
  VerifyReport r;
  r.scenario = s.name;
  r.controller = s.controller;
  const fs::path summary_path = dir / "summary.json";
  if (fs::exists(summary_path)) {
    const nlohmann::json sum = parse_json(read_file(summary_path), summary_path.string());
    if (sum.contains("controller") && sum["controller"].is_string()) r.controller = sum["controller"].get<std::string>();
  }
  // every id that exists at some time: the scenario's agents and those its events add
  r.agents = s.N() + static_cast<std::size_t>(std::count_if(s.events.begin(), s.events.end(),
                                                            [](const Event& e) { return e.kind == Event::Kind::add; }));
  r.statics = s.M();
  r.d_c = s.params.d_c;
  r.own_radii = !s.default_radii();
  r.k1 = s.params.k1;
  r.alpha = s.params.alpha;
  const Frames f = read_trajectory(dir / "trajectory.csv", s.dimension, r.has_barrier);
  r.frames = f.t.size();
  with_dimension(s.dimension, [&](auto d) { check<decltype(d)::value>(s, f, worst, r); });
  return r;
}

std::string format_report(const VerifyReport& r) {
  std::ostringstream o;
  o << r.scenario << " / " << r.controller << ": " << r.agents << " agents, " << r.frames << " recorded frames\n";
  o << (r.frames_below_d_c == 0 ? "PASS" : "FAIL") << "  distance: min " << num(r.min_distance) << " m (d_c "
    << num(r.d_c) << ") at " << who(r, r.closest) << "; " << r.frames_below_d_c
    << (r.obstacles ? " frames below d_c or an obstacle clearance" : " frames below d_c");
  if (r.obstacles)
    o << "; obstacles: min clearance " << num(r.min_obstacle_clearance) << " m (distance "
      << num(r.closest_obstacle.value) << " m) at t = " << num(r.closest_obstacle.t) << " s, agent "
      << r.closest_obstacle.agent;
  // agents of their own radii: the safety distance is the pair's
  if (r.own_radii) o << " (each pair's own safety distance: min clearance " << num(r.min_clearance) << " m)";
  o << "\n";
  if (!r.has_barrier) {
    o << "----  barrier: the controller records no B; B checks skipped\n";
    return o.str();
  }
  if (r.routed_agents > 0)
    o << "----  barrier: " << r.routed_agents << " agents steer through route points (their target changes between "
      << "frames): their B is not checked\n";
  o << (r.max_b_mismatch <= 1e-9 ? "PASS" : "FAIL") << "  recorded B against B recomputed from the positions: max relative "
    << "difference " << num(r.max_b_mismatch);
  if (r.max_b_mismatch > 0.0) o << " at " << who(r, r.worst_b_mismatch);
  o << "\n";
  o << "info  B increases: " << r.increases << " of " << r.intervals << " agent-intervals ("
    << r.increases_at_switch << " across a nearest-agent switch)\n";
  for (const VerifyFinding& w : r.worst_increases)
    o << "        +" << num(100.0 * w.value) << "% at " << who(r, w) << "\n";
  o << "info  finite-time rate, rho = -(dB/dt) / (k1 ||grad B||^(alpha+1)): met (rho >= 0.99) in " << r.rate_met
    << " of " << r.intervals << " agent-intervals, median rho " << num(r.rate_median) << "\n";
  for (const VerifyFinding& w : r.worst_rate) o << "        rho " << num(w.value) << " at " << who(r, w) << "\n";
  return o.str();
}

}  // namespace ftnav
