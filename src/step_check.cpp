#include "step_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "agent_key.hpp"
#include "parallel.hpp"

namespace ftnav {

double closest_approach(const double* p, const double* w, int dim) {
  double pw = 0.0, ww = 0.0;
  for (int k = 0; k < dim; ++k) {
    pw += p[k] * w[k];
    ww += w[k] * w[k];
  }
  const double s = ww > 0.0 ? std::clamp(-pw / ww, 0.0, 1.0) : 0.0;
  double d2 = 0.0;
  for (int k = 0; k < dim; ++k) d2 += (p[k] + s * w[k]) * (p[k] + s * w[k]);
  return std::sqrt(d2);
}

bool find_obstacle_violation(const Scenario& s, const ObstacleMap& map, std::span<const double> x,
                             std::span<const double> x_new, PairViolation& out, StepCheckScratch& scratch,
                             std::span<const std::uint64_t> id) {
  if (map.empty()) return false;
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  using First = StepCheckScratch::First;
  const First first = reduce_blocks(
      s.N(), First{},
      [&](std::size_t begin, std::size_t end, First& part) {
        for (std::size_t i = begin; i < end; ++i) {
          if (part.found && agent_before(id, part.hit.i, i)) continue;  // the lowest id wins
          const double *a = &x[i * dim], *b = &x_new[i * dim];
          bool moved = false;
          for (std::size_t k = 0; k < dim; ++k) moved = moved || a[k] != b[k];
          if (!moved) continue;
          const double clearance = s.obstacle_clearance(i);
          bool mine = false;  // i's first part (the map's order)
          map.for_each_part_near_motion(a, b, clearance, [&](std::uint32_t p) {
            if (mine) return;
            const double closest = map.closest_on_motion(p, a, b);
            if (closest >= clearance) return;
            // already closer at the start: it may only move away
            if (closest < std::min(clearance, map.contact(p, a).distance) * (1.0 - 1e-12) ||
                closest < 0.0)
              part = {true, {i, p, closest, true}}, mine = true;
          });
        }
      },
      [&](First& acc, const First& part) {
        if (part.found && (!acc.found || agent_before(id, part.hit.i, acc.hit.i))) acc = part;
      },
      scratch.first_partials);
  if (first.found) out = first.hit;
  return first.found;
}

bool find_step_violation(const Scenario& s, const UniformGrid& grid, std::span<const double> x,
                         std::span<const double> x_new, PairViolation& out) {
  StepCheckScratch scratch;
  return find_step_violation(s, grid, x, x_new, out, scratch);
}

// Over 80 lines: its two stages (displacement lengths, then each agent's first partner) share
// the grid's order, its slot-ordered copies and the lengths; apart, they would pass them all.
bool find_step_violation(const Scenario& s, const UniformGrid& grid, std::span<const double> x,
                         std::span<const double> x_new, PairViolation& out, StepCheckScratch& scratch,
                         std::span<const double> nearest_distance, std::span<const std::uint64_t> id) {
  const int dim = s.dimension;
  const std::size_t n = s.N();
  const double d_c = s.params.d_c, r = s.params.r;
  // every pair's safety distance is at most d_c + (r_i - r) + excess (scenario.hpp)
  if (!scratch.largest_excess) scratch.largest_excess = s.largest_excess();
  const double excess = *scratch.largest_excess;
  // Both stages run in the grid's cell order and keep their per-agent data in it: an agent's
  // partners are then its neighbours in that order too, and their coordinates and lengths are
  // read from nearby memory (at 10^6 agents in random index order the reads of x[j] and
  // len[j] per partner were the most expensive part of a step).
  const std::span<const std::uint32_t> order = grid.order();
  const std::span<const double> at = grid.coordinates(true), fixed_at = grid.coordinates(false);
  // stage: displacement lengths [m] by slot; the longest bounds how far a partner can come from
  std::vector<double>& len = scratch.length;
  len.resize(n);
  const double longest = reduce_blocks(
      n, 0.0,
      [&](std::size_t begin, std::size_t end, double& part) {
        for (std::size_t q = begin; q < end; ++q) {
          const std::size_t i = order[q];
          double l2 = 0.0;
          for (int k = 0; k < dim; ++k)
            l2 += (x_new[i * dim + k] - x[i * dim + k]) * (x_new[i * dim + k] - x[i * dim + k]);
          len[q] = std::sqrt(l2);
          part = std::max(part, len[q]);
        }
      },
      [](double& acc, double part) { acc = std::max(acc, part); }, scratch.longest_partials);

  // stage: for each moving agent i, its partner j of the lowest id among those that come too
  // close; the answer is the one of the lowest i (by id, agent_key.hpp)
  // an agent whose nearest is farther than its largest safety distance + len_i + longest (with
  // a relative margin for the rounding of the lengths) has no partner to search
  const bool filter = nearest_distance.size() == n;
  auto reach = [&](std::size_t i) { return d_c + (s.radius_of(i) - r) + excess; };
  auto isolated = [&](std::size_t i, std::size_t q) {
    return filter && nearest_distance[i] > (reach(i) + len[q] + longest) * (1.0 + 1e-9);
  };
  // agent i in slot q; its coordinates in the grid are x_i's copy
  auto first_partner = [&](std::size_t i, std::size_t q, PairViolation& hit) {
    bool found = false;
    const double* xi = &at[q * dim];
    grid.for_each_within_slot(xi, reach(i) + len[q] + longest, [&](std::size_t j, double d2, std::size_t t) {
      if (j == i || (found && !agent_before(id, j, hit.j))) return;
      const bool kinetic = j < n;
      // a pair of moving agents is checked once (from either side: the test is symmetric, every
      // difference negated exactly), the reported one from the lower id
      if (kinetic && len[t] > 0.0 && agent_before(id, j, i)) return;
      double p[3] = {0, 0, 0}, w[3] = {0, 0, 0};
      const double* xj = kinetic ? &at[t * dim] : &fixed_at[t * dim];
      for (int k = 0; k < dim; ++k) {
        p[k] = xi[k] - xj[k];
        w[k] = (x_new[i * dim + k] - xi[k]) - (kinetic ? x_new[j * dim + k] - xj[k] : 0.0);
      }
      const double closest = closest_approach(p, w, dim);
      const double start = std::sqrt(d2);
      // below the pair's safety distance at some instant; a pair that starts below it may
      // only move apart
      if (closest < std::min(s.safety_distance(i, j), start) * (1.0 - 1e-12)) {
        hit = {i, j, closest};
        found = true;
      }
    });
    return found;
  };
  // each block keeps its violation of the lowest i (the cell order is not the index order)
  using First = StepCheckScratch::First;
  const First first = reduce_blocks(
      n, First{},
      [&](std::size_t begin, std::size_t end, First& part) {
        for (std::size_t q = begin; q < end; ++q) {
          const std::size_t i = order[q];
          if (len[q] == 0.0 || (part.found && agent_before(id, part.hit.i, i)) || isolated(i, q)) continue;
          PairViolation hit;
          if (first_partner(i, q, hit)) part = {true, hit};
        }
      },
      [&](First& acc, const First& part) {
        if (part.found && (!acc.found || agent_before(id, part.hit.i, acc.hit.i))) acc = part;
      },
      scratch.first_partials);
  if (first.found) out = first.hit;
  return first.found;
}

}  // namespace ftnav
