#include "ftnav/simulation.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include <boost/numeric/odeint.hpp>

#include "ftnav/barrier.hpp"
#include "ftnav/step_check.hpp"
#include "ftnav/vec.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {
std::string at_time(std::size_t i, double t) {
  std::ostringstream o;
  o << "agent " << i << " at t = " << t << " s";
  return o.str();
}

// The grid of the agents at x: the static agents' layer is sorted at the first call (they
// never move), the kinetic one at every call.
void index_agents(UniformGrid& grid, bool& built, const Scenario& s, std::span<const double> x) {
  if (built) return grid.update(x);
  grid.build(s.dimension, x, s.static_position);
  built = true;
}
}  // namespace

std::int64_t step_budget(const Params& p) {
  return static_cast<std::int64_t>(std::ceil(p.t_end / p.dt - 1e-9));
}

Simulation::Simulation(Scenario scenario, std::unique_ptr<Controller> controller)
    : scenario_(std::move(scenario)), controller_(std::move(controller)) {
  const std::size_t n = scenario_.N(), dim = static_cast<std::size_t>(scenario_.dimension);
  state_.x = scenario_.start;
  state_.v.assign(n * dim, 0.0);
  state_.arrived.assign(n, 0);
  v_next_.assign(n * dim, 0.0);
  neighborhood_.nearest.assign(n, 0);
  neighborhood_.distance.assign(n, 0.0);
  if (controller_->uses_barrier()) {
    barrier_.assign(n, 0.0);
    barrier_prev_.assign(n, 0.0);
  }
  arrival_time_.assign(n, std::numeric_limits<double>::quiet_NaN());
  path_length_.assign(n, 0.0);
  left_.assign(n, 0);
  max_steps_ = step_budget(scenario_.params);
  certified_ = scenario_.certified.value_or(controller_->certified_by_default());
  // an agent that starts within the goal tolerance has arrived at t = 0
  for (std::size_t i = 0; i < n; ++i) {
    double e2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      const double e = scenario_.start[i * dim + k] - scenario_.goal[i * dim + k];
      e2 += e * e;
    }
    if (std::sqrt(e2) <= scenario_.params.goal_tolerance) {
      state_.arrived[i] = 1;
      arrival_time_[i] = 0.0;
      ++arrived_count_;
    }
  }
  evaluate();
}

Simulation::~Simulation() = default;

std::span<const double> Simulation::barrier() const { return barrier_; }

void Simulation::set_threads(int threads) {
  threads_ = threads > 0 ? threads : hardware_threads();
}

// nearest agent of every kinetic agent, from a grid of all agents; the nearest found before
// (agents move little in a step) bounds the search, the answer is exact whatever it was;
// in the grid's cell order, which keeps the cells searched in cache
void Simulation::find_nearest(const UniformGrid& grid, Neighborhood& out) const {
  parallel_for_in(grid.order(), [&](std::size_t i) {
    const Nearest nb = grid.nearest(i, out.nearest[i]);
    out.nearest[i] = nb.index;
    out.distance[i] = nb.distance;
  });
}

// Stages at the current positions x_k: neighbours, metrics, control, stop checks.
void Simulation::evaluate() {
  const ScopedThreads threads(threads_);
  const std::size_t n = scenario_.N(), dim = static_cast<std::size_t>(scenario_.dimension);

  // stage: neighbours (kinetic agents first, then static, in one grid)
  index_agents(grid_, grid_built_, scenario_, state_.x);
  find_nearest(grid_, neighborhood_);

  // stage: metrics of the state x_k
  update_metrics();

  // stage: control
  controller_->compute({scenario_, state_, neighborhood_, grid_}, v_next_, control_stats_);
  parallel_for(n, [&](std::size_t i) {
    if (state_.arrived[i])
      for (std::size_t k = 0; k < dim; ++k) v_next_[i * dim + k] = 0.0;
  });

  // stop checks
  if (arrived_count_ == n) return stop("all arrived");
  const Tally bad = reduce_blocks(
      n, Tally{},
      [&](std::size_t begin, std::size_t end, Tally& part) {
        for (std::size_t i = begin; i < end && part.first > i; ++i)
          for (std::size_t k = 0; k < dim; ++k)
            if (!std::isfinite(v_next_[i * dim + k])) part.first = i;
      },
      [](Tally& acc, const Tally& part) { acc.first = std::min(acc.first, part.first); }, tally_scratch_);
  if (bad.first < n) {
    divergence_reason_ = "non-finite velocity of " + at_time(bad.first, state_.t);
    return stop("diverged");
  }
  if (state_.steps >= max_steps_ || state_.t >= scenario_.params.t_end - 1e-9 * scenario_.params.dt)
    return stop("t_end");
}

