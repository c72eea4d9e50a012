// Changes between steps (edit.hpp): every check first, then the model's scenario and the state
// changed together, slot by slot.
#include "ftnav/edit.hpp"

#include <algorithm>
#include <cmath>

#include "ftnav/error.hpp"
#include "agent_arrays.hpp"
#include "json_reader.hpp"
#include "model_edit.hpp"
#include "routing.hpp"
#include "step_stages.hpp"
#include "world_io.hpp"

namespace ftnav {

namespace {

using json_reader::fmt;

struct Checker {
  const Model& model;
  const State& st;
  const std::string& field;
  const Scenario& s() const { return model.scenario(); }
  std::size_t dim() const { return static_cast<std::size_t>(s().dimension); }
  [[noreturn]] void fail(const std::string& what, const std::string& problem) const {
    throw InputError(s().source.empty() ? "scenario" : s().source, field + (what.empty() ? "" : "." + what), problem);
  }

  // `count` points of the scenario's dimension, finite
  void points(std::span<const double> p, const std::string& what, bool one) const {
    if ((one && p.size() != dim()) || p.size() % dim() != 0)
      fail(what, "expected " + std::string(one ? "a point" : "points") + " of " + std::to_string(dim()) +
                     " coordinates, got " + std::to_string(p.size()) + " numbers");
    for (const double v : p)
      if (!std::isfinite(v)) fail(what, "not finite: " + fmt(v));
  }

  // inside the workspace and clear of every obstacle by the obstacle clearance `clearance`
  void placed(const double* p, double clearance, const std::string& what) const {
    if (!s().in_workspace(p)) fail(what, "outside the workspace");
    if (model.obstacles().empty()) return;
    const ObstacleContact c = model.obstacles().nearest(p, clearance);
    if (c.distance < clearance)
      fail(what, (c.distance < 0.0 ? "inside " : fmt(c.distance) + " m from ") +
                     obstacle_name(s(), model.obstacles().part_obstacle(c.part)) +
                     ", closer than its obstacle clearance " + fmt(clearance));
  }

  // farther than the safety distance of an agent of radius `radius` from every point of
  // `others` (kinetic slots, `skip` excepted) and every static agent. O(N + M).
  void separated(const double* p, double radius, const std::vector<double>& others, std::size_t skip,
                 const std::string& what, const char* kind) const {
    const Params& par = s().params;
    auto check = [&](const double* q, double r_j, const std::string& name) {
      double d2 = 0.0;
      for (std::size_t k = 0; k < dim(); ++k) d2 += (p[k] - q[k]) * (p[k] - q[k]);
      const double sd = par.d_c + (radius - par.r) + (r_j - par.r);
      if (d2 <= sd * sd)
        fail(what, fmt(std::sqrt(d2)) + " m from " + name + ", not more than their safety distance " + fmt(sd));
    };
    for (std::size_t j = 0; j < s().N(); ++j)
      if (j != skip) check(&others[j * dim()], s().radius_of(j), std::string(kind) + " of agent " + std::to_string(st.id[j]));
    for (std::size_t m = 0; m < s().M(); ++m)
      check(&s().static_position[m * dim()], s().static_radius[m],
            "static_agents[" + std::to_string(m) + "] (" + s().static_label[m] + ")");
  }

  std::size_t slot(std::uint64_t id, const std::string& what) const {
    const std::size_t i = slot_of(st, id);
    if (i == kNoAgent)
      fail(what, "no agent " + std::to_string(id) +
                     (id < st.next_id ? " (it was removed)" : " (ids so far: 0 to " + std::to_string(st.next_id - 1) + ")"));
    return i;
  }

