// The step's stages at a state (neighbours, metrics, control, stop) and the step loop with
// its certification; step.hpp tells the order, src/integrate.cpp proposes and commits.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "ftnav/barrier.hpp"
#include "ftnav/vec.hpp"
#include "agent_key.hpp"
#include "parallel.hpp"
#include "step_stages.hpp"
#include "world_io.hpp"

namespace ftnav {

namespace {

// the obstacles' part of the metrics: each agent closer to an obstacle than its obstacle
// clearance is one safety violation, closer than its radius one collision (the nearest part
// decides: an agent is counted once however many parts are near)
void obstacle_metrics(const Scenario& s, State& st, Workspace::Impl& ws) {
  const PairTally t = reduce_blocks(
      s.N(), PairTally{},
      [&](std::size_t begin, std::size_t end, PairTally& part) {
        for (std::size_t i = begin; i < end; ++i) {
          if (ws.is_ghost(i)) continue;  // its own process counts it
          const double d = st.neighborhood.obstacle[i].distance, clearance = s.obstacle_clearance(i);
          part.min_clearance = std::min(part.min_clearance, d - clearance);
          if (d < clearance) ++part.below_safety;
          if (d < s.radius_of(i)) ++part.in_contact;
        }
      },
      [](PairTally& acc, const PairTally& part) {
        acc.min_clearance = std::min(acc.min_clearance, part.min_clearance);
        acc.below_safety += part.below_safety;
        acc.in_contact += part.in_contact;
      },
      ws.pair_partials);
  st.counters.safety_violations += t.below_safety;
  st.counters.collisions += t.in_contact;
  st.min_clearance = std::min(st.min_clearance, t.min_clearance);
}

// A pair clear of its safety distance sd at both ends of a step that came closer during it
// (straight-line motion from x_k, ws.x_new, to x_{k+1}, st.x; a static agent stays): one more
// pair below its safety distance, and in contact below r_i + r_j. Closed form: with
// p = x_i - x_j at x_k and q its change over the step, min over s in [0, 1] of ||p + s q||^2 is
// at s* = clamp(-p.q / q.q, 0, 1). A pair already too close at x_k was counted there.
// A pair held at its safety distance (ORCA's, say) dips below it between two states by the
// chord of its motion, L^2 / (8 d) (1e-7 m at 2 m/s and dt = 1e-3): below the safety distance
// within a step counts only deeper than kWithinStepMargin sd, the margin lbf keeps its rows at.
constexpr double kWithinStepMargin = 1e-6;
void count_within_step(const Scenario& s, const State& st, const Workspace::Impl& ws, std::size_t i, std::size_t j,
                       double sd, double contact, PairTally& part) {
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  double p[3], q[3], pp = 0.0, pq = 0.0, qq = 0.0;
  for (std::size_t k = 0; k < dim; ++k) {
    const double xj0 = j < n ? ws.x_new[j * dim + k] : s.static_position[(j - n) * dim + k];
    const double xj1 = j < n ? st.x[j * dim + k] : xj0;
    p[k] = ws.x_new[i * dim + k] - xj0;
    q[k] = (st.x[i * dim + k] - ws.x_new[i * dim + k]) - (xj1 - xj0);
    pp += p[k] * p[k];
    pq += p[k] * q[k];
    qq += q[k] * q[k];
  }
  if (!(pp >= sd * sd) || !(qq > 0.0)) return;
  const double t = std::clamp(-pq / qq, 0.0, 1.0);
  double m2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) m2 += (p[k] + t * q[k]) * (p[k] + t * q[k]);
  const double floor = sd * (1.0 - kWithinStepMargin);
  if (m2 < floor * floor) ++part.below_safety;
  if (m2 < contact * contact) ++part.in_contact;
}

// After a step that was not certified (ws.within_step): every agent's step length
// L_i = ||x_{k+1} - x_k|| [m] into ws.step_length, and the "fast" ones, L_i > tau, ascending,
// into ws.fast. tau is at least half the largest safety distance (kFastShare) and at least the
// step length of all but the kFastBrute longest, so that at most kFastBrute agents are fast
// (their pairs with each other are taken one by one). Returns tau [m].
constexpr double kFastShare = 0.5;
constexpr std::size_t kFastBrute = 1024;
double step_lengths(const Scenario& s, const State& st, Workspace::Impl& ws, double floor) {
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  ws.step_length.resize(n);
  parallel_for(n, [&](std::size_t i) {
    double l2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k)
      l2 += (st.x[i * dim + k] - ws.x_new[i * dim + k]) * (st.x[i * dim + k] - ws.x_new[i * dim + k]);
    ws.step_length[i] = std::sqrt(l2);
  });
  double tau = floor;
  if (n > kFastBrute) {
    ws.length_order.assign(ws.step_length.begin(), ws.step_length.end());
    const auto kth = ws.length_order.begin() + static_cast<std::ptrdiff_t>(n - kFastBrute - 1);
    std::nth_element(ws.length_order.begin(), kth, ws.length_order.end());
    tau = std::max(tau, *kth);
  }
  ws.fast.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (ws.step_length[i] > tau) ws.fast.push_back(i);
  return tau;
}

