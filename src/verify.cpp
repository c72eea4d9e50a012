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
  std::vector<double> v;            // (rows x dim)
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

Frames read_trajectory(std::istream& in, const std::string& source, int dim, bool& has_barrier) {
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
    // a frame is a run of rows of one time, ids ascending; a row of the same time that starts
    // again at the frame's first id begins a new frame (a duplicated frame: check_times fails it)
    const bool same_frame = !f.t.empty() && t == f.t.back() && id > f.id.back();
    const bool again = !f.t.empty() && t == f.t.back() && id == f.id[f.first.back()];
    if (!same_frame) {
      if (!f.t.empty() && t == f.t.back() && !again)
        throw InputError(source, "line " + std::to_string(lineno) + ": agent",
                         "agent " + std::to_string(id) + " after agent " + std::to_string(f.id.back()) +
                             " at the same time (rows by frame, agents in order of their ids)");
      f.t.push_back(t);
      f.first.push_back(f.id.size());
    }
    f.id.push_back(id);
    for (int k = 0; k < dim; ++k) f.x.push_back(parse_number(cells[2 + k], source, lineno, "x"));
    for (int k = 0; k < dim; ++k) f.v.push_back(parse_number(cells[2 + dim + k], source, lineno, "v"));
    const double B = parse_number(cells.back(), source, lineno, "B");
    if (!cells.back().empty()) has_barrier = true;
    f.B.push_back(B);
  }
  if (f.t.empty()) throw InputError(source, "", "no frames");
  f.first.push_back(f.id.size());
  return f;
}

std::string num(double x) {
  std::ostringstream o;
  o << std::setprecision(4) << x;
  return o.str();
}

// the shortest decimal that reads back to x (as trajectory.csv writes it)
std::string num_exact(double x) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

// What summary.json says about the steps, for the time sequence.
struct StepFacts {
  bool known = false;      // summary.json was read
  double dt_min = 0.0;     // [s] the shortest accepted step
  long long steps = -1;    // committed steps
};

void time_problem(VerifyReport& r, const std::string& what) {
  if (r.time_problems++ == 0) r.first_time_problem = what;
}

