// The scenario generators (src/generators.cpp):
//  - generate_random: the same seed gives the same bits, another seed other agents; every
//    start and goal lies in the ball of radius R - d_c - r (clear of the fence), and the rule
//    of the placement holds for every pair, by brute force: starts more than d_c from each
//    other and from every static agent, goals likewise; too crowded a workspace is refused;
//    the points are spread over the whole ball (E ||p||^2 of the uniform ball); 2D and 3D;
//  - generate_circle: points on the circle/sphere of the radius given, each going to its
//    antipode;
//  - Random: std::mt19937_64 bit for bit, and uniform() from its top 53 bits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "ftnav/generators.hpp"
#include "ftnav/scenario.hpp"

namespace ftnav {
namespace {

// A scenario of R, d_c, r without agents, with a few static agents inside (not a fence:
// they are where the generator must keep away from).
Scenario empty_scenario(int dim, double R, std::uint64_t seed, bool statics = true) {
  Scenario s;
  s.dimension = dim;
  s.R = R;
  s.seed = seed;
  s.params.r = 0.99;
  s.params.d_c = 2.0;
  if (statics) {
    const double pts[4][3] = {{0, 0, 0}, {10, 3, -2}, {-7, -7, 4}, {4, -12, 1}};
    for (const auto& p : pts) {
      s.static_position.insert(s.static_position.end(), p, p + dim);
      s.static_radius.push_back(1.5);
      s.static_label.push_back("rock");
    }
  }
  return s;
}

double dist2(const double* a, const double* b, int dim) {
  double d2 = 0.0;
  for (int k = 0; k < dim; ++k) d2 += (a[k] - b[k]) * (a[k] - b[k]);
  return d2;
}

// The rule of generate_random for one set of points (the starts or the goals), checked over
// every pair.
void expect_placement_rule(const Scenario& s, const std::vector<double>& pts, const char* what) {
  SCOPED_TRACE(what);
  const int dim = s.dimension;
  const std::size_t n = pts.size() / dim;
  const double d_c = s.params.d_c, inner = s.R - d_c - s.params.r;
  std::size_t bad_inside = 0, bad_pairs = 0, bad_static = 0;
  for (std::size_t i = 0; i < n; ++i) {
    double r2 = 0.0;
    for (int k = 0; k < dim; ++k) r2 += pts[i * dim + k] * pts[i * dim + k];
    bad_inside += !(r2 < inner * inner);
    for (std::size_t j = i + 1; j < n; ++j) bad_pairs += !(dist2(&pts[i * dim], &pts[j * dim], dim) > d_c * d_c);
    for (std::size_t m = 0; m < s.M(); ++m)
      bad_static += !(dist2(&pts[i * dim], &s.static_position[m * dim], dim) > d_c * d_c);
  }
  EXPECT_EQ(bad_inside, 0u) << "points outside the ball of radius R - d_c - r";
  EXPECT_EQ(bad_pairs, 0u) << "pairs not more than d_c apart";
  EXPECT_EQ(bad_static, 0u) << "points not more than d_c from a static agent";
}

TEST(GenerateRandom, PlacementRuleHoldsForEveryPair) {
  for (const int dim : {2, 3}) {
    for (const std::uint64_t seed : {1u, 2u, 77u}) {
      SCOPED_TRACE(testing::Message() << dim << "D seed " << seed);
      // crowded enough that rejections happen often: 300 agents of d_c = 2 in R = 30 (2D)
      Scenario s = empty_scenario(dim, dim == 2 ? 30.0 : 14.0, seed);
      ASSERT_TRUE(generate_random(s, 300));
      ASSERT_EQ(s.start.size(), 300u * dim);
      ASSERT_EQ(s.goal.size(), 300u * dim);
      expect_placement_rule(s, s.start, "starts");
      expect_placement_rule(s, s.goal, "goals");
    }
  }
}

TEST(GenerateRandom, SameSeedSameScenarioOtherSeedOther) {
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    Scenario a = empty_scenario(dim, 40.0, 5), b = empty_scenario(dim, 40.0, 5), c = empty_scenario(dim, 40.0, 6);
    ASSERT_TRUE(generate_random(a, 50));
    ASSERT_TRUE(generate_random(b, 50));
    ASSERT_TRUE(generate_random(c, 50));
    EXPECT_EQ(a.start, b.start);  // bit for bit
    EXPECT_EQ(a.goal, b.goal);
    std::size_t same = 0;
    for (std::size_t k = 0; k < a.start.size(); ++k) same += a.start[k] == c.start[k];
    EXPECT_EQ(same, 0u) << "seeds 5 and 6 share coordinates";
    EXPECT_NE(a.goal, c.goal);
    // starts and goals are different draws
    EXPECT_NE(a.start, a.goal);
  }
}

// The points fill the ball: for the uniform ball of radius rho in n dimensions
// E ||p||^2 = n / (n + 2) rho^2 (1/2 in 2D, 3/5 in 3D). Sparse (2000 agents in R = 400, 2D) so
// that the rejections hardly bias it; a sampler over the square, or of the wrong radius, is far off.
TEST(GenerateRandom, PointsAreSpreadOverTheWholeBall) {
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    Scenario s = empty_scenario(dim, dim == 2 ? 400.0 : 150.0, 11, false);
    ASSERT_TRUE(generate_random(s, 2000));
    const double inner = s.R - s.params.d_c - s.params.r;
    double mean = 0.0, max_r = 0.0;
    for (std::size_t i = 0; i < 2000; ++i) {
      double r2 = 0.0;
      for (int k = 0; k < dim; ++k) r2 += s.start[i * dim + k] * s.start[i * dim + k];
      mean += r2 / (inner * inner) / 2000.0;
      max_r = std::max(max_r, std::sqrt(r2));
    }
    EXPECT_NEAR(mean, dim / (dim + 2.0), 0.03);
    EXPECT_GT(max_r, 0.98 * inner);  // the edge of the ball is reached
    // every octant (quadrant) is used about equally: the signs of the coordinates are fair
    std::vector<int> per(1 << dim, 0);
    for (std::size_t i = 0; i < 2000; ++i) {
      int o = 0;
      for (int k = 0; k < dim; ++k) o |= (s.start[i * dim + k] > 0) << k;
      ++per[o];
    }
    for (int o = 0; o < (1 << dim); ++o) EXPECT_NEAR(per[o], 2000.0 / (1 << dim), 0.25 * 2000.0 / (1 << dim)) << o;
  }
}