// Whether agent i counts its pair with j within the step: the one that moved farther (ties: the
// lower id); a static agent never moves, so i counts it.
bool owns(const State& st, const Workspace::Impl& ws, std::size_t n, std::size_t i, std::size_t j) {
  if (j >= n) return true;
  const double L_i = ws.step_length[i], L_j = ws.step_length[j];
  return L_i > L_j || (L_i == L_j && st.id[i] < st.id[j]);
}

// The pairs of a fast agent i (L_i > tau) within the step, without searching a disk of its
// step's size. A pair that came within its safety distance sd at some s in [0, 1] has
// x_j(k+1) within sd + L_j of x_i(s), a point of i's segment. With j slow (L_j <= tau, or
// static) that is within r = reach + tau of the segment: samples of the segment every h <= r
// cover it with radius sqrt(r^2 + h^2 / 4). Fast agents j (at most kFastBrute) are taken pair
// by pair. Calls f(j) once for every candidate j; the caller tests the pair exactly.
// a grid query of the segment search costs about this many agents' exact tests
constexpr double kSampleCost = 32.0;

template <class F>
void fast_candidates(const Scenario& s, const State& st, const Workspace::Impl& ws, std::size_t i, double reach, double tau,
                     F&& f) {
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  const double L = ws.step_length[i], r = reach + tau;
  auto slow = [&](std::size_t j) { return j != i && (j >= n || ws.step_length[j] <= tau); };
  // samples of the segment, each a grid query; a segment longer than the whole swarm's worth
  // of them (an agent that diverges: kilometres per step, or 1e300 m) takes every agent instead
  const double samples = std::ceil(L / r);
  const std::size_t all = n + s.M();
  if (!(samples * kSampleCost < static_cast<double>(all))) {
    for (std::size_t j = 0; j < all; ++j)
      if (slow(j)) f(j);
  } else {
    thread_local std::vector<std::size_t> found;
    found.clear();
    const auto K = static_cast<std::size_t>(samples);
    const double h = L / static_cast<double>(K), radius = std::sqrt(r * r + 0.25 * h * h);
    double p[3];
    for (std::size_t k = 0; k <= K; ++k) {
      const double a = static_cast<double>(k) / static_cast<double>(K);
      for (std::size_t c = 0; c < dim; ++c) p[c] = ws.x_new[i * dim + c] + a * (st.x[i * dim + c] - ws.x_new[i * dim + c]);
      ws.grid.for_each_within(p, radius, [&](std::size_t j, double) {
        if (slow(j)) found.push_back(j);
      });
    }
    std::sort(found.begin(), found.end());
    found.erase(std::unique(found.begin(), found.end()), found.end());
    for (const std::size_t j : found) f(j);
  }
  for (const std::size_t j : ws.fast)
    if (j != i) f(j);
}

