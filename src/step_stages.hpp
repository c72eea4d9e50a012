// Private to the library: the step's workspace and its stages (step.hpp tells the order).
// src/step.cpp holds init, evaluate (neighbours, metrics, control, stop) and the step loop;
// src/integrate.cpp the proposal of a step (Euler or Dormand-Prince, goal cap, arrival) and
// its commit.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ftnav/step.hpp"
#include "neighbors.hpp"
#include "step_check.hpp"
#include "thread_tuner.hpp"

namespace ftnav {

// What one block of agents contributes to each of the step's reductions (parallel.hpp
// reduce_blocks), one struct per reduction.
struct FirstTally {                  ///< the agent of the lowest id found (a non-finite value, divergence)
  std::size_t first = std::numeric_limits<std::size_t>::max();
  /// keeps agent i if it comes before the one kept (by id: the same for any numbering of slots)
  void offer(std::size_t i, std::span<const std::uint64_t> id) {
    if (first == std::numeric_limits<std::size_t>::max() || id[i] < id[first]) first = i;
  }
};
struct PairTally {                   ///< the metrics stage's distances
  double min_distance = std::numeric_limits<double>::infinity();   ///< [m]
  double min_clearance = std::numeric_limits<double>::infinity();  ///< distance - safety distance [m]
  std::int64_t below_safety = 0;     ///< pairs closer than their safety distance
  std::int64_t in_contact = 0;       ///< pairs closer than the sum of their radii
};
struct CommitTally {                 ///< the commit stage
  double max_speed = 0.0;            ///< [m/s]
  std::int64_t left = 0;             ///< agents that left the workspace in this step
  std::int64_t arrived = 0;          ///< agents that arrived in this step
};

struct Workspace::Impl {
  int threads = 1;                     ///< OpenMP threads of a step, >= 1
  std::optional<ThreadTuner> tuner;    ///< set_threads(0): chooses `threads` before each step
  UniformGrid grid;                    ///< all agents at the state last evaluated
  bool grid_built = false;             ///< the static agents' layer is sorted (once per run)
  const State* indexed = nullptr;      ///< the state the grid indexes, at
  std::int64_t indexed_step = -1;      ///< this step
  std::vector<double> x_new;           ///< (N x dim) x_{k+1} before it is committed
  std::vector<double> arrive_at;       ///< (N) arrival time within this step, NaN if none
  std::vector<double> rk_end;          ///< (N x dim) the Runge-Kutta step's end point
  State stage;                         ///< trial state of a Runge-Kutta stage
  UniformGrid stage_grid;
  bool stage_grid_built = false;
  std::vector<FirstTally> first_partials;  ///< reduction partials, reused
  std::vector<PairTally> pair_partials;
  std::vector<CommitTally> commit_partials;
  std::vector<std::int64_t> count_partials;
  StepCheckScratch step_check;
  /// After a step that was not certified: x_new holds x_k, the state before it, so that the
  /// metrics count pairs that came too close within the step, not only at its ends (certified
  /// steps keep every pair clear).
  bool within_step = false;
  std::vector<double> step_length;     ///< (N) ||x_{k+1} - x_k|| [m] while within_step
  std::vector<std::size_t> fast;       ///< agents whose step is longer than the metrics' tau, ascending
  std::vector<double> length_order;    ///< scratch: step lengths partly ordered (tau)
  /// (N) 1 for a ghost (src/domain.hpp: an agent another process steps, here to be read as a
  /// neighbour): no velocity, metric or count of its own. Empty in a run of one process.
  std::vector<std::uint8_t> ghost;
  bool is_ghost(std::size_t i) const { return !ghost.empty() && ghost[i]; }
  bool barrier_grew = false;           ///< the last metrics found some B_i grown
  std::size_t diverged = 0;            ///< the slot whose proposed step diverged (propose() false)
};

/// The grid of the agents at x: the static agents' layer is sorted at the first call (they
/// never move), the kinetic one at every call; ties of distance to the lowest id (State::id).
void index_agents(UniformGrid& grid, bool& built, const Scenario& s, std::span<const double> x,
                  std::span<const std::uint64_t> id);

/// The grid indexes `st` (a workspace that served another state, or this one at another step,
/// indexes it anew).
void ensure_indexed(const Scenario& s, const State& st, Workspace::Impl& ws);

/// The nearest agent of every kinetic agent, from a grid of all agents (exact; the nearest
/// found before bounds the search).
void find_nearest(const UniformGrid& grid, Neighborhood& out);

/// The nearest obstacle part of every kinetic agent (Neighborhood::obstacle), after
/// find_nearest; nothing in a world without obstacles.
void find_nearest_obstacles(const Scenario& s, const ObstacleMap& map, std::span<const double> x, Neighborhood& out);

/// Agent i takes the route points it is within waypoint_tolerance of, in order; state.target
/// becomes the next one, or its goal.
void advance_route(const Scenario& s, State& state, std::size_t i);

/// init() without its evaluation: the state at t = 0 with ids 0 .. N-1.
void init_unevaluated(const Model& model, State& state);

/// The stages of evaluate() apart, for a run split across processes (src/domain.cpp), which
/// puts its exchanges between them: sense (neighbours and metrics at state.x), control (the
/// velocity, none for ghosts), and what the stop checks read.
void sense(const Model& model, State& state, Workspace::Impl& ws);
void control(const Model& model, State& state, Workspace::Impl& ws);
/// The slot of the lowest id whose velocity is not finite (ghosts aside), N if none.
std::size_t first_non_finite_velocity(const Scenario& s, const State& state, Workspace::Impl& ws);
/// The stop detail for agent slot i's velocity ("non-finite velocity of agent ID at t = T s").
std::string non_finite_velocity_detail(const Scenario& s, const State& state, std::size_t i);
/// The run's time or step budget is spent at this state.
bool reached_t_end(const Model& model, const State& state);

/// The stages at state.x: neighbours, metrics, control, stop checks.
void evaluate(const Model& model, State& state, Workspace::Impl& ws);

/// The positions after a step of h from state, into ws.x_new and ws.arrive_at (nothing is
/// committed). Returns false (and stops the run) on divergence.
bool propose(const Model& model, State& state, Workspace::Impl& ws, double h);

/// Commits the proposed step of length h.
void commit(const Model& model, State& state, Workspace::Impl& ws, double h);

/// A rejected step is halved, down to this fraction of dt.
constexpr double kMinStepFraction = 0x1.0p-30;

/// Why no step down to h keeps the pair `bad` apart (State::stop_detail of an uncertifiable
/// step): agent id_i, and j the other agent's id (a static agent's grid index N + s, an
/// obstacle's part).
std::string uncertifiable_detail(const Model& model, const PairViolation& bad, std::uint64_t id_i, std::uint64_t j,
                                 double h, double t);

/// "agent ID at t = T s", for messages: the agent's id (State::id), not its slot.
std::string at_time(std::uint64_t id, double t);

}  // namespace ftnav