TEST(GenerateRandom, RefusesACrowdedWorkspace) {
  // 200 disks of diameter d_c = 2 cannot fit in a disk of radius R - d_c - r = 7
  Scenario crowded = empty_scenario(2, 10.0, 1, false);
  EXPECT_FALSE(generate_random(crowded, 200));
  // no room at all: R < d_c + r
  Scenario tiny = empty_scenario(2, 2.5, 1, false);
  EXPECT_FALSE(generate_random(tiny, 1));
  Scenario small = empty_scenario(3, 3.5, 1, false);  // a ball of radius 0.51: one agent fits
  EXPECT_TRUE(generate_random(small, 1));
}

TEST(GenerateCircle, AgentsOnTheCircleGoToTheirAntipodes) {
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    Scenario s = empty_scenario(dim, 100.0, 1, false);
    const std::size_t n = 24;
    generate_circle(s, n, 40.0);
    ASSERT_EQ(s.start.size(), n * dim);
    for (std::size_t i = 0; i < n; ++i) {
      double r2 = 0.0;
      for (int k = 0; k < dim; ++k) {
        r2 += s.start[i * dim + k] * s.start[i * dim + k];
        EXPECT_EQ(s.goal[i * dim + k], -s.start[i * dim + k]);
      }
      EXPECT_NEAR(std::sqrt(r2), 40.0, 1e-12 * 40.0);
      if (dim == 2) {  // at the angle 2 pi i / n
        const double theta = 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n);
        EXPECT_NEAR(s.start[2 * i], 40.0 * std::cos(theta), 1e-12 * 40.0);
        EXPECT_NEAR(s.start[2 * i + 1], 40.0 * std::sin(theta), 1e-12 * 40.0);
      }
    }
    // evenly spread: every agent's nearest neighbour at about the same distance
    std::vector<double> nn(n, INFINITY);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        if (i != j) nn[i] = std::min(nn[i], std::sqrt(dist2(&s.start[i * dim], &s.start[j * dim], dim)));
    const double lo = *std::min_element(nn.begin(), nn.end()), hi = *std::max_element(nn.begin(), nn.end());
    if (dim == 2) {
      EXPECT_NEAR(lo, 2.0 * 40.0 * std::sin(std::numbers::pi / n), 1e-9);
    }
    EXPECT_LT(hi / lo, dim == 2 ? 1.0 + 1e-9 : 2.0);
  }
}

TEST(Random, IsMersenneTwister64BitForBit) {
  Random r(12345);
  std::mt19937_64 reference(12345);
  for (int k = 0; k < 1000; ++k) ASSERT_EQ(r.bits(), reference());
  // the standard fixes the 10000th output of the default-seeded engine (seed 5489)
  Random d(5489);
  std::uint64_t x = 0;
  for (int k = 0; k < 10000; ++k) x = d.bits();
  EXPECT_EQ(x, 9981545732273789042ull);
}

TEST(Random, UniformIsTheTop53BitsOverTwoToThe53) {
  Random r(99), same(99);
  for (int k = 0; k < 1000; ++k) {
    const double u = r.uniform();
    const std::uint64_t b = same.bits();
    ASSERT_EQ(u, std::ldexp(static_cast<double>(b >> 11), -53));
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
}

}  // namespace
}  // namespace ftnav