// B_i(x_k), and whether some agent's B grew since x_{k-1} (counters.barrier_increases)
void update_barriers(const Model& model, State& st, Workspace::Impl& ws) {
  if (st.barrier.empty()) return;
  const Scenario& s = model.scenario();
  const std::size_t n = s.N();
  const Params& p = s.params;
  const std::int64_t grew = with_dimension(s.dimension, [&](auto dd) {
    constexpr int D = decltype(dd)::value;
    return reduce_blocks(
        n, std::int64_t{0},
        [&](std::size_t begin, std::size_t end, std::int64_t& part) {
          for (std::size_t i = begin; i < end; ++i) {
            if (ws.is_ghost(i)) continue;  // its own process evaluates B_i
            const BarrierNeighbor nb = barrier_neighbor(s, st, st.neighborhood, i);
            st.barrier[i] = barrier_value<D>(row<D>(st.x.data(), i), row<D>(st.target.data(), i),
                                             row<D>(nb.position, 0), nb.safety_distance, p.eps);
            // barrier_prev is NaN for agents that had arrived: they are not steering on B
            if (st.steps > 0 && st.barrier[i] > st.barrier_prev[i] + 1e-12 * std::abs(st.barrier_prev[i])) ++part;
          }
        },
        [](std::int64_t& acc, const std::int64_t& part) { acc += part; }, ws.count_partials);
  });
  ws.barrier_grew = grew > 0;
  if (grew > 0) ++st.counters.barrier_increases;
}

// the metrics of the state x_k: distances (min, clearance, pairs below their safety distance,
// in contact) and B_i(x_k)
void update_metrics(const Model& model, State& st, Workspace::Impl& ws) {
  const Scenario& s = model.scenario();
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  const Params& p = s.params;
  const double excess = model.largest_excess(), spread = model.radius_spread();
  // [m] a step longer than this is "fast" (step_lengths)
  const double tau = ws.within_step ? step_lengths(s, st, ws, kFastShare * (p.d_c + excess)) : 0.0;
  const PairTally pairs = reduce_blocks(
      n, PairTally{},
      [&](std::size_t begin, std::size_t end, PairTally& part) {
        for (std::size_t i = begin; i < end; ++i) {
          // a ghost's pairs are counted by its own process, and so is each pair once
          if (ws.is_ghost(i)) continue;
          const double d = st.neighborhood.distance[i];
          const std::size_t nearest = st.neighborhood.nearest[i];
          part.min_distance = std::min(part.min_distance, d);
          if (nearest < n + s.M()) part.min_clearance = std::min(part.min_clearance, d - s.safety_distance(i, nearest));
          // agents of unequal radii: a pair of less clearance than the nearest is within
          // d + spread (d_ij - r_j < d - r_nearest needs d_ij < d + r_j - r_nearest)
          if (spread > 0.0 && std::isfinite(d))
            ws.grid.for_each_within(&st.x[i * dim], d + spread, [&](std::size_t j, double d2) {
              if (j != i) part.min_clearance = std::min(part.min_clearance, std::sqrt(d2) - s.safety_distance(i, j));
            });
          const double reach = p.d_c + (s.radius_of(i) - p.r) + excess;  // the largest safety distance of i
          // the pair (i, j) at x_{k+1} and, after a step that was not certified, within it
          auto pair = [&](std::size_t j, double d2) {
            const double sd = s.safety_distance(i, j), contact = s.radius_of(i) + s.radius_of(j);
            if (d2 < sd * sd) {  // too close at x_{k+1}: each kinetic pair once, from the lower id
              if (j < n && st.id[j] < st.id[i]) return;
              ++part.below_safety;
              if (d2 < contact * contact) ++part.in_contact;
              return;
            }
            if (ws.within_step && owns(st, ws, n, i, j)) count_within_step(s, st, ws, i, j, sd, contact, part);
          };
          // a pair that came within its safety distance during the step is within it + L_i + L_j
          // at its end, so within reach + 2 L_i of the one that moved farther, which counts it
          const double L_i = ws.within_step ? ws.step_length[i] : 0.0;
          if (!(d < reach + 2.0 * L_i)) continue;
          if (L_i > tau) {
            // a fast agent: the candidates along its segment (fast_candidates); the pairs too
            // close at x_{k+1} among them, as every agent's are within reach of it
            fast_candidates(s, st, ws, i, reach, tau, [&](std::size_t j) {
              const double* xj = j < n ? &st.x[j * dim] : &s.static_position[(j - n) * dim];
              double d2 = 0.0;
              for (std::size_t k = 0; k < dim; ++k) d2 += (st.x[i * dim + k] - xj[k]) * (st.x[i * dim + k] - xj[k]);
              pair(j, d2);
            });
            continue;
          }
          ws.grid.for_each_within(&st.x[i * dim], reach + 2.0 * L_i, [&](std::size_t j, double d2) {
            if (j != i) pair(j, d2);
          });
        }
      },
      [](PairTally& acc, const PairTally& part) {
        acc.min_distance = std::min(acc.min_distance, part.min_distance);
        acc.min_clearance = std::min(acc.min_clearance, part.min_clearance);
        acc.below_safety += part.below_safety;
        acc.in_contact += part.in_contact;
      },
      ws.pair_partials);
  if (!st.neighborhood.obstacle.empty()) obstacle_metrics(s, st, ws);
  st.min_distance_now = pairs.min_distance;
  st.counters.safety_violations += pairs.below_safety;
  st.counters.collisions += pairs.in_contact;
  st.min_distance = std::min(st.min_distance, st.min_distance_now);
  st.min_clearance = std::min(st.min_clearance, pairs.min_clearance);
  update_barriers(model, st, ws);
}

}  // namespace