void Simulation::update_metrics() {
  const std::size_t n = scenario_.N(), dim = static_cast<std::size_t>(scenario_.dimension);
  const Params& p = scenario_.params;
  // min distance (value), pairs closer than d_c (count[0]) and in contact (count[1])
  Tally init;
  init.value = std::numeric_limits<double>::infinity();
  const Tally pairs = reduce_blocks(
      n, init,
      [&](std::size_t begin, std::size_t end, Tally& part) {
        for (std::size_t i = begin; i < end; ++i) {
          const double d = neighborhood_.distance[i];
          part.value = std::min(part.value, d);
          if (!(d < p.d_c)) continue;
          // every pair closer than d_c, each kinetic pair once
          grid_.for_each_within(&state_.x[i * dim], p.d_c, [&](std::size_t j, double d2) {
            if (j == i || (j < n && j < i) || !(d2 < p.d_c * p.d_c)) return;
            ++part.count[0];
            const double contact = p.r + (j < n ? p.r : scenario_.static_radius[j - n]);
            if (d2 < contact * contact) ++part.count[1];
          });
        }
      },
      [](Tally& acc, const Tally& part) {
        acc.value = std::min(acc.value, part.value);
        acc.count[0] += part.count[0];
        acc.count[1] += part.count[1];
      },
      tally_scratch_);
  min_distance_now_ = pairs.value;
  safety_.safety_violations += pairs.count[0];
  safety_.collisions += pairs.count[1];
  safety_.min_distance = std::min(safety_.min_distance, min_distance_now_);

  if (barrier_.empty()) return;
  // B_i(x_k); count[0]: agents whose B grew since x_{k-1}
  const Tally grew = with_dimension(scenario_.dimension, [&](auto dd) {
    constexpr int D = decltype(dd)::value;
    return reduce_blocks(
        n, Tally{},
        [&](std::size_t begin, std::size_t end, Tally& part) {
          for (std::size_t i = begin; i < end; ++i) {
            barrier_[i] = barrier_value<D>(row<D>(state_.x.data(), i), row<D>(scenario_.goal.data(), i),
                                           row<D>(agent_position(scenario_, state_, neighborhood_.nearest[i]), 0),
                                           p.d_c, p.eps);
            // barrier_prev_ is NaN for agents that had arrived: they are not steering on B
            if (state_.steps > 0 && barrier_[i] > barrier_prev_[i] + 1e-12 * std::abs(barrier_prev_[i]))
              ++part.count[0];
          }
        },
        [](Tally& acc, const Tally& part) { acc.count[0] += part.count[0]; }, tally_scratch_);
  });
  if (grew.count[0] > 0) ++safety_.barrier_increases;
}

void Simulation::stop(std::string reason) { stop_reason_ = std::move(reason); }

bool Simulation::step() {
  if (stopped()) return false;
  const ScopedThreads threads(threads_);
  const Params& p = scenario_.params;
  // a rejected step is halved, down to this fraction of dt
  constexpr double kMinStepFraction = 0x1.0p-30;
  double h = p.dt;
  for (;;) {
    if (!propose(h)) return false;  // diverged: stopped, state unchanged
    PairViolation bad;
    if (!certified_ || !find_step_violation(scenario_, grid_, state_.x, state_scratch_, bad, step_check_scratch_,
                                                neighborhood_.distance)) break;
    ++rejected_steps_;
    h *= 0.5;
    if (h < p.dt * kMinStepFraction) {
      std::ostringstream o;
      o << "no step down to " << h << " s keeps agents " << bad.i << " and " << bad.j
        << " at least d_c apart at t = " << state_.t << " s (closest " << bad.distance << " m)";
      divergence_reason_ = o.str();
      stop("uncertifiable step");
      return false;
    }
  }
  commit(h);
  evaluate();
  return true;
}