  // a goal and its waypoints for an agent of obstacle clearance c (slot `skip`, or a new one)
  void goal(std::span<const double> g, std::span<const double> w, double radius, double c, std::size_t skip) const {
    points(g, "goal", true);
    points(w, "waypoints", false);
    placed(g.data(), c, "goal");
    separated(g.data(), radius, s().goal, skip, "goal", "the goal");
    for (std::size_t q = 0; q < w.size() / dim(); ++q) placed(&w[q * dim()], c, "waypoints[" + std::to_string(q) + "]");
  }
};

// The points of slot i in a compressed per-agent list (start: n + 1 offsets, or empty for
// none at all) become `pts`.
void set_points(std::vector<std::uint32_t>& start, std::vector<double>& data, std::size_t n, std::size_t i,
                std::span<const double> pts, std::size_t dim) {
  if (start.empty()) {
    if (pts.empty()) return;
    start.assign(n + 1, 0);
  }
  const std::size_t a = start[i] * dim, b = start[i + 1] * dim;
  data.erase(data.begin() + static_cast<long>(a), data.begin() + static_cast<long>(b));
  data.insert(data.begin() + static_cast<long>(a), pts.begin(), pts.end());
  const auto before = static_cast<std::int64_t>(start[i + 1] - start[i]);
  const auto delta = static_cast<std::int64_t>(pts.size() / dim) - before;
  for (std::size_t k = i + 1; k <= n; ++k) start[k] = static_cast<std::uint32_t>(start[k] + delta);
}

// Slot i of a compressed list removed (its points first).
void erase_points(std::vector<std::uint32_t>& start, std::vector<double>& data, std::size_t n, std::size_t i,
                  std::size_t dim) {
  if (start.empty()) return;
  set_points(start, data, n, i, {}, dim);
  start.erase(start.begin() + static_cast<long>(i) + 1);
}

// What agent i steers through before its goal from `from`: its waypoints, or with routing
// "visibility" the shortest path planned as for a one-agent scenario in the same world.
std::vector<double> route_of(const Checker& c, const double* from, std::span<const double> goal,
                             std::span<const double> waypoints, double radius) {
  const Scenario& s = c.s();
  std::vector<double> way(waypoints.begin(), waypoints.end());
  if (s.routing != "visibility" || c.model.obstacles().empty()) return way;
  Scenario one;
  one.source = s.source;
  one.dimension = s.dimension;
  one.R = s.R;
  one.workspace = s.workspace;
  one.box_min = s.box_min;
  one.box_max = s.box_max;
  one.params = s.params;
  one.obstacles = s.obstacles;
  one.routing = s.routing;
  one.start.assign(from, from + c.dim());
  one.goal.assign(goal.begin(), goal.end());
  if (radius != s.params.r) one.radius = {radius};
  one.waypoints = way;
  if (!way.empty()) one.waypoint_start = {0, static_cast<std::uint32_t>(way.size() / c.dim())};
  try {
    plan_routes(one);
  } catch (const InputError& e) {
    c.fail("goal", e.problem());
  }
  return one.route;
}

template <class T>
void erase_rows(std::vector<T>& v, std::size_t i, std::size_t width) {
  if (v.empty()) return;
  v.erase(v.begin() + static_cast<long>(i * width), v.begin() + static_cast<long>((i + 1) * width));
}

// Every agent's row of State::added_at, goal_set_at and goal_origin, from their defaults (the
// first n agents of s, added at 0 and given their goals at 0 from their starts), before an edit
// writes one; nothing once they are there.
void keep_lives(const Scenario& s, State& st, std::size_t n) {
  if (!st.goal_set_at.empty()) return;
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  st.added_at.assign(n, 0.0);
  st.goal_set_at.assign(n, 0.0);
  st.goal_origin.assign(s.start.begin(), s.start.begin() + static_cast<long>(n * dim));
}

// The state of an agent that was given a goal at t from x: moving, or arrived at once.
void start_goal(const Scenario& s, State& st, std::size_t i) {
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  keep_lives(s, st, s.N());
  st.leg[i] = 0;
  std::copy_n(&s.goal[i * dim], dim, &st.target[i * dim]);  // the goal, or (next) the first route point
  advance_route(s, st, i);
  st.goal_set_at[i] = st.t;
  std::copy_n(&st.x[i * dim], dim, &st.goal_origin[i * dim]);
  if (!st.barrier_prev.empty()) st.barrier_prev[i] = std::numeric_limits<double>::quiet_NaN();
  if (st.arrived[i]) --st.arrived_count;
  st.arrived[i] = 0;
  st.arrival_time[i] = std::numeric_limits<double>::quiet_NaN();
  double e2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) e2 += (st.x[i * dim + k] - s.goal[i * dim + k]) * (st.x[i * dim + k] - s.goal[i * dim + k]);
  if (std::sqrt(e2) <= s.params.goal_tolerance && st.leg[i] == s.route_length(i)) {
    st.arrived[i] = 1;
    st.arrival_time[i] = st.t;
    ++st.arrived_count;
  }
}

// The edited state is evaluated again before the next step; a run that had stopped because
// every agent had arrived goes on.
void mark_stale(State& st) {
  st.stale = true;
  if (st.stop_reason == "all arrived") st.stop_reason.clear();
}

}  // namespace

