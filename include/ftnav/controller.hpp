// The controller interface: one small class, one file per controller, chosen by name.
//
// A controller is part of the model (model.hpp): it is made once from a scenario, holds only
// its resolved options and never changes during a run. It reads the world at time t
// (scenario, state, nearest neighbours) and writes the velocity of every kinetic agent into
// its own buffer; it never writes the state (read everything, then write everything). What
// it must remember between steps (deadlock windows) and its scratch live in its workspace,
// which the run's State owns. The scenario's parameters (k1, d_c, dt, ...) are read from the
// scenario at every call, never copied.
//
// A controller registers itself (controller_registry.hpp): its file under src/controllers/
// defines `ControllerInfo controller_<file stem>()`, which the build lists; code outside the
// library (a test, a user's program) calls register_controller().
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "ftnav/counters.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/state.hpp"

namespace ftnav {

class UniformGrid;  // src/neighbors.hpp: the grid of all agents, for wider neighbourhoods

/// Everything a controller may read. All references outlive the call.
struct ControlInput {
  const Scenario& scenario;
  const State& state;
  const Neighborhood& neighborhood;  ///< at state.x
  const UniformGrid& grid;           ///< all agents (kinetic then static) at state.x
  /// True at an intermediate stage of a multi-stage integrator: the state is a trial one, so
  /// a controller with memory (deadlock detection) must not update it.
  bool intermediate = false;
  /// The obstacles and the walls of a box workspace (ObstacleMap::none() if there are none).
  const ObstacleMap& obstacles = ObstacleMap::none();
  /// (N x dimension) the caller's nominal velocities [m/s] (State::nominal); empty: none given.
  std::span<const double> nominal = {};
  /// (N) 1 for a ghost: an agent another process steps (a run split across MPI ranks,
  /// docs/scale-out.md), here to be read as a neighbour. A controller counts nothing for it
  /// and need not solve it (its velocity comes from its own process), unless agents solved
  /// after it read its velocity (solves_after_nearest). Empty: none.
  std::span<const std::uint8_t> ghost = {};
  bool is_ghost(std::size_t i) const { return !ghost.empty() && ghost[i]; }
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// The name it is chosen by, e.g. "lbf-paper".
  virtual std::string_view name() const = 0;
  /// True if the controller steers on the paper's barrier B_i (B is then recorded).
  virtual bool uses_barrier() const = 0;
  /// Whether steps are certified (no pair closer than d_c during a step) unless the
  /// scenario says otherwise: the paper's plain Euler does not, lbf does.
  virtual bool certified_by_default() const { return false; }
  /// How far other kinetic agents reach into an agent's velocity [m]: v_i depends on the
  /// kinetic agents within this centre distance of x_i (their positions, last velocities and
  /// arrival), on the static agents and obstacles (the model's), on its own memory, and on
  /// nothing farther (tests/interaction_range_test.cpp moves every agent beyond it and finds
  /// v_i's bits unchanged). Infinity: it reads its nearest agent wherever that is (lbf,
  /// lbf-paper, gradient). A run split across machines needs this deep a halo beside the
  /// longest step (docs/scale-out.md).
  virtual double interaction_range(const Scenario&) const { return std::numeric_limits<double>::infinity(); }
  /// For an unbounded interaction_range (the nearest agent, wherever it is): how far the rest
  /// of what an agent's velocity reads reaches [m] (lbf's clearance rows). A run split across
  /// processes holds this much around every agent it must solve exactly.
  virtual double neighbour_range(const Scenario&) const { return 0.0; }
  /// True if v_i reads the velocity its nearest agent is given in the same step (lbf's
  /// default, neighbor_velocity "simultaneous": a chain of nearest agents solved in order). A
  /// ghost is then solved too, for the agents solved after it; it is counted by its own process.
  virtual bool solves_after_nearest() const { return false; }
  /// Whether a run split across processes can step it (docs/scale-out.md): v_i reads the
  /// kinetic agents within interaction_range (or neighbour_range), its nearest agent and, with
  /// solves_after_nearest(), the chain of nearest agents, which the processes hold exactly.
  /// Not lbf-paper's `simultaneous` (a serial solve by its own order).
  virtual bool splits_across_ranks() const { return true; }
  /// The workspace of one run of this controller on `scenario`; nullptr if it needs none.
  virtual std::unique_ptr<ControllerWorkspace> make_workspace(const Scenario&) const { return nullptr; }
  /// Writes v (N x dimension) [m/s] for every kinetic agent from the world at time t.
  /// `workspace` is what make_workspace() gave for this run (nullptr if nothing).
  virtual void compute(const ControlInput& in, ControllerWorkspace* workspace, std::span<double> v,
                       ControlStats& stats) const = 0;
};

/// Position of agent j (kinetic j < N, static j - N) as a pointer to dimension doubles.
inline const double* agent_position(const Scenario& s, const State& st, std::size_t j) {
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  return j < n ? &st.x[j * dim] : &s.static_position[(j - n) * dim];
}

/// The neighbour agent i's barrier B_i is taken against (docs/theory.md, "Obstacles"): its
/// nearest agent, or the nearest point of an obstacle where that leaves less clearance
/// (distance less safety distance; an obstacle point is a static neighbour of radius 0).
struct BarrierNeighbor {
  static constexpr std::size_t kObstacle = static_cast<std::size_t>(-2);
  std::size_t j;             ///< the nearest agent (kinetic < N, static), or kObstacle
  const double* position;    ///< its position (dimension numbers) [m]
  double safety_distance;    ///< the pair's safety distance [m]
  bool obstacle() const { return j == kObstacle; }
};

inline BarrierNeighbor barrier_neighbor(const Scenario& s, const State& st, const Neighborhood& nb, std::size_t i) {
  const std::size_t j = nb.nearest[i];
  if (!nb.obstacle.empty()) {
    const ObstacleContact& c = nb.obstacle[i];
    const double clearance = s.obstacle_clearance(i);
    if (j >= s.N() + s.M() || c.distance - clearance < nb.distance[i] - s.safety_distance(i, j))
      return {BarrierNeighbor::kObstacle, c.point, clearance};
  }
  return {j, agent_position(s, st, j), s.safety_distance(i, j)};
}

}  // namespace ftnav