// The time sequence (docs/outputs.md, "ftnav verify", "Time sequence"). The run records the
// state after every K-th step (K = record_every) and the final state. While every step was
// full (summary dt_min == dt) t = steps dt exactly, so frame m sits at (s0 + m K) dt, s0 the
// first frame's step; the last frame is the final state, at most K steps after the one before.
// With shortened steps (certified halving) every step lies in [dt_min, dt], so a gap of K steps
// lies in [K dt_min, K dt]: some integer K must fit every gap but the last. In both cases, with
// the first frame at t = 0, ceil(steps / K) + 1 frames (frames - 2 < steps / K <= frames - 1).
// Times equal within 1e-9 dt [s].
void check_times(const Frames& f, double dt, const StepFacts& facts, VerifyReport& r) {
  const std::size_t F = f.t.size();
  const double tol = 1e-9 * dt;
  for (std::size_t k = 0; k < F; ++k) {
    if (!std::isfinite(f.t[k])) time_problem(r, "t = " + num(f.t[k]) + ": not a finite time");
    else if (k > 0 && !(f.t[k] > f.t[k - 1]))
      time_problem(r, "t = " + num_exact(f.t[k]) + " s: not after the frame before it (t = " + num_exact(f.t[k - 1]) +
                          " s): a duplicated or reordered frame");
  }
  if (r.time_problems > 0) return;
  if (r.has_summary && std::abs(f.t[F - 1] - r.sum_t_final) > tol * std::max(1.0, r.sum_t_final / dt))
    time_problem(r, "t = " + num_exact(f.t[F - 1]) + " s: the last frame is not at summary.json's t_final " +
                        num_exact(r.sum_t_final) + " s (the final state's frame missing?)");
  r.full_steps = !facts.known || facts.dt_min >= dt;
  double k_lo = 1.0, k_hi = std::numeric_limits<double>::infinity();  // the K that fit
  if (r.full_steps && F >= 3) {
    const double s0 = std::round(f.t[0] / dt), K = std::round((f.t[1] - f.t[0]) / dt);
    k_lo = k_hi = K;
    for (std::size_t m = 0; m + 1 < F && K >= 1.0; ++m) {
      const double expect = (s0 + static_cast<double>(m) * K) * dt;
      if (std::abs(f.t[m] - expect) > tol * std::max(1.0, s0 + static_cast<double>(m) * K)) {
        time_problem(r, "t = " + num_exact(f.t[m]) + " s: expected t = " + num_exact(expect) + " s (every " +
                            num(K) + " steps of dt " + num(dt) + " s): a frame missing or out of place before it");
        return;
      }
    }
  } else if (F >= 3) {
    for (std::size_t m = 0; m + 2 < F; ++m) {
      const double gap = f.t[m + 1] - f.t[m];
      k_lo = std::max(k_lo, std::ceil(gap / dt - 1e-9));
      k_hi = std::min(k_hi, std::floor(gap / facts.dt_min + 1e-9));
    }
  }
  if (facts.steps >= 0 && f.t[0] == 0.0 && F >= 2) {
    // frames - 2 < steps / K <= frames - 1
    const double st = static_cast<double>(facts.steps), fm = static_cast<double>(F);
    k_lo = std::max(k_lo, std::ceil(st / (fm - 1.0) - 1e-9));
    if (F >= 3) k_hi = std::min(k_hi, std::ceil(st / (fm - 2.0)) - 1.0);
  }
  if (F >= 2 && (F >= 3 || facts.steps >= 0) && k_lo <= k_hi && f.t[F - 1] - f.t[F - 2] > k_lo * dt + tol * (1.0 + f.t[F - 1] / dt))
    time_problem(r, "t = " + num_exact(f.t[F - 1]) + " s: the last frame is more than K = " + num(k_lo) +
                        " steps after the one before (t = " + num_exact(f.t[F - 2]) + " s): a frame missing before it");
  if (k_lo > k_hi)
    time_problem(r, "t = " + num_exact(f.t[0]) + " .. " + num_exact(f.t[F - 1]) + " s: " + std::to_string(F) +
                        " frames over " + std::to_string(facts.steps) + " steps fit no record_every K (gaps of K steps "
                        "of dt_min to dt): a frame missing or duplicated");
  else if (F >= 3 && k_lo == k_hi)
    r.record_every = static_cast<std::int64_t>(k_lo);
  else if (F == 2 && f.t[0] == 0.0 && facts.steps > 0)
    r.record_every = 0;  // one gap: K >= steps, not derivable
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
    const bool routing = s.routing == "visibility" && s.has_obstacles();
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

// Keeps the `cap` findings that come first under `before`.
template <class Before>
void keep_worst(std::vector<VerifyFinding>& v, const VerifyFinding& f, std::size_t cap, Before before) {
  if (cap == 0) return;
  if (v.size() == cap && !before(f, v.back())) return;
  auto at = std::upper_bound(v.begin(), v.end(), f, before);
  v.insert(at, f);
  if (v.size() > cap) v.pop_back();
}

constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

// The straight-line closest approach of a pair over an interval [m]: p = x_i - x_j at its
// start, w = their relative displacement; min over s in [0, 1] of ||p + s w||, at
// s* = clamp(-p.w / ||w||^2, 0, 1) (the certified steps' closest_approach, src/step_check.cpp).
template <int D>
double closest_approach(const Vec<D>& p, const Vec<D>& w) {
  const double w2 = w.squaredNorm();
  const double s = w2 > 0.0 ? std::clamp(-p.dot(w) / w2, 0.0, 1.0) : 0.0;
  return (p + s * w).norm();
}

// Between two frames (x0: the earlier one's rows, x1: the later's), straight-line motion of
// every kinetic agent i in both (prev[i]: its row in x0, kNone if none) and of each pair with
// another such agent or a static one: the closed-form minimum distance (closest_approach),
// against the pair's safety distance and r_i + r_j. Pairs: all (brute), or from the later
// frame's grid within safety distance + ||dx_i|| + max_k ||dx_k|| of x_i (a pair that came
// closer than its safety distance on the line is within that at the end of it).
template <int D, class Named>
void check_interval(const Scenario& s, const double* x0, const double* x1, const std::vector<std::size_t>& prev,
                    bool brute, const UniformGrid& grid, double t0, Named named, VerifyReport& r) {
  const std::size_t n = s.N(), m = s.M();
  double max_step = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (prev[i] != kNone) max_step = std::max(max_step, (Vec<D>(row<D>(x1, i)) - Vec<D>(row<D>(x0, prev[i]))).norm());
  const double excess = s.largest_excess();
  bool below = false, collide = false;
  auto pair = [&](std::size_t i, std::size_t j) {
    if (j < n && (j <= i || prev[j] == kNone)) return;  // each kinetic pair once
    const Vec<D> a0 = row<D>(x0, prev[i]);
    Vec<D> w = Vec<D>(row<D>(x1, i)) - a0, p;
    if (j < n) {
      const Vec<D> b0 = row<D>(x0, prev[j]);
      p = a0 - b0;
      w -= Vec<D>(row<D>(x1, j)) - b0;
    } else {
      p = a0 - Vec<D>(row<D>(s.static_position.data(), j - n));
    }
    const double d = closest_approach<D>(p, w);
    below |= d < s.safety_distance(i, j);
    collide |= d < s.radius_of(i) + s.radius_of(j);
    if (d < r.path_min_distance) {
      r.path_min_distance = d;
      r.path_closest = {t0, named(i), named(j), d, false};
    }
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (prev[i] == kNone) continue;
    if (brute) {
      for (std::size_t j = 0; j < n + m; ++j) pair(i, j);
    } else {
      const Vec<D> a1 = row<D>(x1, i);
      const double reach = s.params.d_c + (s.radius_of(i) - s.params.r) + excess + (a1 - Vec<D>(row<D>(x0, prev[i]))).norm() + max_step;
      grid.for_each_within(a1.data(), reach, [&](std::size_t j, double) { pair(i, j); });
    }
  }
  r.intervals_below += below;
  r.intervals_colliding += collide;
}

// How far x lies outside the workspace [m] (0 inside): beyond R (disk, ball) or beyond the
// box's nearest face; never with none.
template <int D>
double outside_by(const Scenario& s, const Vec<D>& x) {
  if (s.in_workspace(x.data())) return 0.0;
  if (s.workspace == WorkspaceShape::disk) return x.norm() - s.R;
  double d = 0.0;
  for (int k = 0; k < D; ++k) d = std::max({d, s.box_min[k] - x[k], x[k] - s.box_max[k]});
  return d;
}

// Every row of frame k: x and v finite (v may be non-finite in the last frame of a diverged
// run, docs/outputs.md, trajectory.csv), B finite where the run records B (the same exception);
// the workspace; and the speed since the agent's row in the frame before (prev),
// ||x_i(k) - x_i(k-1)|| / (t_k - t_{k-1}) [m/s], against r.speed_limit. Returns whether every
// position is finite (the geometric checks need it).
template <int D, class Named>
bool check_rows(const Scenario& s, const Frames& f, std::size_t k, const std::vector<std::size_t>& prev, Named named,
                std::set<std::uint64_t>& outside, VerifyReport& r) {
  const std::size_t first = f.first[k], rows = f.first[k + 1] - first;
  const bool last_of_diverged = k + 1 == f.t.size() && r.sum_diverged;
  bool finite = true;
  for (std::size_t i = 0; i < rows; ++i) {
    const Vec<D> x = row<D>(&f.x[first * D], i), v = row<D>(&f.v[first * D], i);
    const double B = f.B[first + i];
    const bool x_ok = x.allFinite(), v_ok = v.allFinite() || last_of_diverged;
    const bool b_ok = !r.has_barrier || std::isfinite(B) || last_of_diverged;
    finite &= x_ok;
    if (!(x_ok && v_ok && b_ok) && r.bad_numbers++ == 0)
      r.first_bad_number = "t = " + num(f.t[k]) + " s, agent " + std::to_string(named(i)) + ": " +
                           (!x_ok ? "position" : !v_ok ? "velocity" : "B") + " not a finite number";
    if (!v.allFinite()) ++r.diverging;
    if (!x_ok) continue;
    const double out = outside_by<D>(s, x);
    if (out > 0.0) {
      ++r.outside_rows;
      outside.insert(named(i));
      if (out > r.worst_outside.value) r.worst_outside = {f.t[k], named(i), 0, out, false};
    }
    const double dt = k > 0 ? f.t[k] - f.t[k - 1] : 0.0;
    if (prev[i] == kNone || !(dt > 0.0)) continue;
    const Vec<D> x0 = row<D>(&f.x[f.first[k - 1] * D], prev[i]);
    const double speed = (x - x0).norm() / dt;  // [m/s]
    if (!std::isfinite(speed) || speed > r.speed_limit) ++r.diverging;
    if (!(speed <= r.max_frame_speed)) {
      r.max_frame_speed = speed;
      r.fastest = {f.t[k - 1], named(i), 0, speed, false};
    }
  }
  return finite;
}

// prev[i]: the row in frame k-1 of frame k's row i, by id (rows ascend by id in both), kNone
// where the agent was not there.
void match_rows(const Frames& f, std::size_t k, std::vector<std::size_t>& prev) {
  const std::size_t a = f.first[k], rows = f.first[k + 1] - a;
  prev.assign(rows, kNone);
  if (k == 0) return;
  std::size_t j = f.first[k - 1];
  for (std::size_t i = 0; i < rows; ++i) {
    while (j < a && f.id[j] < f.id[a + i]) ++j;
    if (j < a && f.id[j] == f.id[a + i]) prev[i] = j - f.first[k - 1];
  }
}

// The neighbours of kinetic agent i in one frame (x: its rows): the nearest agent or static
// agent (all pairs, or the frame's grid), the least clearance over every pair within reach
// (agents of unequal radii: the pair of least clearance may be another than the nearest, within
// the nearest's distance + spread), whether a pair is below r_i + r_j, and the barrier's
// neighbour: the nearest agent, or an obstacle's nearest point where that leaves less clearance
// (as in the simulation). Records the least obstacle clearance in r.
template <int D>
struct Neighbour {
  std::size_t agent = 0;  // the nearest agent (< n) or static agent (n + j)
  std::size_t index = 0;  // the barrier's neighbour: agent, or n + m + obstacle (the switch test)
  double distance = std::numeric_limits<double>::infinity();  // [m] to the nearest agent
  double clearance = std::numeric_limits<double>::infinity(); // [m] least, over agents and obstacles
  bool collide = false;
  Vec<D> x = Vec<D>::Zero();  // the barrier's neighbour point
  double sd = 0.0;            // [m] its safety distance
};

template <int D, class Position>
Neighbour<D> neighbour_of(const Scenario& s, const double* x, std::size_t i, bool brute, const UniformGrid& grid,
                          Position position, double t, std::uint64_t id, VerifyReport& r) {
  const std::size_t n = s.N(), m = s.M();
  const Vec<D> x_i = row<D>(x, i);
  Neighbour<D> nb;
  if (brute) {
    for (std::size_t j = 0; j < n + m; ++j) {
      if (j == i) continue;
      const double d = (x_i - position(x, j)).norm();
      if (d < nb.distance) {
        nb.distance = d;
        nb.agent = j;
      }
    }
  } else {
    const Nearest q = grid.nearest(i);
    nb.agent = q.index;
    nb.distance = q.distance;
  }
  nb.index = nb.agent;
  nb.collide = nb.distance < s.radius_of(i) + s.radius_of(nb.agent);
  nb.clearance = nb.distance - s.safety_distance(i, nb.agent);
  if (const double spread = s.radius_spread(); spread > 0.0) {
    auto consider = [&](std::size_t j, double d) {
      if (j == i) return;
      nb.clearance = std::min(nb.clearance, d - s.safety_distance(i, j));
      nb.collide |= d < s.radius_of(i) + s.radius_of(j);
    };
    if (brute) {
      for (std::size_t j = 0; j < n + m; ++j) consider(j, (x_i - position(x, j)).norm());
    } else {
      grid.for_each_within(x_i.data(), nb.distance + spread, [&](std::size_t j, double d2) { consider(j, std::sqrt(d2)); });
    }
  }
  nb.x = position(x, nb.agent);
  nb.sd = s.safety_distance(i, nb.agent);
  if (r.obstacles) {  // the nearest point of any obstacle (brute force, verify_world.hpp)
    const verify_world::Nearest ob = verify_world::nearest_obstacle(s, x_i.data());
    const double oc = ob.distance - s.obstacle_clearance(i);
    if (oc < r.min_obstacle_clearance) {
      r.min_obstacle_clearance = oc;
      r.closest_obstacle = {t, id, ob.obstacle, ob.distance, false};
    }
    if (oc < nb.distance - nb.sd) {
      nb.index = n + m + ob.obstacle;
      nb.x = Vec<D>(row<D>(ob.point, 0));
      nb.sd = s.obstacle_clearance(i);
    }
    nb.clearance = std::min(nb.clearance, oc);
  }
  return nb;
}

// B_i over one interval [t0, t0 + dt] of an agent not at its goal: an increase (relative,
// beyond 1e-12; beyond Euler's second order 1e-3: a step that meets dB/dt <= 0 at its start may
// still raise B by O(dt^2), measured about 1e-6) and the measured rate
// rho = -(B1 - B0) / dt / (k1 ||g(t0)||^(alpha+1)). `at` names the interval (t0, agent, neighbour).
void measure_barrier(const Params& p, double B0, double B1, double gnorm0, double dt, VerifyFinding at,
                     std::size_t worst, std::vector<double>& rho_all, VerifyReport& r) {
  ++r.intervals;
  if (B1 > B0 * (1.0 + 1e-12)) {
    ++r.increases;
    r.increases_at_switch += at.switched;
    r.increases_beyond_euler += !at.switched && B1 > B0 * (1.0 + 1e-3);
    at.value = (B1 - B0) / B0;
    keep_worst(r.worst_increases, at, worst, [](const VerifyFinding& a, const VerifyFinding& b) { return a.value > b.value; });
  }
  const double rate = p.k1 * std::pow(gnorm0, p.alpha + 1.0);
  if (rate > 0.0 && dt > 0.0) {
    at.value = -(B1 - B0) / dt / rate;
    rho_all.push_back(at.value);
    r.rate_met += at.value >= 0.99;
    keep_worst(r.worst_rate, at, worst, [](const VerifyFinding& a, const VerifyFinding& b) { return a.value < b.value; });
  }
}

// The recorded B of agent i (slot in frame k) against the recomputed one: the largest relative
// mismatch is kept (the same infinity recorded as recomputed, x0 = 0 at the end of a diverged
// run, agrees; NaN counts as the worst).
void compare_barrier(double rec, double B, VerifyFinding at, VerifyReport& r) {
  const double mis = rec == B ? 0.0 : std::abs(rec - B) / std::max(std::abs(B), 1e-300);
  if (!(mis <= r.max_b_mismatch)) {
    r.max_b_mismatch = std::isnan(mis) ? std::numeric_limits<double>::infinity() : mis;
    at.value = rec;
    r.worst_b_mismatch = at;
  }
}

// The median of v (reordered; NaN if empty).
double median(std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// One pass over the frames that computes every check of the report together (distances, B, its
// increases, the rate, the intervals between frames), so each frame is read once. The agents of
// a frame are those the scenario's events leave at its time (AgentTable); across a frame where
// they changed, B's increase and rate are not measured.
template <int D>
void check(const Scenario& s0, const Frames& f, std::size_t worst, VerifyReport& r) {
  const std::size_t frames = f.t.size();
  AgentTable table(s0);
  const Scenario& s = table.s;
  r.obstacles = s.has_obstacles();
  r.min_obstacle_clearance = r.min_clearance = r.min_distance = r.path_min_distance =
      std::numeric_limits<double>::infinity();
  std::vector<std::size_t> nearest, nearest_prev, prev_row;
  std::vector<double> B, B_prev, gnorm_prev, rho_all;
  std::set<std::uint64_t> outside;
  UniformGrid grid;
  std::size_t n = s.N();
  auto position = [&](const double* x, std::size_t j) -> Vec<D> {
    return j < n ? Vec<D>(row<D>(x, j)) : Vec<D>(row<D>(s.static_position.data(), j - n));
  };
  bool prev_finite = true;
  for (std::size_t k = 0; k < frames; ++k) {
    const bool changed = table.advance(f.t[k]) || k == 0 || !prev_finite;
    const std::size_t rows = f.first[k + 1] - f.first[k];
    n = s.N();
    if (rows != n || !std::equal(table.id.begin(), table.id.end(), f.id.begin() + static_cast<long>(f.first[k])))
      throw InputError("trajectory.csv", "t = " + num(f.t[k]),
                       "the frame's agents (" + std::to_string(rows) + ") are not those the scenario and its events "
                       "leave at that time (" + std::to_string(n) + ")");
    const bool brute = n * (n + s.M()) <= 4'000'000;
    nearest.resize(n);
    B.resize(n);
    if (changed) {
      nearest_prev.assign(n, 0);
      B_prev.assign(n, 0.0);
      gnorm_prev.assign(n, 0.0);
    }
    // findings name agents by id, static agents after every id (who() below)
    auto named = [&](std::size_t j) { return j < n ? table.id[j] : r.agents + (j - n); };
    match_rows(f, k, prev_row);
    const bool finite = check_rows<D>(s, f, k, prev_row, named, outside, r);
    const bool measure_interval = k > 0 && prev_finite;
    prev_finite = finite;
    if (!finite) continue;  // no geometry on a non-finite position (check_rows counted it)
    const double* x = &f.x[f.first[k] * D];
    if (!brute) grid.build(D, std::span<const double>(x, n * D), s.static_position);
    bool below = false, collide = false;
    for (std::size_t i = 0; i < n; ++i) {
      const Neighbour<D> nb = neighbour_of<D>(s, x, i, brute, grid, position, f.t[k], table.id[i], r);
      nearest[i] = nb.index;
      collide |= nb.collide;
      below |= nb.clearance < 0.0;
      r.min_clearance = std::min(r.min_clearance, nb.clearance);
      if (nb.distance < r.min_distance) {
        r.min_distance = nb.distance;
        r.closest = {f.t[k], table.id[i], named(nb.agent), nb.distance, false};
      }
      const BarrierTerms<D> b = barrier_terms<D>(row<D>(x, i), row<D>(s.goal.data(), i), nb.x, nb.sd, s.params.eps);
      B[i] = b.B;
      // an agent with route points steers on B towards a target that changes between frames:
      // its B is not checked
      if (table.routed[i]) continue;
      if (r.has_barrier) {
        compare_barrier(f.B[f.first[k] + i], b.B, {f.t[k], table.id[i], named(nb.agent), 0.0, false}, r);
        const bool moving = !changed && (row<D>(&f.x[f.first[k - 1] * D], i) - row<D>(s.goal.data(), i)).norm() >
                                            s.params.goal_tolerance;
        if (moving)
          measure_barrier(s.params, B_prev[i], B[i], gnorm_prev[i], f.t[k] - f.t[k - 1],
                          {f.t[k - 1], table.id[i], named(nearest_prev[i]), 0.0, nearest[i] != nearest_prev[i]},
                          worst, rho_all, r);
      }
      gnorm_prev[i] = b.g.norm();
    }
    r.frames_below_d_c += below;
    r.frames_colliding += collide;
    if (measure_interval)
      check_interval<D>(s, &f.x[f.first[k - 1] * D], x, prev_row, brute, grid, f.t[k - 1], named, r);
    std::swap(nearest, nearest_prev);
    std::swap(B, B_prev);
  }
  r.routed_agents = table.ever_routed;
  r.outside_agents = outside.size();
  r.rate_median = median(rho_all);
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
  return std::all_of(verdicts.begin(), verdicts.end(), [](const VerifyVerdict& v) { return v.kept || !v.promised || !v.judged; });
}

namespace {
// Which promises a controller makes (docs/outputs.md, "ftnav verify", the table of promises):
// the record and the summary are every run's; lbf promises no pair below its safety distance
// at any instant and B non-increasing where not relaxed (docs/controllers.md, lbf, "What is
// promised"); lbf-paper the paper's claims (docs/theory.md: Theorem 1, safety and finite-time
// stability; Lemma 2, B decreasing; section III, every agent in the workspace disk). The
// others promise none of these (orca only for feasible programs, apf and cbf-qp not at all
// under uncertified Euler steps).
bool promises(const std::string& controller, const std::string& promise) {
  if (promise == "record" || promise == "summary") return true;
  if (controller == "lbf-paper") return true;
  if (controller == "lbf") return promise == "safety" || promise == "barrier";
  return false;
}

void verdict(VerifyReport& r, const char* promise, bool kept, const std::string& detail, bool judged = true) {
  r.verdicts.push_back({promise, kept, promises(r.controller, promise), judged, detail});
}

void judge_record(VerifyReport& r) {
  std::ostringstream o;
  o << r.frames << " frames";
  if (r.time_problems > 0)
    o << ", " << r.time_problems << " out of sequence, the first " << r.first_time_problem;
  else if (r.record_every > 0)
    o << " every K = " << r.record_every << " steps" << (r.full_steps ? " (at multiples of K dt)" : " (steps shortened)")
      << ", the last at t_final";
  else
    o << " in sequence, the last at t_final";
  o << "; " << r.bad_numbers << " rows with a non-finite number";
  if (r.bad_numbers > 0) o << ", the first " << r.first_bad_number;
  if (r.has_barrier) o << "; recorded B against recomputed: max relative difference " << num(r.max_b_mismatch);
  verdict(r, "record", r.time_problems == 0 && r.bad_numbers == 0 && (!r.has_barrier || r.max_b_mismatch <= 1e-9),
          o.str());
}

// summary.json's numbers against the frames, a subset of its evaluated states: it must show at
// least what they show (a minimum no larger, violations, collisions, agents outside).
void judge_summary(VerifyReport& r) {
  if (!r.has_summary) return verdict(r, "summary", false, "no summary.json to compare with");
  std::vector<std::string> wrong;
  if (r.min_distance < r.sum_min_distance * (1.0 - 1e-12))
    wrong.push_back("summary understates how close agents came: min_distance " + num(r.sum_min_distance) +
                    " m, the frames " + num(r.min_distance) + " m (t = " + num(r.closest.t) + " s)");
  if (r.frames_below_d_c > 0 && r.sum_safety_violations == 0)
    wrong.push_back("summary understates safety_violations: 0, the frames " + std::to_string(r.frames_below_d_c));
  if (r.frames_colliding > 0 && r.sum_collisions == 0)
    wrong.push_back("summary understates collisions: 0, the frames " + std::to_string(r.frames_colliding));
  if (static_cast<long long>(r.outside_agents) > r.sum_left_workspace)
    wrong.push_back("summary understates left_workspace: " + std::to_string(r.sum_left_workspace) + ", the frames " +
                    std::to_string(r.outside_agents));
  std::string detail = "min_distance " + num(r.sum_min_distance) + " m <= the frames' " + num(r.min_distance) +
                       " m; safety_violations, collisions, left_workspace cover the frames'";
  if (!wrong.empty()) {
    detail.clear();
    for (const std::string& w : wrong) detail += (detail.empty() ? "" : "; ") + w;
  }
  verdict(r, "summary", wrong.empty(), detail);
}

void judge_safety(VerifyReport& r) {
  std::ostringstream o;
  o << "min distance " << num(r.min_distance) << " m in the frames, " << num(r.path_min_distance)
    << " m between recorded frames (straight-line motion" << (r.record_every == 1 ? "" : ", an approximation of the "
    "path unless every step is recorded") << "); " << r.frames_below_d_c << " frames and " << r.intervals_below
    << " intervals below a safety distance, " << r.frames_colliding << " frames and " << r.intervals_colliding
    << " intervals with a collision (below r_i + r_j)";
  if (r.obstacles) o << "; obstacles in the frames only";
  verdict(r, "safety", r.frames_below_d_c == 0 && r.intervals_below == 0, o.str());
}

void judge_barrier(VerifyReport& r) {
  if (!r.has_barrier) return;
  std::ostringstream o;
  const std::size_t plain = r.increases - r.increases_at_switch;
  o << "B increased in " << r.increases << " of " << r.intervals << " agent-intervals, " << r.increases_at_switch
    << " across a nearest-agent switch, " << plain << " without (" << r.increases_beyond_euler
    << " beyond Euler's O(dt^2), 1e-3 relative)";
  bool kept = r.increases == 0, judged = true;
  if (r.controller == "lbf" && r.record_every != 1) {
    // between frames K > 1 steps apart a switch of the nearest agent is not seen
    judged = false;
    o << "; lbf allows them across a switch and where relaxed, which frames K = " << r.record_every
      << " steps apart cannot tell (record every step to decide)";
  } else if (r.controller == "lbf" && r.obstacles) {
    // against an obstacle the barrier neighbour is the nearest point of a part, which moves with
    // the agent: "the same nearest agent" is not seen in the frames (measured: doorway-10,
    // pillars-20, boxes-20 show more such increases than barrier_relaxed)
    judged = false;
    o << "; lbf allows them across a switch and where relaxed; with obstacles the barrier neighbour (a part's "
         "nearest point) moves with the agent, so the frames cannot tell";
  } else if (r.controller == "lbf") {
    // lbf: allowed across a switch, and where relaxed: each increase beyond Euler's error needs
    // at least one relaxed agent-step in its interval
    kept = static_cast<long long>(r.increases_beyond_euler) <= r.sum_barrier_relaxed;
    o << "; lbf allows them across a switch and where B was relaxed (summary barrier_relaxed "
      << r.sum_barrier_relaxed << " agent-steps): " << (kept ? "allowed" : "more than were relaxed, a violation");
  } else if (r.controller == "lbf-paper") {
    o << "; the paper promises B decreasing (Lemma 2): " << (kept ? "none" : "every increase is a violation");
  }
  verdict(r, "barrier", kept, o.str(), judged);
}

void judge(VerifyReport& r) {
  judge_record(r);
  judge_summary(r);
  judge_safety(r);
  judge_barrier(r);
  {
    std::ostringstream o;
    o << r.outside_agents << " agents outside the workspace in " << r.outside_rows << " agent-frames";
    if (r.outside_agents > 0)
      o << ", the farthest " << num(r.worst_outside.value) << " m outside at t = " << num(r.worst_outside.t) << " s, agent "
        << r.worst_outside.agent;
    o << " (summary left_workspace " << r.sum_left_workspace << ")";
    verdict(r, "workspace", r.outside_agents == 0, o.str());
  }
  std::ostringstream o;
  o << "max speed between frames " << num(r.max_frame_speed) << " m/s at t = " << num(r.fastest.t) << " s, agent "
    << r.fastest.agent << " (limit 10 R = " << num(r.speed_limit) << " m/s); " << r.diverging
    << " agent-intervals above it or with a non-finite velocity";
  if (r.sum_diverged) o << "; summary: diverged, " << r.sum_divergence_reason;
  verdict(r, "divergence", r.diverging == 0 && !r.sum_diverged, o.str());
}
}  // namespace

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

namespace {
long long counter(const nlohmann::json& sum, const char* name) {
  return sum.contains(name) && sum[name].is_number_integer() ? sum[name].get<long long>() : 0;
}

// What summary.json reports, to compare with the frames (null numbers: +infinity, "did not
// happen"), and what the time sequence needs (StepFacts).
StepFacts read_summary(const std::string& text, const std::string& source, VerifyReport& r) {
  StepFacts facts;
  const nlohmann::json sum = parse_json(text, source);
  if (!sum.is_object()) throw InputError(source, "", "expected an object");
  auto number = [&](const char* name, double fallback) {
    return sum.contains(name) && sum[name].is_number() ? sum[name].get<double>() : fallback;
  };
  const double inf = std::numeric_limits<double>::infinity();
  if (sum.contains("controller") && sum["controller"].is_string()) r.controller = sum["controller"].get<std::string>();
  r.has_summary = true;
  r.sum_min_distance = number("min_distance", inf);
  r.sum_t_final = number("t_final", 0.0);
  r.sum_safety_violations = counter(sum, "safety_violations");
  r.sum_collisions = counter(sum, "collisions");
  r.sum_left_workspace = counter(sum, "left_workspace");
  r.sum_barrier_relaxed = counter(sum, "barrier_relaxed");
  r.sum_rate_relaxed = counter(sum, "rate_relaxed");
  r.sum_diverged = sum.contains("diverged") && sum["diverged"].is_boolean() && sum["diverged"].get<bool>();
  if (sum.contains("divergence_reason") && sum["divergence_reason"].is_string())
    r.sum_divergence_reason = sum["divergence_reason"].get<std::string>();
  facts.known = true;
  facts.dt_min = number("dt_min", 0.0);
  facts.steps = counter(sum, "steps");
  return facts;
}
}  // namespace

VerifyReport verify_recorded(const std::string& scenario_json, std::istream& trajectory_csv,
                             const std::optional<std::string>& summary_json, std::size_t worst,
                             const RunSources& names) {
  const Scenario s = scenario_from_json(parse_json(scenario_json, names.scenario), names.scenario);
  VerifyReport r;
  r.scenario = s.name;
  r.controller = s.controller;
  const StepFacts facts = summary_json ? read_summary(*summary_json, names.summary, r) : StepFacts{};
  // every id that exists at some time: the scenario's agents and those its events add
  r.agents = s.N() + static_cast<std::size_t>(std::count_if(s.events.begin(), s.events.end(),
                                                            [](const Event& e) { return e.kind == Event::Kind::add; }));
  r.statics = s.M();
  r.d_c = s.params.d_c;
  r.own_radii = !s.default_radii();
  r.k1 = s.params.k1;
  r.alpha = s.params.alpha;
  r.speed_limit = 10.0 * s.R;  // [m/s] ten workspace radii per second
  const Frames f = read_trajectory(trajectory_csv, names.trajectory, s.dimension, r.has_barrier);
  r.frames = f.t.size();
  check_times(f, s.params.dt, facts, r);
  with_dimension(s.dimension, [&](auto d) { check<decltype(d)::value>(s, f, worst, r); });
  judge(r);
  return r;
}

VerifyReport verify_run(const fs::path& dir, std::size_t worst) {
  check_run_directory(dir);
  const RunSources names{(dir / "scenario.json").string(), (dir / "trajectory.csv").string(),
                         (dir / "summary.json").string()};
  std::optional<std::string> summary;
  if (fs::exists(names.summary)) summary = read_file(names.summary);
  std::ifstream trajectory(names.trajectory);
  if (!trajectory)
    throw InputError(names.trajectory, "", "cannot read (the run recorded no trajectory: --record-every 0?)");
  return verify_recorded(read_file(names.scenario), trajectory, summary, worst, names);
}

namespace {
// Whether lbf or lbf-paper allows one increase of B (docs/controllers.md): lbf across a
// nearest-agent switch, and without one only where it relaxed B; the paper none.
std::string allowed(const VerifyReport& r, const VerifyFinding& w) {
  if (r.controller == "lbf")
    return w.switched ? " (allowed)"
                      : r.sum_barrier_relaxed > 0 ? " (allowed only where relaxed: barrier_relaxed " +
                                                        std::to_string(r.sum_barrier_relaxed) + ")"
                                                  : " (a violation: lbf relaxed no B)";
  if (r.controller == "lbf-paper") return " (a violation: the paper promises B decreasing)";
  return "";
}

void format_barrier(std::ostringstream& o, const VerifyReport& r) {
  if (!r.has_barrier) {
    o << "----  barrier: the controller records no B; B checks skipped\n";
    return;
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
    o << "        +" << num(100.0 * w.value) << "% at " << who(r, w) << allowed(r, w) << "\n";
  o << "info  finite-time rate, rho = -(dB/dt) / (k1 ||grad B||^(alpha+1)): met (rho >= 0.99) in " << r.rate_met
    << " of " << r.intervals << " agent-intervals, median rho " << num(r.rate_median)
    << " (a measurement over intervals, not a verdict)\n";
  for (const VerifyFinding& w : r.worst_rate) o << "        rho " << num(w.value) << " at " << who(r, w) << "\n";
}
}  // namespace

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
  o << (r.intervals_below == 0 ? "PASS" : "FAIL") << "  distance between recorded frames, straight-line motion"
    << (r.record_every == 1 ? " (every step recorded: exact for Euler steps)" : " (an approximation of the path)")
    << ": min " << num(r.path_min_distance) << " m";
  if (std::isfinite(r.path_min_distance)) o << " from " << who(r, r.path_closest);
  o << "; " << r.intervals_below << " intervals below a safety distance, " << r.intervals_colliding
    << " with a collision (below r_i + r_j)\n";
  format_barrier(o, r);
  o << "verdict, one line per promise (docs/outputs.md, \"ftnav verify\"):\n";
  std::string broken;
  for (const VerifyVerdict& v : r.verdicts) {
    o << (!v.judged ? "----" : v.kept ? "PASS" : "FAIL") << "  " << v.promise << ": " << v.detail;
    if (!v.promised) o << " (not promised by " << r.controller << ": not in the exit code)";
    o << "\n";
    if (!v.kept && v.promised && v.judged) broken += (broken.empty() ? "" : ", ") + v.promise;
  }
  if (broken.empty()) o << "exit 0: every promise of " << r.controller << " kept\n";
  else o << "exit 3: broken: " << broken << "\n";
  return o.str();
}

}  // namespace ftnav
