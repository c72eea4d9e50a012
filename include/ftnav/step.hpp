// The step: one function of a constant model and a mutable state (MuJoCo's
// mj_step(const mjModel*, mjData*)), with a workspace of scratch that holds no result.
//
//   init(model, state, ws)      the state at t = 0, evaluated
//   step(model, state, ws)      x_k -> x_{k+1}, evaluated; false once the run has stopped
//
// evaluate(x_k), the stages at a state:
//   neighbours  the grid of all agents at x_k, the nearest agent of each (State::neighborhood)
//   metrics     distances (min, pairs below d_c and in contact), B_i(x_k) and its increases
//   control     the controller's v_k (State::velocity); arrived agents get 0
//   stop        all arrived, a non-finite v_k, or t_end
// step(), from x_k:
//   propose     x_{k+1} = x_k + h v_k (Euler; or one Dormand-Prince step), capped at the goal,
//               arrival within the step; divergence (non-finite, or beyond 10 R) stops the run
//   certify     (certified models) no pair below d_c at any instant of the straight-line step,
//               else h is halved and the step proposed again
//   commit      positions, the velocity applied (what neighbours sense), arrivals, path
//               lengths, t; then evaluate(x_{k+1})
// docs/architecture.md draws the stages and the data each reads and writes.
//
// The velocity v_k belongs to the state x_k it was computed from (it is applied from there),
// which is how trajectory.csv pairs them. An arrived agent holds its position with v = 0 and
// stays an obstacle.
//
// Threads: every stage is a loop over agents that reads the state x_k and writes only its own
// agent's entries, split over the workspace's OpenMP threads (the controller's loop too).
// Counters, minima and maxima are reduced over fixed blocks of agents in a fixed order
// (src/parallel.hpp), so a run gives the same bits for any thread count
// (tests/threads_test.cpp). After the first step an Euler step allocates no memory
// (tests/no_alloc_test.cpp), except where a scratch array meets a larger size than before.
#pragma once

#include <cstddef>
#include <memory>
#include <span>

#include "ftnav/model.hpp"
#include "ftnav/state.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {

/// Scratch of the step (grids, trial states, reduction partials) and its thread count. It
/// holds nothing a result depends on: any workspace made for the model gives the same bits.
/// One workspace serves one state at a time (it keeps the grid of the last state evaluated;
/// stepping another state re-indexes).
class Workspace {
 public:
  explicit Workspace(const Model& model);
  ~Workspace();
  Workspace(Workspace&&) noexcept;
  Workspace& operator=(Workspace&&) noexcept;

  /// Threads of the per-agent stages and of the controller (OpenMP), >= 1; 0: adaptive, between
  /// one and all cores, chosen by measuring the wall time per agent-step of each count now and
  /// then (src/thread_tuner.hpp: on a busy machine all cores can be far slower than one).
  /// Default 1. The results are bit-identical for any count.
  void set_threads(int threads);
  /// The count of the next step (with set_threads(0), the count chosen so far, >= 1).
  int threads() const;
  bool adaptive_threads() const;
  /// Bytes of the arrays it holds (capacities): grids, trial states, scratch.
  std::size_t memory_bytes() const;

  struct Impl;  ///< src/step_stages.hpp
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// Makes `state` the state of `model` at t = 0 (agents at their starts, those within
/// goal_tolerance of their goal arrived), evaluated: its neighbours, metrics and velocity v_0.
void init(const Model& model, State& state, Workspace& ws);

/// Evaluates the state again after an edit (edit.hpp) marked it stale: neighbours, B and the
/// velocity from the edited model; after a new nominal only (State::nominal_stale), the
/// velocity alone. The state's distances and the controller's counters are not counted a
/// second time. Nothing if the state is not stale. step() calls it first.
void refresh(const Model& model, State& state, Workspace& ws);

/// Advances one step (after refresh()). Returns false (and changes nothing) once the run has
/// stopped.
bool step(const Model& model, State& state, Workspace& ws);

/// Stops the run with `reason` (e.g. "interrupted"); step() then returns false.
void stop(State& state, const std::string& reason);

/// The outcome of agent slot i so far (summary.hpp), from where it was given its goal.
AgentOutcome outcome_of(const Scenario& scenario, const State& state, std::size_t i);

/// The summary of the run so far: per_agent lists every agent that ever existed, by id.
Summary summarize(const Model& model, const State& state);

/// Bytes of the arrays a run holds (capacities): the model's agents, the state (the
/// controller's memory and per-agent scratch included, ControllerWorkspace::memory_bytes)
/// and the workspace. Divide by N for bytes per agent.
std::size_t memory_bytes(const Model& model, const State& state, const Workspace& ws);

}  // namespace ftnav
