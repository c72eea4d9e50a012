// Certified steps (docs/theory.md, Fact 4): the barrier's guarantee holds in continuous time only, so
// a step is checked. Over one step every agent moves on a straight line, so the relative
// position of a pair is p + s w for s in [0, 1] (p at the start, w the relative
// displacement), and its closest approach has a closed form.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "neighbors.hpp"
#include "ftnav/obstacles.hpp"
#include "ftnav/scenario.hpp"

namespace ftnav {

/// min over s in [0, 1] of ||p + s w||, p and w of `dim` numbers.
double closest_approach(const double* p, const double* w, int dim);

/// The first pair (kinetic i, any j) that, moving in straight lines from x to x_new, comes
/// closer than its safety distance (Scenario::safety_distance, d_c for two agents of radius r)
/// at some instant of the step (or, if already closer at its start, gets closer still). `grid` indexes x (kinetic) and the static agents (its copies of them are
/// read). Returns false if none.
struct PairViolation {
  std::size_t i = 0, j = 0;
  double distance = 0.0;  ///< closest approach [m]
  bool obstacle = false;  ///< against an obstacle part: j is the part (ObstacleMap)
};
bool find_step_violation(const Scenario& s, const UniformGrid& grid, std::span<const double> x,
                         std::span<const double> x_new, PairViolation& out);

/// Reused storage of find_step_violation (no allocation once it has seen the largest N).
struct StepCheckScratch {
  std::vector<double> length;            ///< (N) ||x_new_i - x_i|| [m], in the grid's order()
  std::vector<double> longest_partials;  ///< per block of agents: the longest length [m]
  struct First {
    bool found = false;
    PairViolation hit;
  };
  std::vector<First> first_partials;     ///< per block of agents: its first violation
  std::optional<double> largest_excess;  ///< the scenario's largest r_j - r, found at the first call
};

/// The same, with reused storage; the agents are split over the calling thread's OpenMP
/// threads, and the answer (the violation of the lowest i) is the same for any thread count.
/// `nearest_distance` (optional, N entries) is each kinetic agent's distance to its nearest
/// agent at x [m]: an agent i with nearest_distance_i - len_i - max_j len_j above its largest
/// safety distance cannot come too close to anyone (triangle inequality) and is not searched.
/// The answer is the same. A scratch serves one scenario (it keeps its largest radius).
/// `id` (optional, N entries: State::id) orders the agents for the answer (the violation of the
/// lowest id, its partner of the lowest id), so that it does not depend on how the agents are
/// numbered (src/agent_key.hpp); without it, their indices do.
bool find_step_violation(const Scenario& s, const UniformGrid& grid, std::span<const double> x,
                         std::span<const double> x_new, PairViolation& out, StepCheckScratch& scratch,
                         std::span<const double> nearest_distance = {}, std::span<const std::uint64_t> id = {});

/// The first kinetic agent (lowest i) that, moving in a straight line from x to x_new, comes
/// closer to an obstacle part than its obstacle clearance at some instant of the step (or, if
/// already closer at its start, gets closer still); exact per part
/// (ObstacleMap::closest_on_motion). False if none, or no obstacles. `id` as above.
bool find_obstacle_violation(const Scenario& s, const ObstacleMap& map, std::span<const double> x,
                             std::span<const double> x_new, PairViolation& out, StepCheckScratch& scratch,
                             std::span<const std::uint64_t> id = {});

}  // namespace ftnav
