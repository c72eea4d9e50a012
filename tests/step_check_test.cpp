// Certified steps (include/ftnav/step_check.hpp). closest_approach against dense sampling of
// the segment p + s w, s in [0, 1], refined by golden-section search; find_step_violation
// against an all-pairs check of every (kinetic, any) pair on random steps, including agents
// that stay put, static agents, and pairs that start closer than d_c; find_obstacle_violation
// against verify's brute-force obstacle distance on a dense sampling of each motion.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "neighbors.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/scenario_io.hpp"
#include "verify_world.hpp"
#include "step_check.hpp"

namespace ftnav {
namespace {

double dist_at(const double* p, const double* w, int dim, double s) {
  double d2 = 0.0;
  for (int k = 0; k < dim; ++k) d2 += (p[k] + s * w[k]) * (p[k] + s * w[k]);
  return std::sqrt(d2);
}

// min over s in [0, 1] of ||p + s w|| by sampling 4001 points, then golden-section search in
// the bracket around the best sample (the distance is convex in s)
double sampled_min(const double* p, const double* w, int dim) {
  constexpr int kSamples = 4000;
  int best = 0;
  double best_d = dist_at(p, w, dim, 0.0);
  for (int q = 1; q <= kSamples; ++q) {
    const double d = dist_at(p, w, dim, static_cast<double>(q) / kSamples);
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  double lo = std::max(0, best - 1) / static_cast<double>(kSamples);
  double hi = std::min(kSamples, best + 1) / static_cast<double>(kSamples);
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 200; ++it) {
    const double a = hi - phi * (hi - lo), b = lo + phi * (hi - lo);
    if (dist_at(p, w, dim, a) < dist_at(p, w, dim, b)) hi = b;
    else lo = a;
  }
  return std::min({best_d, dist_at(p, w, dim, 0.5 * (lo + hi))});
}

TEST(ClosestApproach, MatchesDenseSamplingIn1To3Dimensions) {
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int interior = 0;
  for (int dim = 1; dim <= 3; ++dim)
    for (int rep = 0; rep < 2000; ++rep) {
      double p[3], w[3];
      const double wscale = std::pow(10.0, 4.0 * u(rng) - 2.0);  // |w| from 1e-2 to 1e2 of |p|
      for (int k = 0; k < dim; ++k) {
        p[k] = 3.0 * g(rng);
        w[k] = wscale * g(rng);
      }
      const double exact = closest_approach(p, w, dim), ref = sampled_min(p, w, dim);
      const double scale = 1.0 + dist_at(p, w, dim, 0.0) + dist_at(p, w, dim, 1.0);
      EXPECT_NEAR(exact, ref, 1e-9 * scale) << "dim " << dim << " rep " << rep;
      // the closed form is attained: never below the true minimum by more than rounding
      EXPECT_GE(exact, ref - 1e-12 * scale);
      interior += ref < std::min(dist_at(p, w, dim, 0.0), dist_at(p, w, dim, 1.0)) - 1e-6;
    }
  EXPECT_GT(interior, 500);  // many minima inside the step, not only at its ends
}

TEST(ClosestApproach, EdgeCases) {
  const double p[3] = {3.0, 4.0, 0.0}, zero[3] = {0.0, 0.0, 0.0};
  EXPECT_DOUBLE_EQ(closest_approach(p, zero, 3), 5.0);  // no relative motion
  const double away[3] = {3.0, 4.0, 0.0};
  EXPECT_DOUBLE_EQ(closest_approach(p, away, 3), 5.0);  // moving apart: the start
  const double through[3] = {-6.0, -8.0, 0.0};
  EXPECT_NEAR(closest_approach(p, through, 3), 0.0, 1e-15);  // passes through each other
  const double short_of[3] = {-1.5, -2.0, 0.0};
  EXPECT_NEAR(closest_approach(p, short_of, 3), 2.5, 1e-15);  // the end of the step
  const double past[3] = {-3.0, 0.0, 0.0};
  EXPECT_NEAR(closest_approach(p, past, 2), 4.0, 1e-15);  // perpendicular foot at s = 1: (0, 4)
  EXPECT_NEAR(closest_approach(zero, past, 2), 0.0, 0.0);
}

// --- find_step_violation against all pairs ---------------------------------------------------

struct StepWorld {
  Scenario s;
  std::vector<double> x, x_new;
};

// n kinetic agents and m static ones in a box of side `box`, d_c = 2; each kinetic agent moves
// by a random displacement of up to `reach` (a third of them stay put). Some pairs are placed
// closer than d_c on purpose.
StepWorld random_step(int dim, std::size_t n, std::size_t m, double box, double reach, bool close_pairs,
                      std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  StepWorld w;
  w.s.dimension = dim;
  w.s.params.d_c = 2.0;
  for (std::size_t i = 0; i < n * dim; ++i) w.x.push_back(box * u(rng));
  // a few pairs close together: agent i + 1 within 0.5..2.5 of agent i
  for (std::size_t i = 0; close_pairs && i + 1 < n; i += 5) {
    double dir[3] = {g(rng), g(rng), g(rng)}, nd = 0.0;
    for (int k = 0; k < dim; ++k) nd += dir[k] * dir[k];
    const double r = 0.5 + 2.0 * u(rng);
    for (int k = 0; k < dim; ++k) w.x[(i + 1) * dim + k] = w.x[i * dim + k] + r * dir[k] / std::sqrt(nd);
  }
  w.x_new = w.x;
  for (std::size_t i = 0; i < n; ++i) {
    if (u(rng) < 1.0 / 3.0) continue;
    for (int k = 0; k < dim; ++k) w.x_new[i * dim + k] += reach * u(rng) * g(rng);
  }
  for (std::size_t j = 0; j < m * dim; ++j) w.s.static_position.push_back(box * u(rng));
  w.s.static_radius.assign(m, 0.99);
  w.s.static_label.assign(m, "static");
  w.s.start = w.x;
  w.s.goal = w.x_new;
  return w;
}

struct PairCheck {
  bool violates;
  double closest, start;
};

// the pair (kinetic i, any j) over the step, by its own arithmetic: agent positions at s,
// subtracted, minimised over s by the closest_approach-free closed form of a quadratic
PairCheck check_pair(const StepWorld& w, std::size_t i, std::size_t j) {
  const int dim = w.s.dimension;
  const std::size_t n = w.s.N();
  const double* xj0 = j < n ? &w.x[j * dim] : &w.s.static_position[(j - n) * dim];
  const double* xj1 = j < n ? &w.x_new[j * dim] : xj0;
  // q(s) = |a + s c|^2 with a = x_i0 - x_j0, c = (x_i1 - x_j1) - a
  double aa = 0, ac = 0, cc = 0;
  for (int k = 0; k < dim; ++k) {
    const double a = w.x[i * dim + k] - xj0[k];
    const double c = (w.x_new[i * dim + k] - xj1[k]) - a;
    aa += a * a;
    ac += a * c;
    cc += c * c;
  }
  const double s = cc > 0 ? std::clamp(-ac / cc, 0.0, 1.0) : 0.0;
  const double closest = std::sqrt(std::max(0.0, aa + 2 * s * ac + s * s * cc));
  const double start = std::sqrt(aa);
  return {closest < std::min(w.s.params.d_c, start) * (1.0 - 1e-12), closest, start};
}

double moved(const StepWorld& w, std::size_t i) {
  const int dim = w.s.dimension;
  double l2 = 0;
  for (int k = 0; k < dim; ++k) l2 += (w.x_new[i * dim + k] - w.x[i * dim + k]) * (w.x_new[i * dim + k] - w.x[i * dim + k]);
  return l2;
}

TEST(FindStepViolation, MatchesAllPairsOnRandomSteps) {
  std::mt19937_64 rng(77);
  int with_violation = 0, without = 0, borderline = 0;
  StepCheckScratch scratch;
  for (int dim = 2; dim <= 3; ++dim)
    for (int rep = 0; rep < 100; ++rep) {
      const std::size_t n = 2 + rep % 30, m = rep % 4 == 0 ? 0 : rep % 9;
      const double box = 4.0 * std::pow(static_cast<double>(n + m), 1.0 / dim);
      const double reach = 0.05 + 2.0 * (rep % 5) / 4.0;
      StepWorld w = random_step(dim, n, m, box, reach, rep % 2 == 0, rng);
      SCOPED_TRACE(testing::Message() << "dim " << dim << " rep " << rep << " n " << n << " m " << m);
      // the reference: every pair (i, j), i kinetic; the owner of a violating pair is the
      // lower index when both move, else the one that moves (the order find_step_violation
      // searches in: lowest i first)
      std::size_t first_owner = SIZE_MAX;
      bool near_threshold = false;
      std::vector<std::vector<char>> bad(n, std::vector<char>(n + m, 0));
      std::vector<std::vector<double>> closest(n, std::vector<double>(n + m, 0.0));
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n + m; ++j) {
          if (j == i) continue;
          const PairCheck c = check_pair(w, i, j);
          bad[i][j] = c.violates;
          closest[i][j] = c.closest;
          near_threshold |= std::abs(c.closest - w.s.params.d_c) < 1e-9 ||
                            (c.start < w.s.params.d_c && c.closest < c.start && c.closest > c.start * (1 - 1e-9));
          if (!c.violates) continue;
          const bool i_moves = moved(w, i) > 0, j_moves = j < n && moved(w, j) > 0;
          const std::size_t owner = i_moves && j_moves ? std::min(i, j) : (i_moves ? i : j);
          first_owner = std::min(first_owner, owner);
        }
      if (near_threshold) {  // too close to d_c to call: not compared
        ++borderline;
        continue;
      }
      UniformGrid grid;
      grid.build(dim, w.x, w.s.static_position);
      PairViolation hit;
      const bool found = find_step_violation(w.s, grid, w.x, w.x_new, hit, scratch);
      ASSERT_EQ(found, first_owner != SIZE_MAX);
      // the plain overload agrees
      PairViolation hit2;
      EXPECT_EQ(find_step_violation(w.s, grid, w.x, w.x_new, hit2), found);
      // and so does the search that skips agents whose nearest (brute force) is far enough
      std::vector<double> nearest(n);
      for (std::size_t i = 0; i < n; ++i) nearest[i] = nearest_brute_force(dim, w.x, w.s.static_position, i).distance;
      PairViolation hit3;
      EXPECT_EQ(find_step_violation(w.s, grid, w.x, w.x_new, hit3, scratch, nearest), found);
      if (found) {
        EXPECT_EQ(hit3.i, hit2.i);
        EXPECT_EQ(hit3.j, hit2.j);
      }
      if (!found) {
        ++without;
        continue;
      }
      ++with_violation;
      EXPECT_EQ(hit.i, hit2.i);
      EXPECT_EQ(hit.j, hit2.j);
      ASSERT_LT(hit.i, n);
      ASSERT_LT(hit.j, n + m);
      EXPECT_TRUE(bad[hit.i][hit.j]) << "reported pair " << hit.i << ", " << hit.j << " does not violate";
      EXPECT_NEAR(hit.distance, closest[hit.i][hit.j], 1e-9 * (1.0 + closest[hit.i][hit.j]));
      EXPECT_EQ(hit.i, first_owner) << "not the violation of the lowest agent";
    }
  EXPECT_GT(with_violation, 50);
  EXPECT_GT(without, 15);
  EXPECT_LT(borderline, 5);
}

// Hand-made cases: a pair already closer than d_c that moves apart is no violation, one that
// gets closer still is; an agent that stays put next to a static agent is none; crossing paths
// that never meet at the same instant are none.
TEST(FindStepViolation, HandMadeCases) {
  auto run = [](std::vector<double> x, std::vector<double> x_new, std::vector<double> fixed, PairViolation& hit) {
    Scenario s;
    s.dimension = 2;
    s.params.d_c = 2.0;
    s.start = x;
    s.goal = x_new;
    s.static_position = fixed;
    s.static_radius.assign(fixed.size() / 2, 0.99);
    s.static_label.assign(fixed.size() / 2, "static");
    UniformGrid grid;
    grid.build(2, x, s.static_position);
    return find_step_violation(s, grid, x, x_new, hit);
  };
  PairViolation hit;
  // 1.5 apart, moving apart to 1.7: allowed
  EXPECT_FALSE(run({0, 0, 1.5, 0}, {-0.1, 0, 1.6, 0}, {}, hit));
  // 1.5 apart, to 1.4: a violation
  EXPECT_TRUE(run({0, 0, 1.5, 0}, {0.05, 0, 1.5, -0.05}, {}, hit));
  EXPECT_EQ(hit.i, 0u);
  EXPECT_EQ(hit.j, 1u);
  // head-on through each other: 0 at the middle of the step, though both ends are 10 apart
  EXPECT_TRUE(run({-5, 0, 5, 0}, {5, 0, -5, 0}, {}, hit));
  EXPECT_NEAR(hit.distance, 0.0, 1e-12);
  // agent 1 moves, agent 0 stays 1.0 from a static agent: no violation (0 does not move)
  EXPECT_FALSE(run({0, 0, 10, 0}, {0, 0, 10, 1}, {1, 0}, hit));
  // agent 1 passes within 1 of static agent 1 (index N + 1 = 3), agent 0 far away at rest
  EXPECT_TRUE(run({10, 10, -3, 1}, {10, 10, 3, 1}, {0, 20, 0, 0}, hit));
  EXPECT_EQ(hit.i, 1u);
  EXPECT_EQ(hit.j, 3u);
  EXPECT_NEAR(hit.distance, 1.0, 1e-12);
  // crossing paths at different times: 0 goes (-4,0)->(0,0), 1 goes (0,4)->(0,2.5) and never
  // comes within 2.5 of agent 0
  EXPECT_FALSE(run({-4, 0, 0, 4}, {0, 0, 0, 2.5}, {}, hit));
}

// agent i's motion from a to b in the world: the least clearance over 1001 samples, by verify's
// brute force (src/verify_world.cpp), not the map the check uses
double sampled_obstacle_clearance(const Scenario& s, std::size_t i, const double* a, const double* b) {
  double worst = 1e300;
  for (int q = 0; q <= 1000; ++q) {
    double x[3] = {0, 0, 0};
    for (int k = 0; k < s.dimension; ++k) x[k] = a[k] + (b[k] - a[k]) * q / 1000.0;
    worst = std::min(worst, verify_world::nearest_obstacle(s, x).distance - s.obstacle_clearance(i));
  }
  return worst;
}

TEST(FindObstacleViolation, MatchesDenseSamplingOnRandomSteps) {
  const Scenario s = scenario_from_json(nlohmann::json::parse(R"({
    "name": "w", "workspace": {"box": {"min": [-20, -20], "max": [20, 20]}},
    "obstacles": [{"polygon": [[0, 0], [6, 0], [6, 2], [2, 2], [2, 6], [0, 6]]}, {"segment": [[-10, -10], [-4, -6]]},
                  {"circle": {"center": [10, -8], "radius": 3}}, {"box": {"min": [-12, 5], "max": [-8, 9]}}],
    "agents": [{"start": [15, 15], "goal": [-15, -15]}, {"start": [-15, 15], "goal": [15, -15], "radius": 1.4}]
  })"),
                                        "test");
  const ObstacleMap map(s);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> pos(-19.0, 19.0), step(-3.0, 3.0);
  StepCheckScratch scratch;
  int hits = 0, misses = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<double> x(4), y(4);
    for (int k = 0; k < 4; ++k) x[k] = pos(rng);
    for (int k = 0; k < 4; ++k) y[k] = x[k] + step(rng);
    // only starts that keep their clearance: from there a step must keep it too
    const double c0 = sampled_obstacle_clearance(s, 0, &x[0], &x[0]), c1 = sampled_obstacle_clearance(s, 1, &x[2], &x[2]);
    if (c0 < 0.0 || c1 < 0.0) continue;
    const double m0 = sampled_obstacle_clearance(s, 0, &x[0], &y[0]), m1 = sampled_obstacle_clearance(s, 1, &x[2], &y[2]);
    PairViolation bad;
    const bool found = find_obstacle_violation(s, map, x, y, bad, scratch);
    const double worst = std::min(m0, m1);
    if (worst < -1e-2) {
      ASSERT_TRUE(found) << "trial " << trial << ": sampled clearance " << worst;
      EXPECT_TRUE(bad.obstacle);
      EXPECT_EQ(bad.i, m0 < 0.0 ? 0u : 1u);  // the lowest agent that violates
      ++hits;
    } else if (worst > 1e-2) {
      ASSERT_FALSE(found) << "trial " << trial << ": sampled clearance " << worst;
      ++misses;
    }
  }
  EXPECT_GT(hits, 100);
  EXPECT_GT(misses, 100);
}

}  // namespace
}  // namespace ftnav