// The positions after a step of h from the current state, into state_scratch_ (nothing is
// committed): explicit Euler x + h v_k, or one Dormand-Prince step; then the goal cap and
// arrival. Returns false (and stops the run) on divergence.
bool Simulation::propose(double h) {
  const std::size_t n = scenario_.N(), dim = static_cast<std::size_t>(scenario_.dimension);
  const Params& p = scenario_.params;
  const double t0 = state_.t;
  // the displacement of agent i over the step: h v_k (Euler), or the Dormand-Prince end point
  // (rk_scratch_) minus x_k
  const bool rk45 = scenario_.integrator == "rk45";
  if (rk45) rk45_end_point(h);
  std::vector<double>& x_new = state_scratch_;
  x_new.resize(n * dim);
  std::vector<double>& arrive_at = arrival_scratch_;
  arrive_at.resize(n);
  const double tol2 = p.goal_tolerance * p.goal_tolerance;
  // one agent's proposed step; false if it diverges
  auto propose_agent = [&](std::size_t i) {
    arrive_at[i] = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t k = 0; k < dim; ++k) x_new[i * dim + k] = state_.x[i * dim + k];
    if (state_.arrived[i]) return true;
    const double* x = &state_.x[i * dim];
    const double* tau = &scenario_.goal[i * dim];
    double disp[3] = {0, 0, 0};
    double euler2 = 0.0, e2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      euler2 += h * v_next_[i * dim + k] * h * v_next_[i * dim + k];
      e2 += (tau[k] - x[k]) * (tau[k] - x[k]);
    }
    // rk45 too takes the Euler step where that step reaches the goal: the law is not
    // Lipschitz there, the continuous solution arrives within the step, and the Runge-Kutta
    // stages would overshoot and cancel (an agent stalled millimetres short at dt = 0.01)
    const bool use_rk = rk45 && euler2 < e2;
    for (std::size_t k = 0; k < dim; ++k)
      disp[k] = use_rk ? rk_scratch_[i * dim + k] - x[k] : h * v_next_[i * dim + k];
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
    double s = 0.0;
    for (std::size_t k = 0; k < dim; ++k) s += (tau[k] - x[k]) * disp[k];
    s = std::clamp(s / L2, 0.0, 1.0);
    double miss2 = 0.0, end_miss2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      miss2 += (x[k] + s * disp[k] - tau[k]) * (x[k] + s * disp[k] - tau[k]);
      end_miss2 += (x[k] + disp[k] - tau[k]) * (x[k] + disp[k] - tau[k]);
    }
    double frac = 1.0;
    if (end_miss2 <= tol2) {
      arrive_at[i] = t0 + h;
    } else if (miss2 <= tol2) {
      frac = s;
      arrive_at[i] = t0 + s * h;
    }
    double r2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      x_new[i * dim + k] = x[k] + frac * disp[k];
      r2 += x_new[i * dim + k] * x_new[i * dim + k];
    }
    return std::isfinite(r2) && r2 <= 100.0 * scenario_.R * scenario_.R;
  };
  // the lowest diverging agent, as a serial loop would report it
  const Tally bad = reduce_blocks(
      n, Tally{},
      [&](std::size_t begin, std::size_t end, Tally& part) {
        for (std::size_t i = begin; i < end; ++i)
          if (!propose_agent(i)) part.first = std::min(part.first, i);
      },
      [](Tally& acc, const Tally& part) { acc.first = std::min(acc.first, part.first); }, tally_scratch_);
  if (bad.first < n) {
    double r2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) r2 += x_new[bad.first * dim + k] * x_new[bad.first * dim + k];
    divergence_reason_ = (std::isfinite(r2) ? "farther than 10 R from the centre: " : "non-finite position: ") +
                         at_time(bad.first, t0 + h);
    stop("diverged");
    return false;
  }
  return true;
}

