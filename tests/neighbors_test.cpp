// UniformGrid against the obvious all-pairs search (STYLE.md 7).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ftnav/generators.hpp"
#include "neighbors.hpp"

namespace ftnav {
namespace {

// n points; with `lattice` they sit on an integer lattice, so exact distance ties abound.
std::vector<double> points(int dim, std::size_t n, std::uint64_t seed, bool lattice, double spread) {
  Random rng(seed);
  std::vector<double> p(n * dim);
  for (double& c : p) c = lattice ? std::floor(rng.uniform() * 8.0) : spread * (2.0 * rng.uniform() - 1.0);
  return p;
}

class GridVsBruteForce : public ::testing::TestWithParam<std::tuple<int, bool>> {};

TEST_P(GridVsBruteForce, NearestAgreesBitForBit) {
  const auto [dim, lattice] = GetParam();
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const std::size_t na = 50 + 37 * seed, nb = 3 * seed;
    const auto a = points(dim, na, seed, lattice, 50.0);
    const auto b = points(dim, nb, seed + 1000, lattice, 80.0);
    UniformGrid grid;
    grid.build(dim, a, b);
    for (std::size_t i = 0; i < na + nb; ++i) {
      const Nearest g = grid.nearest(i), r = nearest_brute_force(dim, a, b, i);
      ASSERT_EQ(g.index, r.index) << "seed " << seed << " point " << i;
      ASSERT_EQ(g.distance, r.distance);
    }
  }
}

TEST_P(GridVsBruteForce, WithinRadiusFindsExactlyThePointsInside) {
  const auto [dim, lattice] = GetParam();
  const auto a = points(dim, 400, 7, lattice, 30.0);
  UniformGrid grid;
  grid.build(dim, a, {});
  for (std::size_t i = 0; i < 400; i += 7) {
    std::vector<std::size_t> found;
    grid.for_each_within(&a[i * dim], 3.0, [&](std::size_t j, double) { found.push_back(j); });
    std::sort(found.begin(), found.end());
    std::vector<std::size_t> expected;
    for (std::size_t j = 0; j < 400; ++j) {
      double d2 = 0;
      for (int k = 0; k < dim; ++k) d2 += (a[i * dim + k] - a[j * dim + k]) * (a[i * dim + k] - a[j * dim + k]);
      if (d2 <= 9.0) expected.push_back(j);
    }
    EXPECT_EQ(found, expected);
  }
}

// the hint (any other point: near, far, the answer itself, invalid) never changes the answer
TEST_P(GridVsBruteForce, HintedNearestAgreesBitForBit) {
  const auto [dim, lattice] = GetParam();
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const std::size_t na = 80 + 31 * seed, nb = 5 * seed, n = na + nb;
    const auto a = points(dim, na, seed + 50, lattice, 40.0);
    const auto b = points(dim, nb, seed + 2000, lattice, 60.0);
    UniformGrid grid;
    grid.build(dim, a, b);
    Random pick(seed);
    for (std::size_t i = 0; i < n; ++i) {
      const Nearest r = nearest_brute_force(dim, a, b, i);
      for (std::size_t hint : {static_cast<std::size_t>(pick.bits() % n), r.index, i, n + 3}) {
        const Nearest g = grid.nearest(i, hint);
        ASSERT_EQ(g.index, r.index) << "seed " << seed << " point " << i << " hint " << hint;
        ASSERT_EQ(g.distance, r.distance);
      }
    }
  }
}

// update() re-sorts the first set only: after it, every query answers as a fresh build with
// the same second set would, and as the brute force does. The second set is a ring (a fence)
// around the first or points mixed in with it; the first set changes size between updates.
TEST_P(GridVsBruteForce, UpdatedGridAgreesWithBruteForce) {
  const auto [dim, lattice] = GetParam();
  for (const bool fence : {true, false}) {
    std::vector<double> b;
    if (fence) {
      for (int k = 0; k < 60; ++k) {
        const double t = 2.0 * M_PI * k / 60.0;
        b.push_back(60.0 * std::cos(t));
        b.push_back(60.0 * std::sin(t));
        if (dim == 3) b.push_back(k % 2 ? 5.0 : -5.0);
      }
    } else {
      b = points(dim, 40, 99, lattice, 30.0);
    }
    const std::size_t nb = b.size() / dim;
    UniformGrid grid;
    grid.build(dim, points(dim, 10, 1, lattice, 30.0), b);
    for (std::uint64_t seed = 2; seed <= 7; ++seed) {
      const std::size_t na = 1 + 41 * (seed % 4);
      const auto a = points(dim, na, seed, lattice, 30.0);
      grid.update(a);
      ASSERT_EQ(grid.size(), na + nb);
      Random pick(seed);
      for (std::size_t i = 0; i < na + nb; ++i) {
        const Nearest r = nearest_brute_force(dim, a, b, i);
        const std::size_t hint = static_cast<std::size_t>(pick.bits() % (na + nb));
        for (const Nearest g : {grid.nearest(i), grid.nearest(i, hint), grid.nearest(i, r.index)}) {
          ASSERT_EQ(g.index, r.index) << "fence " << fence << " seed " << seed << " point " << i;
          ASSERT_EQ(g.distance, r.distance);
        }
      }
      for (std::size_t i = 0; i < na; ++i) {
        std::vector<std::size_t> found, expected;
        grid.for_each_within(&a[i * dim], 12.0, [&](std::size_t j, double) { found.push_back(j); });
        std::sort(found.begin(), found.end());
        for (std::size_t j = 0; j < na + nb; ++j) {
          const double* q = j < na ? &a[j * dim] : &b[(j - na) * dim];
          double d2 = 0;
          for (int k = 0; k < dim; ++k) d2 += (a[i * dim + k] - q[k]) * (a[i * dim + k] - q[k]);
          if (d2 <= 144.0) expected.push_back(j);
        }
        ASSERT_EQ(found, expected) << "fence " << fence << " seed " << seed << " point " << i;
      }
    }
  }
}