std::size_t slot_of(const State& st, std::uint64_t id) {
  const auto it = std::lower_bound(st.id.begin(), st.id.end(), id);
  return it != st.id.end() && *it == id ? static_cast<std::size_t>(it - st.id.begin()) : kNoAgent;
}

void set_goal(Model& model, State& st, Workspace&, std::uint64_t id, std::span<const double> goal,
              std::span<const double> waypoints, const std::string& field) {
  const Checker c{model, st, field};
  const std::size_t i = c.slot(id, "agent"), dim = c.dim();
  const Scenario& s = model.scenario();
  c.goal(goal, waypoints, s.radius_of(i), s.obstacle_clearance(i), i);
  std::vector<double> route = route_of(c, &st.x[i * dim], goal, waypoints, s.radius_of(i));
  // checked: now change
  Scenario& e = ModelEdit::scenario(model);
  std::copy(goal.begin(), goal.end(), &e.goal[i * dim]);
  set_points(e.waypoint_start, e.waypoints, e.N(), i, waypoints, dim);
  set_points(e.route_start, e.route, e.N(), i, route, dim);
  start_goal(e, st, i);
  if (st.controller.get()) st.controller.get()->forget_agent(i);
  mark_stale(st);
}

void set_max_speed(Model& model, State& st, Workspace&, std::uint64_t id, double max_speed, const std::string& field) {
  const Checker c{model, st, field};
  const std::size_t i = c.slot(id, "agent");
  if (!(std::isfinite(max_speed) && max_speed >= 0.0))
    c.fail("max_speed", "must be > 0 (or 0: none of its own), got " + fmt(max_speed));
  Scenario& e = ModelEdit::scenario(model);
  if (e.max_speed.empty()) e.max_speed.assign(e.N(), 0.0);
  e.max_speed[i] = max_speed > 0.0 ? max_speed : e.default_max_speed;
  mark_stale(st);
}

// Over 80 lines: the checks, then every per-agent array of the scenario and of the state
// grown by one slot, each in one line, so that none is missed.
std::uint64_t add_agent(Model& model, State& st, Workspace&, const AgentSpec& a, const std::string& field) {
  const Checker c{model, st, field};
  const Scenario& s = model.scenario();
  const Params& p = s.params;
  const std::size_t n = s.N(), dim = c.dim();
  const double radius = a.radius == 0.0 ? p.r : a.radius;
  if (!(std::isfinite(radius) && radius > 0.0)) c.fail("radius", "must be > 0, got " + fmt(a.radius));
  if (!(p.d_c - 2.0 * p.r + 2.0 * radius > 0.0))
    c.fail("radius", "with the margin d_c - 2 r = " + fmt(p.d_c - 2.0 * p.r) + " it leaves no safety distance");
  if (!(std::isfinite(a.max_speed) && a.max_speed >= 0.0)) c.fail("max_speed", "must be > 0, got " + fmt(a.max_speed));
  const double max_speed = a.max_speed > 0.0 ? a.max_speed : s.default_max_speed;
  const double clearance = p.d_c + (radius - p.r) - p.r;
  c.points(a.start, "start", true);
  c.placed(a.start.data(), clearance, "start");
  c.separated(a.start.data(), radius, st.x, kNoAgent, "start", "the position");
  c.goal(a.goal, a.waypoints, radius, clearance, kNoAgent);
  if (n >= std::numeric_limits<std::uint32_t>::max() - s.M() - 1) c.fail("", "too many agents");
  std::vector<double> route = route_of(c, a.start.data(), a.goal, a.waypoints, radius);

  Scenario& e = ModelEdit::scenario(model);
  e.start.insert(e.start.end(), a.start.begin(), a.start.end());
  e.goal.insert(e.goal.end(), a.goal.begin(), a.goal.end());
  if (!e.radius.empty() || radius != p.r) {
    e.radius.resize(n, p.r);
    e.radius.push_back(radius);
  }
  if (!e.max_speed.empty() || max_speed > 0.0) {
    e.max_speed.resize(n, 0.0);
    e.max_speed.push_back(max_speed);
  }
  for (auto* csr : {&e.waypoint_start, &e.route_start})
    if (!csr->empty()) csr->push_back(csr->back());
  set_points(e.waypoint_start, e.waypoints, n + 1, n, a.waypoints, dim);
  set_points(e.route_start, e.route, n + 1, n, route, dim);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  keep_lives(e, st, n);  // the n agents before this one: their defaults, before its row is added
  st.x.insert(st.x.end(), a.start.begin(), a.start.end());
  st.v.resize((n + 1) * dim, 0.0);
  st.velocity.resize((n + 1) * dim, 0.0);
  st.arrived.push_back(0);
  st.target.resize((n + 1) * dim, 0.0);
  st.leg.push_back(0);
  if (!st.nominal.empty()) st.nominal.resize((n + 1) * dim, 0.0);
  for (std::size_t& j : st.neighborhood.nearest)
    if (j >= n) ++j;  // static agents are numbered after the kinetic ones
  st.neighborhood.nearest.push_back(0);
  st.neighborhood.distance.push_back(0.0);
  if (!st.neighborhood.obstacle.empty()) st.neighborhood.obstacle.push_back(ObstacleContact{});
  if (!st.barrier.empty()) {
    st.barrier.push_back(0.0);
    st.barrier_prev.push_back(nan);
  }
  st.arrival_time.push_back(nan);
  st.path_length.push_back(0.0);
  st.left.push_back(0);
  const std::uint64_t id = st.next_id++;
  st.id.push_back(id);
  st.added_at.push_back(st.t);
  st.goal_set_at.push_back(st.t);
  st.goal_origin.insert(st.goal_origin.end(), a.start.begin(), a.start.end());
  st.agents_changed = true;
  start_goal(e, st, n);

  ModelEdit::agents_changed(model);
  if (st.controller.get()) {
    std::vector<std::size_t> old(n + 1, kNoAgent);
    for (std::size_t i = 0; i < n; ++i) old[i] = i;
    st.controller.get()->remap_agents(old);
  }
  mark_stale(st);
  return id;
}