// commit the proposed step of length h: positions, the velocity actually applied (what
// neighbours sense), arrivals, path lengths, time
void Simulation::commit(double h) {
  const std::size_t n = scenario_.N(), dim = static_cast<std::size_t>(scenario_.dimension);
  const double R2 = scenario_.R * scenario_.R;
  // max speed (value), agents that left the workspace now (count[0]), arrivals (count[1])
  auto commit_agent = [&](std::size_t i, Tally& part) {
    double len2 = 0.0, v2 = 0.0, r2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      const double dx = state_scratch_[i * dim + k] - state_.x[i * dim + k];
      state_.v[i * dim + k] = dx / h;
      len2 += dx * dx;
      v2 += v_next_[i * dim + k] * v_next_[i * dim + k];
      r2 += state_scratch_[i * dim + k] * state_scratch_[i * dim + k];
    }
    if (!state_.arrived[i]) part.value = std::max(part.value, std::sqrt(v2));
    if (r2 > R2 && !left_[i]) {
      left_[i] = 1;
      ++part.count[0];
    }
    path_length_[i] += std::sqrt(len2);
    if (!barrier_.empty()) barrier_prev_[i] = state_.arrived[i] ? std::numeric_limits<double>::quiet_NaN() : barrier_[i];
    if (!std::isnan(arrival_scratch_[i])) {
      state_.arrived[i] = 1;
      arrival_time_[i] = arrival_scratch_[i];
      ++part.count[1];
    }
  };
  const Tally done = reduce_blocks(
      n, Tally{},
      [&](std::size_t begin, std::size_t end, Tally& part) {
        for (std::size_t i = begin; i < end; ++i) commit_agent(i, part);
      },
      [](Tally& acc, const Tally& part) {
        acc.value = std::max(acc.value, part.value);
        acc.count[0] += part.count[0];
        acc.count[1] += part.count[1];
      },
      tally_scratch_);
  safety_.max_speed = std::max(safety_.max_speed, done.value);
  safety_.left_workspace += done.count[0];
  arrived_count_ += static_cast<std::size_t>(done.count[1]);
  std::swap(state_.x, state_scratch_);
  ++state_.steps;
  full_steps_only_ = full_steps_only_ && h == scenario_.params.dt;
  dt_min_ = std::min(dt_min_, h);
  // t = k dt exactly while every step was a full one; a sum once steps were shortened
  state_.t = full_steps_only_ ? static_cast<double>(state_.steps) * scenario_.params.dt : state_.t + h;
}

// One Dormand-Prince 5(4) step of h (Boost.Odeint), the controller evaluated at each stage's
// trial positions (neighbours found anew there; sensed velocities as at the step's start).
void Simulation::rk45_end_point(double h) {
  namespace odeint = boost::numeric::odeint;
  const std::size_t n = scenario_.N(), dim = static_cast<std::size_t>(scenario_.dimension);
  auto system = [&](const std::vector<double>& x, std::vector<double>& dxdt, double t) {
    stage_state_.t = t;
    stage_state_.x = x;
    stage_state_.v = state_.v;
    stage_state_.arrived = state_.arrived;
    index_agents(stage_grid_, stage_grid_built_, scenario_, x);
    stage_neighborhood_.nearest.resize(n);
    stage_neighborhood_.distance.resize(n);
    find_nearest(stage_grid_, stage_neighborhood_);
    dxdt.resize(n * dim);
    ControlStats ignored;  // counters count the evaluations at the start of steps only
    controller_->compute({scenario_, stage_state_, stage_neighborhood_, stage_grid_, true}, dxdt, ignored);
    for (std::size_t i = 0; i < n; ++i)
      if (state_.arrived[i])
        for (std::size_t k = 0; k < dim; ++k) dxdt[i * dim + k] = 0.0;
  };
  odeint::runge_kutta_dopri5<std::vector<double>> stepper;
  std::vector<double>& x_out = rk_scratch_;
  x_out.resize(n * dim);
  stepper.do_step(system, state_.x, state_.t, x_out, h);
}