// Crowded layouts, which the grid indexes in a sparse layer (finer cells, only the occupied
// ones stored): points on a jittered ring (a circle; a closed saddle curve in 3D), on the integer points
// of a square's (cube's) edges with many exact ties, and in tight clusters far apart with a
// few far outliers (whose ring search gives up on the fine cells and scans the layer).
enum class Crowd { kRing, kBoundaryLattice, kClusters };

std::vector<double> crowded(int dim, std::size_t n, Crowd layout, std::uint64_t seed) {
  Random rng(seed);
  std::vector<double> p;
  for (std::size_t i = 0; i < n; ++i) {
    double x[3] = {0, 0, 0};
    if (layout == Crowd::kRing) {
      const double t = 2.0 * M_PI * rng.uniform();
      x[0] = 500.0 * std::cos(t);
      x[1] = 500.0 * std::sin(t);
      x[2] = 300.0 * std::sin(2.0 * t);  // in 3D a saddle-shaped closed curve
      for (int k = 0; k < dim; ++k) x[k] += 0.5 * (rng.uniform() - 0.5);
    } else if (layout == Crowd::kBoundaryLattice) {
      // integer points of the box [0, 60]^dim with all coordinates but one at 0 or 60
      const int free_axis = static_cast<int>(rng.bits() % dim);
      for (int k = 0; k < dim; ++k) x[k] = k == free_axis ? std::floor(rng.uniform() * 61.0) : (rng.bits() % 2 ? 60.0 : 0.0);
    } else {
      const double centre = 1000.0 * static_cast<double>(rng.bits() % 3);
      const bool outlier = i % 97 == 5;
      for (int k = 0; k < dim; ++k) x[k] = (k == 0 ? centre : 0.0) + (outlier ? 3000.0 : 1.0) * (2.0 * rng.uniform() - 1.0);
    }
    p.insert(p.end(), x, x + dim);
  }
  return p;
}

class CrowdedGridVsBruteForce : public ::testing::TestWithParam<std::tuple<int, Crowd>> {};

TEST_P(CrowdedGridVsBruteForce, SparseLayerAnswersAsTheBruteForce) {
  const auto [dim, layout] = GetParam();
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const std::size_t na = 1500 + 500 * seed, nb = 1200 + 300 * seed;
    const auto a = crowded(dim, na, layout, seed), b = crowded(dim, nb, layout, seed + 100);
    const std::size_t n = na + nb;
    UniformGrid grid;
    grid.build(dim, a, b);
    ASSERT_TRUE(grid.sparse(true)) << "seed " << seed;
    ASSERT_FALSE(grid.sparse(false)) << "seed " << seed;  // the static set stays dense
    Random pick(seed);
    for (std::size_t i = 0; i < n; i += 3) {
      const Nearest r = nearest_brute_force(dim, a, b, i);
      for (const Nearest g : {grid.nearest(i), grid.nearest(i, static_cast<std::size_t>(pick.bits() % n)),
                              grid.nearest(i, r.index)}) {
        ASSERT_EQ(g.index, r.index) << "seed " << seed << " point " << i;
        ASSERT_EQ(g.distance, r.distance);
      }
    }
    // every point within a radius, each once; and the update of the first set alone agrees
    const double radius = layout == Crowd::kClusters ? 0.3 : 6.0;
    for (int pass = 0; pass < 2; ++pass) {
      for (std::size_t i = 0; i < na; i += 5) {
        std::vector<std::size_t> found, expected;
        grid.for_each_within(&a[i * dim], radius, [&](std::size_t j, double) { found.push_back(j); });
        std::sort(found.begin(), found.end());
        for (std::size_t j = 0; j < n; ++j) {
          const double* q = j < na ? &a[j * dim] : &b[(j - na) * dim];
          double d2 = 0;
          for (int k = 0; k < dim; ++k) d2 += (a[i * dim + k] - q[k]) * (a[i * dim + k] - q[k]);
          if (d2 <= radius * radius) expected.push_back(j);
        }
        ASSERT_EQ(found, expected) << "seed " << seed << " point " << i << " pass " << pass;
      }
      grid.update(a);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(TwoAndThreeD, CrowdedGridVsBruteForce,
                         ::testing::Combine(::testing::Values(2, 3),
                                            ::testing::Values(Crowd::kRing, Crowd::kBoundaryLattice, Crowd::kClusters)));

// A uniform spread stays dense (the layout every result so far was computed with).
TEST(UniformGrid, UniformPointsStayDense) {
  for (int dim = 2; dim <= 3; ++dim) {
    UniformGrid grid;
    grid.build(dim, points(dim, 5000, 3, false, 100.0), points(dim, 300, 4, false, 100.0));
    EXPECT_FALSE(grid.sparse(true));
    EXPECT_FALSE(grid.sparse(false));
  }
}

INSTANTIATE_TEST_SUITE_P(TwoAndThreeD, GridVsBruteForce,
                         ::testing::Combine(::testing::Values(2, 3), ::testing::Bool()));

TEST(UniformGrid, DuplicatePointsTieToTheLowestIndex) {
  const std::vector<double> a = {1, 1, 1, 1, 1, 1, 5, 5};
  UniformGrid grid;
  grid.build(2, a, {});
  EXPECT_EQ(grid.nearest(2).index, 0u);
  EXPECT_EQ(grid.nearest(0).index, 1u);
  EXPECT_EQ(grid.nearest(3).distance, std::sqrt(32.0));
}

}  // namespace
}  // namespace ftnav