void remove_agent(Model& model, State& st, Workspace&, std::uint64_t id, const std::string& field) {
  const Checker c{model, st, field};
  const std::size_t i = c.slot(id, "agent"), dim = c.dim();
  const Scenario& s = model.scenario();
  const std::size_t n = s.N();
  if (n - 1 + s.M() < 2)
    c.fail("agent", "it would leave fewer than two agents, kinetic and static: the barrier needs a nearest agent");
  AgentOutcome out = outcome_of(s, st, i);
  out.removed_at = st.t;
  st.removed.push_back(std::move(out));

  Scenario& e = ModelEdit::scenario(model);
  erase_rows(e.start, i, dim);
  erase_rows(e.goal, i, dim);
  erase_rows(e.radius, i, 1);
  erase_rows(e.max_speed, i, 1);
  erase_points(e.waypoint_start, e.waypoints, n, i, dim);
  erase_points(e.route_start, e.route, n, i, dim);

  if (st.arrived[i]) --st.arrived_count;
  for_each_agent_array(st, dim, [&](auto& v, std::size_t width) { erase_rows(v, i, width); });
  for (std::size_t& j : st.neighborhood.nearest) j = j == i ? 0 : j > i ? j - 1 : j;  // a search hint only
  st.agents_changed = true;

  ModelEdit::agents_changed(model);
  if (st.controller.get()) {
    std::vector<std::size_t> old(n - 1);
    for (std::size_t k = 0; k + 1 < n; ++k) old[k] = k < i ? k : k + 1;
    st.controller.get()->remap_agents(old);
  }
  mark_stale(st);
}

void apply_event(Model& model, State& st, Workspace& ws, const Event& ev, const std::string& field) {
  switch (ev.kind) {
    case Event::Kind::set_goal:
      return set_goal(model, st, ws, ev.agent, ev.goal, ev.waypoints, field + ".set_goal");
    case Event::Kind::set_max_speed:
      return set_max_speed(model, st, ws, ev.agent, ev.max_speed, field + ".set_max_speed");
    case Event::Kind::add:
      (void)add_agent(model, st, ws, ev.added, field + ".add");
      return;
    case Event::Kind::remove:
      return remove_agent(model, st, ws, ev.agent, field + ".remove");
  }
}

}  // namespace ftnav
