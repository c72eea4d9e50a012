// Private to the library: the agents' slots renumbered between steps. Slot i of every per-agent
// array (the model's scenario, the state, the controller's memory) holds the agent whose stable
// id is State::id[i]; a renumbering moves every agent to a new slot with all it carries, and a
// run goes on with the same bits for every agent (ties and orientations follow the id, not the
// slot: tests/renumber_test.cpp). The step's cost depends on the order (agents near in space in
// near slots keep its loops in cache), its results do not.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "ftnav/model.hpp"
#include "ftnav/state.hpp"
#include "ftnav/step.hpp"

namespace ftnav {

/// The inverse of a permutation: slot_of[p[i]] = i (where each agent of `p` is now).
std::vector<std::size_t> inverse_permutation(std::span<const std::size_t> p);

/// The scenario's per-agent rows alone (starts, goals, radii, limits, waypoints, routes): row i
/// takes row old_slot[i] (unchecked: a permutation, or a selection of rows, which keeps only
/// those).
void permute_scenario(Scenario& scenario, std::span<const std::size_t> old_slot);

/// Slot i takes the agent that was at slot old_slot[i] (a permutation of 0 .. N-1), in the
/// model's scenario, the evaluated state (its neighbours, barrier and velocity included, so it
/// need not be evaluated again) and the controller's memory; the workspace indexes it anew at
/// the next step. Throws std::invalid_argument if old_slot is not a permutation.
void permute_agents(Model& model, State& state, Workspace& ws, std::span<const std::size_t> old_slot);

/// The kinetic agents along a Morton (Z-order) curve of their positions x (N x dim): slot i of
/// the order holds current slot order[i]. Positions are quantised to 2^21 cells per axis of
/// their bounding box; agents in one cell keep their id order. Non-finite positions go last.
std::vector<std::size_t> morton_order(int dim, std::span<const double> x, std::span<const std::uint64_t> id);

/// The share of kinetic agents whose nearest kinetic agent (Neighborhood::nearest) would lie
/// within kLocalSlots slots of them if slot i held current slot order[i] (an empty order: the
/// current slots): how much of the nearest-agent reads stay in nearby memory.
constexpr std::size_t kLocalSlots = 64;
double nearest_locality(std::span<const std::size_t> nearest, std::span<const std::size_t> order);

}  // namespace ftnav
