#include "renumber.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "agent_arrays.hpp"
#include "model_edit.hpp"
#include "step_stages.hpp"

namespace ftnav {

namespace {

// the low 21 bits of v spread to every second (2D) or third (3D) bit
std::uint64_t spread_bits(std::uint64_t v, int dim) {
  v &= 0x1fffff;
  if (dim == 2) {
    v = (v | (v << 16)) & 0x0000ffff0000ffffull;
    v = (v | (v << 8)) & 0x00ff00ff00ff00ffull;
    v = (v | (v << 4)) & 0x0f0f0f0f0f0f0f0full;
    v = (v | (v << 2)) & 0x3333333333333333ull;
    return (v | (v << 1)) & 0x5555555555555555ull;
  }
  v = (v | (v << 32)) & 0x1f00000000ffffull;
  v = (v | (v << 16)) & 0x1f0000ff0000ffull;
  v = (v | (v << 8)) & 0x100f00f00f00f00full;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ull;
  return (v | (v << 2)) & 0x1249249249249249ull;
}

}  // namespace

std::vector<std::size_t> morton_order(int dim, std::span<const double> x, std::span<const std::uint64_t> id) {
  const std::size_t n = x.size() / static_cast<std::size_t>(dim);
  double lo[3], hi[3];
  for (int k = 0; k < dim; ++k) lo[k] = std::numeric_limits<double>::infinity(), hi[k] = -lo[k];
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < dim; ++k) {
      const double c = x[i * static_cast<std::size_t>(dim) + static_cast<std::size_t>(k)];
      if (std::isfinite(c)) lo[k] = std::min(lo[k], c), hi[k] = std::max(hi[k], c);
    }
  constexpr double kCells = 2097151.0;  // 2^21 - 1
  std::vector<std::pair<std::uint64_t, std::size_t>> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t code = 0;
    bool finite = true;
    for (int k = 0; k < dim; ++k) {
      const double c = x[i * static_cast<std::size_t>(dim) + static_cast<std::size_t>(k)];
      finite = finite && std::isfinite(c);
      const double q = hi[k] > lo[k] && std::isfinite(c) ? (c - lo[k]) / (hi[k] - lo[k]) * kCells : 0.0;
      code |= spread_bits(static_cast<std::uint64_t>(std::clamp(q, 0.0, kCells)), dim) << k;
    }
    key[i] = {finite ? code : std::numeric_limits<std::uint64_t>::max(), i};
  }
  std::sort(key.begin(), key.end(), [&](const auto& a, const auto& b) {
    return a.first < b.first || (a.first == b.first && id[a.second] < id[b.second]);
  });
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = key[i].second;
  return order;
}

double nearest_locality(std::span<const std::size_t> nearest, std::span<const std::size_t> order) {
  const std::size_t n = nearest.size();
  if (n == 0) return 1.0;
  std::vector<std::size_t> slot(order.empty() ? 0 : n);
  for (std::size_t i = 0; i < order.size(); ++i) slot[order[i]] = i;
  auto at = [&](std::size_t i) { return order.empty() ? i : slot[i]; };
  std::size_t local = 0, counted = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (nearest[i] >= n) continue;  // a static agent: not in the kinetic slots
    const std::size_t a = at(i), b = at(nearest[i]);
    local += (a > b ? a - b : b - a) <= kLocalSlots;
    ++counted;
  }
  return counted == 0 ? 1.0 : static_cast<double>(local) / static_cast<double>(counted);
}

void permute_points(std::vector<std::uint32_t>& start, std::vector<double>& data,
                    std::span<const std::size_t> old_slot, std::size_t dim) {
  if (start.empty()) return;
  std::vector<std::uint32_t> next_start(old_slot.size() + 1, 0);
  if (selects_in_place(old_slot)) {  // the points move down: each lands at or before where it was
    for (std::size_t i = 0; i < old_slot.size(); ++i) {
      const std::size_t o = old_slot[i], count = (start[o + 1] - start[o]) * dim;
      if (next_start[i] != start[o])
        std::copy_n(data.begin() + static_cast<long>(start[o] * dim), count, data.begin() + static_cast<long>(next_start[i] * dim));
      next_start[i + 1] = next_start[i] + static_cast<std::uint32_t>(count / dim);
    }
    data.resize(std::size_t{next_start.back()} * dim);
    start.swap(next_start);
    return;
  }
  std::vector<double> next;
  next.reserve(data.size());
  for (std::size_t i = 0; i < old_slot.size(); ++i) {
    const std::size_t o = old_slot[i];
    next.insert(next.end(), data.begin() + static_cast<long>(start[o] * dim),
                data.begin() + static_cast<long>(start[o + 1] * dim));
    next_start[i + 1] = static_cast<std::uint32_t>(next.size() / dim);
  }
  start.swap(next_start);
  data.swap(next);
}

std::vector<std::size_t> inverse_permutation(std::span<const std::size_t> p) {
  std::vector<std::size_t> slot_of(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) slot_of[p[i]] = i;
  return slot_of;
}

void permute_scenario(Scenario& e, std::span<const std::size_t> old_slot) {
  const std::size_t dim = static_cast<std::size_t>(e.dimension);
  for (auto* v : {&e.start, &e.goal}) permute_rows(*v, old_slot, dim);
  for (auto* v : {&e.radius, &e.max_speed}) permute_rows(*v, old_slot, 1);
  permute_points(e.waypoint_start, e.waypoints, old_slot, dim);
  permute_points(e.route_start, e.route, old_slot, dim);
}

void permute_agents(Model& model, State& st, Workspace& ws, std::span<const std::size_t> old_slot) {
  const std::size_t n = model.scenario().N(), dim = static_cast<std::size_t>(model.scenario().dimension);
  if (old_slot.size() != n) throw std::invalid_argument("permute_agents: one slot per agent needed");
  std::vector<std::size_t> new_slot(n, kNoAgent);
  for (std::size_t i = 0; i < n; ++i) {
    if (old_slot[i] >= n || new_slot[old_slot[i]] != kNoAgent)
      throw std::invalid_argument("permute_agents: not a permutation");
    new_slot[old_slot[i]] = i;
  }
  permute_scenario(ModelEdit::scenario(model), old_slot);

  for_each_agent_array(st, dim, [&](auto& v, std::size_t width) { permute_rows(v, old_slot, width); });
  for (std::size_t& j : st.neighborhood.nearest)
    if (j < n) j = new_slot[j];  // static agents keep N + s

  ModelEdit::agents_changed(model);
  if (st.controller.get()) st.controller.get()->remap_agents(old_slot);
  ws.impl().indexed = nullptr;  // the grid indexes the old slots: anew at the next step
}

}  // namespace ftnav
