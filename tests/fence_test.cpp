// The fence (src/fence.cpp, fence_positions in scenario_io.hpp): M static agents on the circle
// (2D) or sphere (3D) of radius R.
//  - a given count is that many points, all on the circle/sphere; in 2D at the angles 2 pi k / M;
//  - the automatic count closes the fence: for every fence agent the gap between its surface
//    and its nearest fence neighbour's, ||p_k - p_l|| - 2 radius, is below d_c (brute force
//    over all pairs), in 2D with the smallest such M (one agent fewer leaves a gap >= d_c).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "ftnav/scenario_io.hpp"

namespace ftnav {
namespace {

// For each of the M points (M x dim), the distance to its nearest other point: O(M^2).
std::vector<double> nearest_distances(const std::vector<double>& p, int dim) {
  const std::size_t m = p.size() / dim;
  std::vector<double> best(m, INFINITY);
  for (std::size_t a = 0; a < m; ++a)
    for (std::size_t b = a + 1; b < m; ++b) {
      double d2 = 0.0;
      for (int k = 0; k < dim; ++k) d2 += (p[a * dim + k] - p[b * dim + k]) * (p[a * dim + k] - p[b * dim + k]);
      const double d = std::sqrt(d2);
      best[a] = std::min(best[a], d);
      best[b] = std::min(best[b], d);
    }
  return best;
}

// The largest surface gap between a fence agent and its nearest neighbour.
double largest_gap(const std::vector<double>& p, int dim, double radius) {
  const std::vector<double> nn = nearest_distances(p, dim);
  return *std::max_element(nn.begin(), nn.end()) - 2.0 * radius;
}

void expect_on_sphere(const std::vector<double>& p, int dim, double R) {
  for (std::size_t k = 0; k * dim < p.size(); ++k) {
    double r2 = 0.0;
    for (int c = 0; c < dim; ++c) r2 += p[k * dim + c] * p[k * dim + c];
    ASSERT_NEAR(std::sqrt(r2), R, 1e-12 * R) << "fence agent " << k;
  }
}

TEST(Fence, GivenCountIn2DIsEvenlySpacedOnTheCircle) {
  for (const long m : {0L, 1L, 3L, 7L, 100L}) {
    SCOPED_TRACE(m);
    const double R = 37.5;
    const std::vector<double> p = fence_positions(2, R, 0.5, 1.5, m);
    ASSERT_EQ(p.size(), static_cast<std::size_t>(2 * m));
    expect_on_sphere(p, 2, R);
    // agent k at the angle 2 pi k / M, counter-clockwise from the x axis
    for (long k = 0; k < m; ++k) {
      const double theta = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(m);
      EXPECT_NEAR(p[2 * k], R * std::cos(theta), 1e-12 * R);
      EXPECT_NEAR(p[2 * k + 1], R * std::sin(theta), 1e-12 * R);
    }
  }
}

TEST(Fence, GivenCountIn3DIsOnTheSphereWithEvenlySpacedHeights) {
  for (const long m : {0L, 1L, 4L, 50L, 2000L}) {
    SCOPED_TRACE(m);
    const double R = 20.0;
    const std::vector<double> p = fence_positions(3, R, 0.99, 2.0, m);
    ASSERT_EQ(p.size(), static_cast<std::size_t>(3 * m));
    expect_on_sphere(p, 3, R);
    // a Fibonacci lattice: heights R (1 - (2k + 1) / M), from the north pole down
    for (long k = 0; k < m; ++k)
      EXPECT_NEAR(p[3 * k + 2], R * (1.0 - (2.0 * k + 1.0) / static_cast<double>(m)), 1e-12 * R);
    // no two points coincide
    if (m > 1) {
      const std::vector<double> nn = nearest_distances(p, 3);
      EXPECT_GT(*std::min_element(nn.begin(), nn.end()), 0.0);
    }
  }
}

struct FenceCase {
  double R, radius, d_c;
};

// The paper's fence (R 98, r 0.99, d_c 2), a small and a large workspace, thin fence agents,
// a d_c much larger than the agents.
const FenceCase kCases[] = {
    {98.0, 0.99, 2.0}, {12.0, 0.99, 2.0}, {30.0, 0.5, 1.5}, {500.0, 0.99, 2.0}, {50.0, 0.1, 5.0}, {7.3, 0.25, 0.6},
};

TEST(Fence, AutomaticCountIn2DIsTheSmallestThatClosesTheCircle) {
  for (const FenceCase& c : kCases) {
    SCOPED_TRACE(testing::Message() << "R " << c.R << " radius " << c.radius << " d_c " << c.d_c);
    const std::vector<double> p = fence_positions(2, c.R, c.radius, c.d_c, -1);
    const long m = static_cast<long>(p.size() / 2);
    ASSERT_GE(m, 3);
    expect_on_sphere(p, 2, c.R);
    EXPECT_LT(largest_gap(p, 2, c.radius), c.d_c);
    // the same count as asked for explicitly gives the same points
    EXPECT_EQ(fence_positions(2, c.R, c.radius, c.d_c, m), p);
    // and one agent fewer leaves a gap of at least d_c: M is the smallest
    if (m > 3) {
      EXPECT_GE(largest_gap(fence_positions(2, c.R, c.radius, c.d_c, m - 1), 2, c.radius), c.d_c);
    }
  }
}

// A workspace smaller than a fence agent's reach: three agents (a triangle) at least.
TEST(Fence, AutomaticCountIn2DIsAtLeastThree) {
  EXPECT_EQ(fence_positions(2, 1.0, 0.99, 2.0, -1).size(), 6u);
  EXPECT_EQ(fence_positions(2, 0.01, 0.99, 2.0, -1).size(), 6u);
}

TEST(Fence, AutomaticCountIn3DClosesTheSphere) {
  for (const FenceCase& c : kCases) {
    if (c.R > 100.0) continue;  // O(M^2) brute force: M would be about 3e5
    SCOPED_TRACE(testing::Message() << "R " << c.R << " radius " << c.radius << " d_c " << c.d_c);
    const std::vector<double> p = fence_positions(3, c.R, c.radius, c.d_c, -1);
    const std::size_t m = p.size() / 3;
    ASSERT_GE(m, 4u);
    expect_on_sphere(p, 3, c.R);
    EXPECT_LT(largest_gap(p, 3, c.radius), c.d_c);
    // about the density of a hexagonal lattice of 85% of the largest allowed spacing
    // (d_c + 2 radius): M within a few agents of 4 pi R^2 / ((sqrt 3 / 2) a^2)
    const double a = 0.85 * (c.d_c + 2.0 * c.radius);
    const double expected = 4.0 * std::numbers::pi * c.R * c.R / (std::sqrt(3.0) / 2.0 * a * a);
    EXPECT_NEAR(static_cast<double>(m), std::max(4.0, expected), 1.0);
  }
}

TEST(Fence, AutomaticCountIn3DIsAtLeastFour) {
  EXPECT_EQ(fence_positions(3, 0.5, 0.99, 2.0, -1).size(), 12u);
}

}  // namespace
}  // namespace ftnav