std::string at_time(std::uint64_t id, double t) {
  std::ostringstream o;
  o << "agent " << id << " at t = " << t << " s";
  return o.str();
}

void index_agents(UniformGrid& grid, bool& built, const Scenario& s, std::span<const double> x,
                  std::span<const std::uint64_t> id) {
  if (built) {
    grid.update(x);
  } else {
    grid.build(s.dimension, x, s.static_position);
    built = true;
  }
  grid.set_keys(id);
}

void ensure_indexed(const Scenario& s, const State& st, Workspace::Impl& ws) {
  if (ws.indexed == &st && ws.indexed_step == st.steps) return;
  index_agents(ws.grid, ws.grid_built, s, st.x, st.id);
  ws.indexed = &st;
  ws.indexed_step = st.steps;
}

// in the grid's cell order, which keeps the cells searched in cache
void find_nearest(const UniformGrid& grid, Neighborhood& out) {
  parallel_for_in(grid.order(), [&](std::size_t i) {
    const Nearest nb = grid.nearest(i, out.nearest[i]);
    out.nearest[i] = nb.index;
    out.distance[i] = nb.distance;
  });
}

void find_nearest_obstacles(const Scenario& s, const ObstacleMap& map, std::span<const double> x, Neighborhood& out) {
  if (out.obstacle.empty()) return;
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  parallel_for(s.N(), [&](std::size_t i) {
    const double radius = std::max(out.distance[i], s.obstacle_clearance(i)) * (1.0 + 1e-9);
    out.obstacle[i] = map.nearest(&x[i * dim], radius);
  });
}

void sense(const Model& model, State& st, Workspace::Impl& ws) {
  const Scenario& s = model.scenario();
  // stage: neighbours (kinetic agents first, then static, in one grid)
  index_agents(ws.grid, ws.grid_built, s, st.x, st.id);
  ws.indexed = &st;
  ws.indexed_step = st.steps;
  find_nearest(ws.grid, st.neighborhood);
  find_nearest_obstacles(s, model.obstacles(), st.x, st.neighborhood);

  // stage: metrics of the state x_k (within the step that led to it, once: not again when
  // an edited state is evaluated anew, whose x_new no longer holds the state before)
  update_metrics(model, st, ws);
  ws.within_step = false;
}