void Simulation::run(Recorder* recorder, std::int64_t record_every,
                     const std::function<void(const Simulation&)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  std::int64_t last_recorded = -1;
  auto maybe_record = [&](bool force) {
    if (!recorder || record_every <= 0 || last_recorded == state_.steps) return;
    if (force || state_.steps % record_every == 0) {
      recorder->record(frame());
      last_recorded = state_.steps;
    }
  };
  maybe_record(false);
  while (step()) {
    maybe_record(false);
    if (progress) progress(*this);
    if (interrupt_flag_ && interrupt_flag_->load(std::memory_order_relaxed)) stop("interrupted");
    wall_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  maybe_record(true);
  wall_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::size_t Simulation::memory_bytes() const {
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  const Scenario& s = scenario_;
  std::size_t total = b(s.start) + b(s.goal) + b(s.static_position) + b(s.static_radius);
  total += b(state_.x) + b(state_.v) + b(state_.arrived);
  total += b(neighborhood_.nearest) + b(neighborhood_.distance);
  total += b(v_next_) + b(barrier_) + b(barrier_prev_) + b(arrival_time_) + b(path_length_) + b(left_);
  total += b(state_scratch_) + b(arrival_scratch_) + b(rk_scratch_);
  total += b(stage_state_.x) + b(stage_state_.v) + b(stage_state_.arrived);
  total += b(stage_neighborhood_.nearest) + b(stage_neighborhood_.distance);
  total += b(tally_scratch_) + b(step_check_scratch_.length) + b(step_check_scratch_.longest_partials) +
           b(step_check_scratch_.first_partials);
  total += grid_.memory_bytes() + stage_grid_.memory_bytes();
  return total;
}

Frame Simulation::frame() const {
  return Frame{scenario_, state_.t, state_.steps, state_.x, v_next_, barrier_, min_distance_now_};
}

Summary Simulation::summary() const {
  Summary s;
  s.scenario = scenario_.name;
  s.controller = std::string(controller_->name());
  s.dimension = scenario_.dimension;
  s.agents = scenario_.N();
  s.static_agents = scenario_.M();
  s.steps = state_.steps;
  s.dt = scenario_.params.dt;
  s.t_final = state_.t;
  s.arrived = arrived_count_;
  s.all_arrived = arrived_count_ == scenario_.N();
  if (s.all_arrived) {
    s.makespan = 0.0;
    for (double t : arrival_time_) s.makespan = std::max(s.makespan, t);
  }
  s.d_c = scenario_.params.d_c;
  s.safety = safety_;
  s.singular_events = control_stats_.singular_events;
  s.infeasible_events = control_stats_.infeasible_events;
  s.control = control_stats_;
  s.certified = certified_;
  s.integrator = scenario_.integrator;
  s.rejected_steps = rejected_steps_;
  s.dt_min = state_.steps > 0 ? dt_min_ : scenario_.params.dt;
  s.stop_reason = stop_reason_.value_or("running");
  s.diverged = s.stop_reason == "diverged";
  s.interrupted = s.stop_reason == "interrupted";
  if (s.stop_reason == "uncertifiable step") s.uncertifiable_reason = divergence_reason_;
  s.divergence_reason = s.diverged ? divergence_reason_ : "";
  s.wall_seconds = wall_seconds_;
  s.agent_steps_per_second =
      wall_seconds_ > 0.0 ? static_cast<double>(s.agents) * static_cast<double>(s.steps) / wall_seconds_ : 0.0;
  const std::size_t dim = static_cast<std::size_t>(scenario_.dimension);
  for (std::size_t i = 0; i < scenario_.N(); ++i) {
    double e2 = 0.0;
    for (std::size_t k = 0; k < dim; ++k) {
      const double e = state_.x[i * dim + k] - scenario_.goal[i * dim + k];
      e2 += e * e;
    }
    s.per_agent.push_back({arrival_time_[i], path_length_[i], std::sqrt(e2)});
  }
  return s;
}

}  // namespace ftnav
