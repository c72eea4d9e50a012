// Private to the library: the agents' slots renumbered between steps. Slot i of every per-agent
// array (the model's scenario, the state, the controller's memory) holds the agent whose stable
// id is State::id[i]; a renumbering moves every agent to a new slot with all it carries, and a
// run goes on with the same bits for every agent (ties and orientations follow the id, not the
// slot: tests/renumber_test.cpp). The step's cost depends on the order (agents near in space in
// near slots keep its loops in cache), its results do not.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "ftnav/model.hpp"
#include "ftnav/state.hpp"
#include "ftnav/step.hpp"

namespace ftnav {

/// Whether old_slot only selects rows (strictly ascending): then row i takes a row at or past
/// i, and the rows move in place.
inline bool selects_in_place(std::span<const std::size_t> old_slot) {
  return std::adjacent_find(old_slot.begin(), old_slot.end(), std::greater_equal<>()) == old_slot.end();
}

/// Rows of `width` entries: row i takes row old_slot[i] of v, for a permutation or a selection
/// of rows (which keeps only those; ascending, in place). An empty v stays empty.
template <class T>
void permute_rows(std::vector<T>& v, std::span<const std::size_t> old_slot, std::size_t width) {
  if (v.empty()) return;
  auto row = [&](std::vector<T>& of, std::size_t i) { return of.begin() + static_cast<long>(i * width); };
  if (selects_in_place(old_slot)) {
    for (std::size_t i = 0; i < old_slot.size(); ++i)
      if (old_slot[i] != i) std::copy_n(row(v, old_slot[i]), width, row(v, i));
    v.resize(old_slot.size() * width);
    return;
  }
  std::vector<T> next(old_slot.size() * width);
  for (std::size_t i = 0; i < old_slot.size(); ++i) std::copy_n(row(v, old_slot[i]), width, row(next, i));
  v.swap(next);
}

/// The same for a compressed list (start (N + 1), data of dim entries a point): agent i's
/// points follow it.
void permute_points(std::vector<std::uint32_t>& start, std::vector<double>& data,
                    std::span<const std::size_t> old_slot, std::size_t dim);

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