void control(const Model& model, State& st, Workspace::Impl& ws) {
  const Scenario& s = model.scenario();
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  st.nominal_stale = false;
  model.controller().compute({s, st, st.neighborhood, ws.grid, false, model.obstacles(), st.nominal, ws.ghost},
                             st.controller.get(), st.velocity, st.control);
  parallel_for(n, [&](std::size_t i) {
    if (st.arrived[i])
      for (std::size_t k = 0; k < dim; ++k) st.velocity[i * dim + k] = 0.0;
  });
}

std::size_t first_non_finite_velocity(const Scenario& s, const State& st, Workspace::Impl& ws) {
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  return reduce_blocks(
             n, FirstTally{},
             [&](std::size_t begin, std::size_t end, FirstTally& part) {
               // ||v_i||^2 finite: no component is NaN or infinite, and the norm does not overflow
               // (finite components of 1e200 m/s would give an infinite step length, which the goal
               // cap turns into no step at all: a run frozen without a word)
               for (std::size_t i = begin; i < end; ++i) {
                 if (ws.is_ghost(i)) continue;
                 double v2 = 0.0;
                 for (std::size_t k = 0; k < dim; ++k) v2 += st.velocity[i * dim + k] * st.velocity[i * dim + k];
                 if (!std::isfinite(v2)) part.offer(i, st.id);
               }
             },
             [&](FirstTally& acc, const FirstTally& part) {
               if (part.first < n) acc.offer(part.first, st.id);
             },
             ws.first_partials)
      .first;
}

std::string non_finite_velocity_detail(const Scenario& s, const State& st, std::size_t i) {
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  bool components_finite = true;
  for (std::size_t k = 0; k < dim; ++k) components_finite &= std::isfinite(st.velocity[i * dim + k]);
  return (components_finite ? "velocity too large to compute (its norm overflows) of " : "non-finite velocity of ") +
         at_time(st.id[i], st.t);
}

bool reached_t_end(const Model& model, const State& st) {
  const Params& p = model.scenario().params;
  return st.steps >= model.max_steps() || st.t >= p.t_end - 1e-9 * p.dt;
}

namespace {

// the stages that decide: control, from the neighbours sense() found, and the stop checks
void decide(const Model& model, State& st, Workspace::Impl& ws) {
  const Scenario& s = model.scenario();
  const std::size_t n = s.N();
  control(model, st, ws);

  // stop checks
  if (st.arrived_count == n) return stop(st, "all arrived");
  if (const std::size_t bad = first_non_finite_velocity(s, st, ws); bad < n) {
    st.stop_detail = non_finite_velocity_detail(s, st, bad);
    return stop(st, "diverged");
  }
  if (reached_t_end(model, st)) return stop(st, "t_end");
}

}  // namespace

void evaluate(const Model& model, State& st, Workspace::Impl& ws) {
  const ScopedThreads threads(ws.threads);
  sense(model, st, ws);
  decide(model, st, ws);
}

void init_unevaluated(const Model& model, State& st) {
  const Scenario& s = model.scenario();
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  st = State{};
  st.x = s.start;
  st.v.assign(n * dim, 0.0);
  st.arrived.assign(n, 0);
  st.velocity.assign(n * dim, 0.0);
  st.neighborhood.nearest.assign(n, 0);
  st.neighborhood.distance.assign(n, 0.0);
  if (!model.obstacles().empty()) st.neighborhood.obstacle.assign(n, ObstacleContact{});
  st.target = s.goal;
  st.leg.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) advance_route(s, st, i);
  if (model.controller().uses_barrier()) {
    st.barrier.assign(n, 0.0);
    st.barrier_prev.assign(n, 0.0);
  }
  st.arrival_time.assign(n, std::numeric_limits<double>::quiet_NaN());
  st.path_length.assign(n, 0.0);
  st.left.assign(n, 0);
  st.id.resize(n);
  for (std::size_t i = 0; i < n; ++i) st.id[i] = i;
  st.next_id = n;
  st.added_at.clear();  // every agent's defaults (state.hpp): added at 0, its goal from its start
  st.goal_set_at.clear();
  st.goal_origin.clear();
  st.controller = model.controller().make_workspace(s);
  // an agent that starts within the goal tolerance has arrived at t = 0
  for (std::size_t i = 0; i < n; ++i) {
    double e2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      const double e = s.start[i * dim + k] - s.goal[i * dim + k];
      e2 += e * e;
    }
    if (std::sqrt(e2) <= s.params.goal_tolerance && st.leg[i] == s.route_length(i)) {
      st.arrived[i] = 1;
      st.arrival_time[i] = 0.0;
      ++st.arrived_count;
    }
  }
}

