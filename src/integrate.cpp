// The step's proposal (Euler or one Dormand-Prince step, the goal cap, arrival within the
// step, divergence) and its commit; step.hpp tells where they stand in a step.
#include <boost/numeric/odeint.hpp>
#include <cmath>

#include "parallel.hpp"
#include "step_stages.hpp"

namespace ftnav {

namespace {

// One Dormand-Prince 5(4) step of h (Boost.Odeint) into ws.rk_end, the controller evaluated at
// each stage's trial positions (neighbours found anew there; sensed velocities as at the
// step's start).
void rk45_end_point(const Model& model, const State& st, Workspace::Impl& ws, double h) {
  namespace odeint = boost::numeric::odeint;
  const Scenario& s = model.scenario();
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  State& stage = ws.stage;
  auto system = [&](const std::vector<double>& x, std::vector<double>& dxdt, double t) {
    stage.t = t;
    stage.x = x;
    stage.v = st.v;
    stage.arrived = st.arrived;
    stage.target = st.target;
    stage.leg = st.leg;
    stage.id = st.id;  // ties and orientations follow the agents' ids
    index_agents(ws.stage_grid, ws.stage_grid_built, s, x, st.id);
    stage.neighborhood.nearest.resize(n);
    stage.neighborhood.distance.resize(n);
    stage.neighborhood.obstacle.resize(st.neighborhood.obstacle.size());
    find_nearest(ws.stage_grid, stage.neighborhood);
    find_nearest_obstacles(s, model.obstacles(), x, stage.neighborhood);
    dxdt.resize(n * dim);
    ControlStats ignored;  // counters count the evaluations at the start of steps only
    model.controller().compute({s, stage, stage.neighborhood, ws.stage_grid, true, model.obstacles(), st.nominal},
                               st.controller.get(), dxdt, ignored);
    for (std::size_t i = 0; i < n; ++i)
      if (st.arrived[i])
        for (std::size_t k = 0; k < dim; ++k) dxdt[i * dim + k] = 0.0;
  };
  odeint::runge_kutta_dopri5<std::vector<double>> stepper;
  ws.rk_end.resize(n * dim);
  stepper.do_step(system, st.x, st.t, ws.rk_end, h);
}

// agent i's proposed step of h into ws.x_new[i], ws.arrive_at[i]; false if it diverges
bool propose_agent(const Scenario& s, const State& st, Workspace::Impl& ws, double h, bool rk45, std::size_t i) {
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  const double tol2 = s.params.goal_tolerance * s.params.goal_tolerance;
  const double t0 = st.t;
  ws.arrive_at[i] = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < dim; ++k) ws.x_new[i * dim + k] = st.x[i * dim + k];
  if (st.arrived[i]) return true;
  const double* x = &st.x[i * dim];
  const double* tau = &st.target[i * dim];  // the goal, or the next route point
  const bool last_leg = st.leg[i] == s.route_length(i);
  const double* v = &st.velocity[i * dim];
  double disp[3] = {0, 0, 0};
  double euler2 = 0.0, e2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) {
    euler2 += h * v[k] * h * v[k];
    e2 += (tau[k] - x[k]) * (tau[k] - x[k]);
  }
  // rk45 too takes the Euler step where that step reaches the goal: the law is not
  // Lipschitz there, the continuous solution arrives within the step, and the Runge-Kutta
  // stages would overshoot and cancel (an agent stalled millimetres short at dt = 0.01)
  const bool use_rk = rk45 && euler2 < e2;
  for (std::size_t k = 0; k < dim; ++k) disp[k] = use_rk ? ws.rk_end[i * dim + k] - x[k] : h * v[k];
  double L2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) L2 += disp[k] * disp[k];
  if (L2 == 0.0) return true;
  // never carry an agent past its goal: the step is at most the remaining distance
  if (L2 > e2) {
    const double scale = std::sqrt(e2 / L2);
    for (std::size_t k = 0; k < dim; ++k) disp[k] *= scale;
    L2 = e2;
  }
  // it arrives where the step comes within goal_tolerance of the goal (closest approach)
  double a = 0.0;
  for (std::size_t k = 0; k < dim; ++k) a += (tau[k] - x[k]) * disp[k];
  a = std::clamp(a / L2, 0.0, 1.0);
  double miss2 = 0.0, end_miss2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) {
    miss2 += (x[k] + a * disp[k] - tau[k]) * (x[k] + a * disp[k] - tau[k]);
    end_miss2 += (x[k] + disp[k] - tau[k]) * (x[k] + disp[k] - tau[k]);
  }
  double frac = 1.0;
  if (!last_leg) {
    // a route point is passed, not arrived at (advance_route takes the next)
  } else if (end_miss2 <= tol2) {
    ws.arrive_at[i] = t0 + h;
  } else if (miss2 <= tol2) {
    frac = a;
    ws.arrive_at[i] = t0 + a * h;
  }
  double r2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) {
    ws.x_new[i * dim + k] = x[k] + frac * disp[k];
    r2 += ws.x_new[i * dim + k] * ws.x_new[i * dim + k];
  }
  return std::isfinite(r2) && (s.workspace == WorkspaceShape::none || r2 <= 100.0 * s.R * s.R);
}

}  // namespace

