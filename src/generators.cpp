#include "ftnav/generators.hpp"

#include <cmath>
#include <numbers>
#include <unordered_map>

namespace ftnav {

void generate_circle(Scenario& s, std::size_t count, double radius) {
  const int dim = s.dimension;
  s.start.assign(count * dim, 0.0);
  s.goal.assign(count * dim, 0.0);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < count; ++i) {
    double* x = &s.start[i * dim];
    const double n = static_cast<double>(count), k = static_cast<double>(i);
    if (dim == 2) {
      const double theta = 2.0 * std::numbers::pi * k / n;
      x[0] = radius * std::cos(theta);
      x[1] = radius * std::sin(theta);
    } else {
      const double z = 1.0 - (2.0 * k + 1.0) / n;
      const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
      x[0] = radius * rho * std::cos(golden * k);
      x[1] = radius * rho * std::sin(golden * k);
      x[2] = radius * z;
    }
    for (int c = 0; c < dim; ++c) s.goal[i * dim + c] = 0.0 - x[c];  // +0, not -0
  }
}

namespace {

// Dart throwing with a hash grid of cell d_c: a new point is checked against the 3^dim cells
// around it, so placing n points costs O(n) expected.
class DartBoard {
 public:
  DartBoard(int dim, double cell) : dim_(dim), cell_(cell) {}

  /// No point closer than its pair's safety distance to p: d_c + (r_p - r) + (r_q - r).
  bool clear(const double* p, double d_c, double excess_p) const {
    std::int64_t c[3] = {0, 0, 0};
    for (int k = 0; k < dim_; ++k) c[k] = cell_of(p[k]);
    std::int64_t o[3] = {0, 0, 0};
    const std::int64_t oz = dim_ == 3 ? 1 : 0;
    for (o[2] = -oz; o[2] <= oz; ++o[2])
      for (o[1] = -1; o[1] <= 1; ++o[1])
        for (o[0] = -1; o[0] <= 1; ++o[0]) {
          auto it = cells_.find(key(c[0] + o[0], c[1] + o[1], c[2] + o[2]));
          if (it == cells_.end()) continue;
          for (std::size_t q : it->second) {
            double d2 = 0.0;
            for (int k = 0; k < dim_; ++k) d2 += (p[k] - points_[q * dim_ + k]) * (p[k] - points_[q * dim_ + k]);
            const double sd = d_c + excess_p + excess_[q];
            if (d2 <= sd * sd) return false;
          }
        }
    return true;
  }

  void add(const double* p, double excess) {
    std::int64_t c[3] = {0, 0, 0};
    for (int k = 0; k < dim_; ++k) c[k] = cell_of(p[k]);
    cells_[key(c[0], c[1], c[2])].push_back(points_.size() / dim_);
    points_.insert(points_.end(), p, p + dim_);
    excess_.push_back(excess);
  }

 private:
  // floor(x / cell), clamped to +-2^62 so that the cast is defined for any R (R = 3e129 was a
  // float-to-integer overflow, found by fuzzing); clamping keeps neighbouring cells neighbours.
  // fmin/fmax also map a NaN to 2^62.
  std::int64_t cell_of(double x) const {
    return static_cast<std::int64_t>(std::fmax(-0x1p62, std::fmin(std::floor(x / cell_), 0x1p62)));
  }
  static std::uint64_t key(std::int64_t a, std::int64_t b, std::int64_t c) {
    const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v + (1LL << 20)) & 0x1FFFFF; };
    return u(a) | (u(b) << 21) | (u(c) << 42);
  }
  int dim_;
  double cell_;
  std::vector<double> points_;
  std::vector<double> excess_;  ///< r_q - r of each point [m]
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells_;
};

}  // namespace

bool generate_random(Scenario& s, std::size_t count, double radius_lo, double radius_hi) {
  const int dim = s.dimension;
  const double d_c = s.params.d_c, r = s.params.r;
  Random rng(s.seed);
  // the radii first, each uniform in [lo, hi] (no draw when every agent has radius r)
  s.radius.clear();
  if (radius_lo != r || radius_hi != r) {
    s.radius.resize(count);
    for (double& r_i : s.radius) r_i = radius_lo + (radius_hi - radius_lo) * rng.uniform();
  }
  // the board's cell: at least the largest safety distance of any pair
  const double excess_max = std::max({0.0, radius_hi - r, s.largest_excess()});
  auto fill = [&](std::vector<double>& out) {
    DartBoard board(dim, d_c + 2.0 * excess_max);
    for (std::size_t k = 0; k < s.M(); ++k) board.add(&s.static_position[k * dim], s.static_radius[k] - r);
    out.assign(count * dim, 0.0);
    const std::size_t max_tries = 1000 * count + 100000;
    std::size_t placed = 0, tries = 0;
    double p[3] = {0, 0, 0};
    while (placed < count) {
      if (++tries > max_tries) return false;
      const double excess = s.radius.empty() ? 0.0 : s.radius[placed] - r;
      const double inner = s.R - d_c - r - excess;  // sample radius: clear of the fence
      if (inner <= 0.0) return false;
      double r2 = 0.0;
      for (int k = 0; k < dim; ++k) {
        p[k] = inner * (2.0 * rng.uniform() - 1.0);
        r2 += p[k] * p[k];
      }
      if (r2 >= inner * inner || !board.clear(p, d_c, excess)) continue;
      board.add(p, excess);
      std::copy(p, p + dim, &out[placed * dim]);
      ++placed;
    }
    return true;
  };
  return fill(s.start) && fill(s.goal);
}

}  // namespace ftnav