void init(const Model& model, State& st, Workspace& workspace) {
  init_unevaluated(model, st);
  evaluate(model, st, workspace.impl());
}

void stop(State& state, const std::string& reason) { state.stop_reason = reason; }

void refresh(const Model& model, State& st, Workspace& workspace) {
  if (!st.stale && !st.nominal_stale) return;
  // the state was evaluated before: its distances and the controller's work are counted once
  const RunCounters counters = st.counters;
  const ControlStats control = st.control;
  Workspace::Impl& ws = workspace.impl();
  if (!st.stale && ws.indexed == &st && ws.indexed_step == st.steps) {
    // only the nominal changed, and the grid still indexes this state: the velocity again
    const ScopedThreads threads(ws.threads);
    decide(model, st, ws);
  } else {
    st.stale = st.nominal_stale = false;
    ws.indexed = nullptr;
    evaluate(model, st, ws);
  }
  st.counters = counters;
  st.control = control;
}

std::string uncertifiable_detail(const Model& model, const PairViolation& bad, std::uint64_t id_i, std::uint64_t j,
                                 double h, double t) {
  std::ostringstream o;
  if (bad.obstacle)
    o << "no step down to " << h << " s keeps agent " << id_i << " clear of "
      << obstacle_name(model.scenario(), model.obstacles().part_obstacle(static_cast<std::uint32_t>(j))) << " at t = " << t
      << " s (closest " << bad.distance << " m)";
  else
    o << "no step down to " << h << " s keeps agents " << id_i << " and " << j << " at least d_c apart at t = " << t
      << " s (closest " << bad.distance << " m)";
  return o.str();
}

namespace {

// one step on ws.threads threads (step() below chooses them)
bool take_step(const Model& model, State& st, Workspace& workspace) {
  refresh(model, st, workspace);
  if (st.stopped()) return false;
  Workspace::Impl& ws = workspace.impl();
  const ScopedThreads threads(ws.threads);
  const Scenario& s = model.scenario();
  const Params& p = s.params;
  ensure_indexed(s, st, ws);
  double h = p.dt;
  for (;;) {
    if (!propose(model, st, ws, h)) return false;  // diverged: stopped, state unchanged
    PairViolation bad;
    if (!model.certified() ||
        (!find_step_violation(s, ws.grid, st.x, ws.x_new, bad, ws.step_check, st.neighborhood.distance, st.id) &&
         !find_obstacle_violation(s, model.obstacles(), st.x, ws.x_new, bad, ws.step_check, st.id)))
      break;
    ++st.counters.rejected_steps;
    h *= 0.5;
    if (h < p.dt * kMinStepFraction) {
      st.stop_detail =
          uncertifiable_detail(model, bad, st.id[bad.i], bad.obstacle || bad.j >= s.N() ? bad.j : st.id[bad.j], h, st.t);
      stop(st, "uncertifiable step");
      return false;
    }
  }
  commit(model, st, ws, h);
  evaluate(model, st, ws);
  return true;
}

}  // namespace

bool step(const Model& model, State& st, Workspace& workspace) {
  Workspace::Impl& ws = workspace.impl();
  if (!ws.tuner) return take_step(model, st, workspace);
  ws.threads = ws.tuner->threads();
  bool stepped = false;
  ws.tuner->measure(static_cast<double>(model.scenario().N()), [&] { stepped = take_step(model, st, workspace); });
  return stepped;
}

