// What a controller's compute() reads besides the scenario and the state: the grid of all
// agents and each kinetic agent's nearest (from the grid: exact, tested in neighbors_test).
#pragma once

#include "ftnav/controller.hpp"
#include "neighbors.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/state.hpp"

namespace ftnav::test {

struct Surroundings {
  UniformGrid grid;
  Neighborhood nb;

  /// Indexes the kinetic agents at state.x and the static ones; the nearest of each. Each
  /// agent steers to its goal (state.target, as init() sets it without a route).
  void index(const Scenario& scenario, State& state) {
    state.target = scenario.goal;
    state.leg.assign(scenario.N(), 0);
    grid.build(scenario.dimension, state.x, scenario.static_position);
    const std::size_t n = scenario.N();
    nb.nearest.assign(n, 0);
    nb.distance.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const Nearest near = grid.nearest(i);
      nb.nearest[i] = near.index;
      nb.distance[i] = near.distance;
    }
  }
};

}  // namespace ftnav::test
