#include "ftnav/step_check.hpp"

#include <algorithm>
#include <cmath>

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

bool find_step_violation(const Scenario& s, const UniformGrid& grid, std::span<const double> x,
                         std::span<const double> x_new, PairViolation& out) {
  StepCheckScratch scratch;
  return find_step_violation(s, grid, x, x_new, out, scratch);
}

bool find_step_violation(const Scenario& s, const UniformGrid& grid, std::span<const double> x,
                         std::span<const double> x_new, PairViolation& out, StepCheckScratch& scratch,
                         std::span<const double> nearest_distance) {
  const int dim = s.dimension;
  const std::size_t n = s.N();
  const double d_c = s.params.d_c;
  // stage: displacement lengths [m]; the longest bounds how far a partner can come from
  std::vector<double>& len = scratch.length;
  len.resize(n);
  const double longest = reduce_blocks(
      n, 0.0,
      [&](std::size_t begin, std::size_t end, double& part) {
        for (std::size_t i = begin; i < end; ++i) {
          double l2 = 0.0;
          for (int k = 0; k < dim; ++k)
            l2 += (x_new[i * dim + k] - x[i * dim + k]) * (x_new[i * dim + k] - x[i * dim + k]);
          len[i] = std::sqrt(l2);
          part = std::max(part, len[i]);
        }
      },
      [](double& acc, double part) { acc = std::max(acc, part); }, scratch.longest_partials);

  // stage: for each moving agent i, the first partner j (in the grid's order) that comes too
  // close; the answer is the one of the lowest i, as a serial search in index order finds it
  // an agent whose nearest is farther than d_c + len_i + longest (with a relative margin for
  // the rounding of the lengths) has no partner to search
  const bool filter = nearest_distance.size() == n;
  auto isolated = [&](std::size_t i) {
    return filter && nearest_distance[i] > (d_c + len[i] + longest) * (1.0 + 1e-9);
  };
  auto first_partner = [&](std::size_t i, PairViolation& hit) {
    bool found = false;
    grid.for_each_within(&x[i * dim], d_c + len[i] + longest, [&](std::size_t j, double d2) {
      if (found || j == i) return;
      if (j < n && len[j] > 0.0 && j < i) return;  // a pair of moving agents is checked once
      double p[3] = {0, 0, 0}, w[3] = {0, 0, 0};
      const double* xj = j < n ? &x[j * dim] : &s.static_position[(j - n) * dim];
      for (int k = 0; k < dim; ++k) {
        p[k] = x[i * dim + k] - xj[k];
        w[k] = (x_new[i * dim + k] - x[i * dim + k]) - (j < n ? x_new[j * dim + k] - xj[k] : 0.0);
      }
      const double closest = closest_approach(p, w, dim);
      const double start = std::sqrt(d2);
      // below d_c at some instant; a pair that starts below d_c may only move apart
      if (closest < std::min(d_c, start) * (1.0 - 1e-12)) {
        hit = {i, j, closest};
        found = true;
      }
    });
    return found;
  };
  using First = StepCheckScratch::First;
  const First first = reduce_blocks(
      n, First{},
      [&](std::size_t begin, std::size_t end, First& part) {
        for (std::size_t i = begin; i < end && !part.found; ++i)
          if (len[i] != 0.0 && !isolated(i)) part.found = first_partner(i, part.hit);
      },
      [](First& acc, const First& part) {
        if (!acc.found && part.found) acc = part;
      },
      scratch.first_partials);
  if (first.found) out = first.hit;
  return first.found;
}

}  // namespace ftnav