AgentOutcome outcome_of(const Scenario& sc, const State& st, std::size_t i) {
  const std::size_t dim = static_cast<std::size_t>(sc.dimension);
  double e2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) {
    const double e = st.x[i * dim + k] - sc.goal[i * dim + k];
    e2 += e * e;
  }
  // the distance from where it was given its goal to the goal, through its route points
  const std::size_t legs = sc.route_length(i);
  std::vector<double> route(legs > 0 ? sc.route_point(i, 0) : nullptr,
                            legs > 0 ? sc.route_point(i, 0) + legs * dim : nullptr);
  double e0 = 0.0;
  const double* from = st.goal_origin.empty() ? &sc.start[i * dim] : &st.goal_origin[i * dim];
  for (std::size_t q = 0; q <= legs; ++q) {
    const double* to = q < legs ? sc.route_point(i, q) : &sc.goal[i * dim];
    double l2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) l2 += (from[k] - to[k]) * (from[k] - to[k]);
    e0 += std::sqrt(l2);
    from = to;
  }
  const Params& p = sc.params;
  AgentOutcome a{st.arrival_time[i], st.path_length[i], std::sqrt(e2), sc.radius_of(i),
                 settling_time(e0, p.k1, p.alpha, sc.speed_limit(i, 0.0)), std::move(route)};
  a.id = st.id[i];
  a.added_at = st.added_at.empty() ? 0.0 : st.added_at[i];
  a.goal_set_at = st.goal_set_at.empty() ? 0.0 : st.goal_set_at[i];
  return a;
}

Summary summarize(const Model& model, const State& st) {
  const Scenario& sc = model.scenario();
  Summary s;
  s.scenario = sc.name;
  s.controller = std::string(model.controller().name());
  s.dimension = sc.dimension;
  s.agents = sc.N();
  s.static_agents = sc.M();
  s.steps = st.steps;
  s.dt = sc.params.dt;
  s.t_final = st.t;
  s.arrived = st.arrived_count;
  s.all_arrived = st.arrived_count == sc.N();
  if (s.all_arrived) {
    s.makespan = 0.0;
    for (double t : st.arrival_time) s.makespan = std::max(s.makespan, t);
  }
  s.d_c = sc.params.d_c;
  s.min_distance = st.min_distance;
  s.min_clearance = st.min_clearance;
  s.max_speed = st.max_speed;
  s.counters = st.counters;
  s.control = st.control;
  s.certified = model.certified();
  s.integrator = sc.integrator;
  s.dt_min = st.steps > 0 ? st.dt_min : sc.params.dt;
  s.stop_reason = st.stopped() ? st.stop_reason : "running";
  s.diverged = s.stop_reason == "diverged";
  s.interrupted = s.stop_reason == "interrupted";
  if (s.stop_reason == "uncertifiable step") s.uncertifiable_reason = st.stop_detail;
  if (s.diverged) s.divergence_reason = st.stop_detail;
  s.wall_seconds = st.wall_seconds;
  s.agent_steps_per_second =
      st.wall_seconds > 0.0 ? static_cast<double>(s.agents) * static_cast<double>(s.steps) / st.wall_seconds : 0.0;
  s.per_agent.reserve(sc.N() + st.removed.size());
  for (std::size_t i = 0; i < sc.N(); ++i) s.per_agent.push_back(outcome_of(sc, st, i));
  // by id: the removed ones among them, and slots in any order (src/renumber.hpp)
  s.per_agent.insert(s.per_agent.end(), st.removed.begin(), st.removed.end());
  auto by_id = [](const AgentOutcome& a, const AgentOutcome& b) { return a.id < b.id; };
  if (!std::is_sorted(s.per_agent.begin(), s.per_agent.end(), by_id))
    std::sort(s.per_agent.begin(), s.per_agent.end(), by_id);
  s.agents_changed = st.agents_changed;
  s.arrival_over_bound = arrival_over_bound(s.per_agent);
  return s;
}

}  // namespace ftnav