void advance_route(const Scenario& s, State& st, std::size_t i) {
  const std::size_t dim = static_cast<std::size_t>(s.dimension), len = s.route_length(i);
  if (len == 0) return;
  const double tol2 = s.params.waypoint_tolerance * s.params.waypoint_tolerance;
  std::uint32_t& leg = st.leg[i];
  while (leg < len) {
    const double* p = s.route_point(i, leg);
    double d2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) d2 += (st.x[i * dim + k] - p[k]) * (st.x[i * dim + k] - p[k]);
    if (d2 > tol2) break;
    ++leg;
  }
  const double* to = leg < len ? s.route_point(i, leg) : &s.goal[i * dim];
  for (std::size_t k = 0; k < dim; ++k) st.target[i * dim + k] = to[k];
}

bool propose(const Model& model, State& st, Workspace::Impl& ws, double h) {
  const Scenario& s = model.scenario();
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  // the displacement of agent i over the step: h v_k (Euler), or the Dormand-Prince end point
  // minus x_k
  const bool rk45 = s.integrator == "rk45";
  if (rk45) rk45_end_point(model, st, ws, h);
  ws.x_new.resize(n * dim);
  ws.arrive_at.resize(n);
  // the diverging agent of the lowest id
  const FirstTally bad = reduce_blocks(
      n, FirstTally{},
      [&](std::size_t begin, std::size_t end, FirstTally& part) {
        for (std::size_t i = begin; i < end; ++i)
          if (!propose_agent(s, st, ws, h, rk45, i) && !ws.is_ghost(i)) part.offer(i, st.id);
      },
      [&](FirstTally& acc, const FirstTally& part) {
        if (part.first < n) acc.offer(part.first, st.id);
      },
      ws.first_partials);
  if (bad.first < n) {
    ws.diverged = bad.first;
    double r2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) r2 += ws.x_new[bad.first * dim + k] * ws.x_new[bad.first * dim + k];
    st.stop_detail = (std::isfinite(r2) ? "farther than 10 R from the centre: " : "non-finite position: ") +
                     at_time(st.id[bad.first], st.t + h);
    stop(st, "diverged");
    return false;
  }
  return true;
}

// positions, the velocity actually applied (what neighbours sense), arrivals, path lengths, t
void commit(const Model& model, State& st, Workspace::Impl& ws, double h) {
  const Scenario& s = model.scenario();
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  const double R2 = s.R * s.R;
  auto commit_agent = [&](std::size_t i, CommitTally& part) {
    double len2 = 0.0, v2 = 0.0, r2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      const double dx = ws.x_new[i * dim + k] - st.x[i * dim + k];
      st.v[i * dim + k] = dx / h;
      len2 += dx * dx;
      v2 += st.velocity[i * dim + k] * st.velocity[i * dim + k];
      r2 += ws.x_new[i * dim + k] * ws.x_new[i * dim + k];
    }
    if (!st.arrived[i]) part.max_speed = std::max(part.max_speed, std::sqrt(v2));
    const bool outside = s.workspace == WorkspaceShape::disk ? r2 > R2 : !s.in_workspace(&ws.x_new[i * dim]);
    if (outside && !st.left[i]) {
      st.left[i] = 1;
      part.left += !ws.is_ghost(i);  // a ghost's own process counts it
    }
    st.path_length[i] += std::sqrt(len2);
    if (!st.barrier.empty())
      st.barrier_prev[i] = st.arrived[i] ? std::numeric_limits<double>::quiet_NaN() : st.barrier[i];
    if (!std::isnan(ws.arrive_at[i])) {
      st.arrived[i] = 1;
      st.arrival_time[i] = ws.arrive_at[i];
      ++part.arrived;
    }
  };
  const CommitTally done = reduce_blocks(
      n, CommitTally{},
      [&](std::size_t begin, std::size_t end, CommitTally& part) {
        for (std::size_t i = begin; i < end; ++i) commit_agent(i, part);
      },
      [](CommitTally& acc, const CommitTally& part) {
        acc.max_speed = std::max(acc.max_speed, part.max_speed);
        acc.left += part.left;
        acc.arrived += part.arrived;
      },
      ws.commit_partials);
  ws.within_step = !model.certified();
  st.max_speed = std::max(st.max_speed, done.max_speed);
  st.counters.left_workspace += done.left;
  st.arrived_count += static_cast<std::size_t>(done.arrived);
  std::swap(st.x, ws.x_new);
  if (!s.route_start.empty()) parallel_for(n, [&](std::size_t i) { advance_route(s, st, i); });
  ++st.steps;
  st.full_steps_only = st.full_steps_only && h == s.params.dt;
  st.dt_min = std::min(st.dt_min, h);
  // t = k dt exactly while every step was a full one; a sum once steps were shortened
  st.t = st.full_steps_only ? static_cast<double>(st.steps) * s.params.dt : st.t + h;
}

}  // namespace ftnav
