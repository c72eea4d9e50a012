// ORCA (src/controllers/orca*.cpp): the half-spaces against a brute-force velocity obstacle,
// the linear programs against brute-force enumeration, the controller in runs, its velocities
// against RVO2's restated (agents; obstacles: solvers/orca_obstacles.cpp), runs with obstacles.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "solvers/orca_lp.hpp"  // private to the library: tested directly
#include "solvers/orca_obstacles.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/controller.hpp"
#include "ftnav/error.hpp"
#include "ftnav/generators.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "controller_test_util.hpp"

namespace ftnav {
namespace {

using orca::HalfSpace;

template <int D>
Vec<D> uniform_in_ball(Random& rng, double radius) {
  for (;;) {
    Vec<D> p;
    for (int k = 0; k < D; ++k) p[k] = 2.0 * rng.uniform() - 1.0;
    if (p.squaredNorm() <= 1.0) return radius * p;
  }
}

template <int D>
Vec<D> unit_vector(Random& rng) {
  for (;;) {
    const Vec<D> p = uniform_in_ball<D>(rng, 1.0);
    if (p.norm() > 0.1) return p.normalized();
  }
}

// --- brute force: the nearest feasible velocity by enumerating every candidate ---------------
//
// The feasible set F = ball ∩ half-spaces is convex, so the point of F nearest to v_pref is
// v_pref itself, or the nearest point of one of F's faces in its relative interior: the foot
// of v_pref on a plane/line, on a line where two planes meet, a vertex where D planes meet,
// the radial projection on the sphere, the nearest point of a circle where a plane meets the
// sphere, or a point where a line meets the sphere. Every candidate is tested for feasibility
// and the nearest feasible one kept: no incremental reasoning, no ordering.

template <int D>
bool feasible(const std::vector<HalfSpace<D>>& h, double s, const Vec<D>& v, double tol) {
  if (v.norm() > s + tol) return false;
  for (const auto& c : h)
    if (orca::violation(c, v) > tol) return false;
  return true;
}

template <int D>
std::optional<Vec<D>> brute_force_nearest(const std::vector<HalfSpace<D>>& h, double s,
                                          const Vec<D>& v_pref, double tol) {
  std::vector<Vec<D>> cand;
  cand.push_back(v_pref);
  if (v_pref.norm() > 0) cand.push_back(s * v_pref.normalized());
  // points where a line {q + t e} (e unit) meets the sphere, and v_pref's foot on it
  auto line_candidates = [&](const Vec<D>& q, const Vec<D>& e) {
    cand.push_back(q + e.dot(v_pref - q) * e);
    const double qe = q.dot(e), disc = qe * qe + s * s - q.squaredNorm();
    if (disc >= 0) {
      cand.push_back(q + (-qe + std::sqrt(disc)) * e);
      cand.push_back(q + (-qe - std::sqrt(disc)) * e);
    }
  };
  const std::size_t m = h.size();
  for (std::size_t i = 0; i < m; ++i) {
    cand.push_back(v_pref + orca::violation(h[i], v_pref) * h[i].n);  // foot on the boundary
    if constexpr (D == 2) {
      line_candidates(Vec<2>(h[i].b * h[i].n), Vec<2>(-h[i].n.y(), h[i].n.x()));
    } else {
      // nearest point of the circle where the plane meets the sphere
      const Vec<3> c = h[i].b * h[i].n, foot = v_pref + orca::violation(h[i], v_pref) * h[i].n;
      const double rho2 = s * s - h[i].b * h[i].b;
      if (rho2 >= 0 && (foot - c).norm() > 1e-12)
        cand.push_back(c + std::sqrt(rho2) * (foot - c).normalized());
    }
    for (std::size_t j = i + 1; j < m; ++j) {
      if constexpr (D == 2) {
        Eigen::Matrix2d A;
        A << h[i].n.transpose(), h[j].n.transpose();
        if (std::abs(A.determinant()) > 1e-12) cand.push_back(A.inverse() * Vec<2>(h[i].b, h[j].b));
      } else {
        const Vec<3> e = h[i].n.cross(h[j].n);
        if (e.norm() < 1e-12) continue;
        // a point of the line: least-norm solution of the two plane equations
        Eigen::Matrix<double, 2, 3> A;
        A << h[i].n.transpose(), h[j].n.transpose();
        const Vec<3> q = A.transpose() * (A * A.transpose()).inverse() * Eigen::Vector2d(h[i].b, h[j].b);
        line_candidates(q, e.normalized());
        for (std::size_t k = j + 1; k < m; ++k) {
          Eigen::Matrix3d B;
          B << h[i].n.transpose(), h[j].n.transpose(), h[k].n.transpose();
          if (std::abs(B.determinant()) > 1e-12) cand.push_back(B.inverse() * Vec<3>(h[i].b, h[j].b, h[k].b));
        }
      }
    }
  }
  std::optional<Vec<D>> best;
  for (const auto& c : cand)
    if (feasible(h, s, c, tol) && (!best || (c - v_pref).norm() < (*best - v_pref).norm())) best = c;
  return best;
}

// Random constraints in the shape ORCA makes: unit normals, offsets around the speed limit.
template <int D>
std::vector<HalfSpace<D>> random_half_spaces(Random& rng, std::size_t m, double s, double b_lo,
                                             double b_hi) {
  std::vector<HalfSpace<D>> h;
  for (std::size_t i = 0; i < m; ++i) h.push_back({unit_vector<D>(rng), b_lo + (b_hi - b_lo) * rng.uniform()});
  (void)s;
  return h;
}

template <int D>
void check_nearest_velocity(std::uint64_t seed) {
  Random rng(seed);
  const double s = 2.0;  // max_speed [m/s]
  int solved = 0, infeasible = 0, ambiguous = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t m = 1 + rng.bits() % 10;
    const auto h = random_half_spaces<D>(rng, m, s, -1.5 * s, 0.9 * s);
    const Vec<D> v_pref = uniform_in_ball<D>(rng, 1.5 * s);
    const auto tight = brute_force_nearest<D>(h, s, v_pref, 1e-9);
    const auto loose = brute_force_nearest<D>(h, s, v_pref, 1e-6);
    if (tight.has_value() != loose.has_value()) {  // feasibility decided by rounding: skip
      ++ambiguous;
      continue;
    }
    Vec<D> v;
    const std::size_t k = orca::nearest_velocity<D>(h, s, v_pref, v);
    if (tight) {
      ++solved;
      ASSERT_EQ(k, m) << "trial " << trial << ": reported infeasible, brute force found a velocity";
      ASSERT_TRUE(feasible(h, s, v, 1e-9)) << "trial " << trial;
      // a second, cruder reference: no feasible sample of the ball is nearer v_pref than v
      for (int sample = 0; sample < 50; ++sample) {
        const Vec<D> w = uniform_in_ball<D>(rng, s);
        if (feasible(h, s, w, 0.0)) {
          ASSERT_GE((w - v_pref).norm(), (v - v_pref).norm() - 1e-9) << "trial " << trial;
        }
      }
      ASSERT_NEAR((v - v_pref).norm(), (*tight - v_pref).norm(), 1e-8) << "trial " << trial;
    } else {
      ++infeasible;
      ASSERT_LT(k, m) << "trial " << trial << ": reported feasible, brute force found none";
      // k is the first half-space that makes it infeasible; v the optimum before it
      const std::vector<HalfSpace<D>> before(h.begin(), h.begin() + k), upto(h.begin(), h.begin() + k + 1);
      ASSERT_FALSE(brute_force_nearest<D>(upto, s, v_pref, 1e-9).has_value()) << "trial " << trial;
      const auto prefix = brute_force_nearest<D>(before, s, v_pref, 1e-9);
      ASSERT_TRUE(prefix.has_value()) << "trial " << trial;
      ASSERT_TRUE(feasible(before, s, v, 1e-9)) << "trial " << trial;
      ASSERT_NEAR((v - v_pref).norm(), (*prefix - v_pref).norm(), 1e-8) << "trial " << trial;
    }
  }
  // both outcomes must be exercised for the comparison to mean anything
  std::cout << "solved " << solved << " infeasible " << infeasible << " ambiguous " << ambiguous << "\n";
  EXPECT_GT(solved, 400);
  EXPECT_GT(infeasible, 400);
  EXPECT_LT(ambiguous, 20);
}

TEST(OrcaLp, NearestVelocity2DAgreesWithBruteForce) { check_nearest_velocity<2>(11); }
TEST(OrcaLp, NearestVelocity3DAgreesWithBruteForce) { check_nearest_velocity<3>(12); }

// --- brute force: the least-violation program by bisection on the violation -----------------
//
// min_v max(0, max_soft violation) over the ball and the hard half-spaces: the smallest d for
// which {hard} ∪ {n_i . v >= b_i - d : soft i} meets the ball; each test by the enumeration above.
template <int D>
double brute_force_least_violation(const std::vector<HalfSpace<D>>& h, std::size_t hard, double s) {
  auto meets = [&](double d) {
    std::vector<HalfSpace<D>> relaxed = h;
    for (std::size_t i = hard; i < relaxed.size(); ++i) relaxed[i].b -= d;
    return brute_force_nearest<D>(relaxed, s, Vec<D>::Zero(), 1e-10).has_value();
  };
  double lo = 0.0, hi = 0.0;
  for (const auto& c : h) hi = std::max(hi, c.b + s);  // no velocity in the ball violates more
  if (meets(0.0)) return 0.0;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (meets(mid) ? hi : lo) = mid;
  }
  return hi;
}

template <int D>
double largest_soft_violation(const std::vector<HalfSpace<D>>& h, std::size_t hard, const Vec<D>& v) {
  double worst = 0.0;
  for (std::size_t i = hard; i < h.size(); ++i) worst = std::max(worst, orca::violation(h[i], v));
  return worst;
}

template <int D>
void check_least_violation(std::uint64_t seed, int trials) {
  Random rng(seed);
  const double s = 2.0;
  int checked = 0, all_soft = 0;
  for (int trial = 0; trial < trials; ++trial) {
    // obstacles: half-spaces that keep v = 0 (b <= 0), as a static disk's does until it overlaps
    // (every fifth trial one with b > s: the obstacles alone are then infeasible too)
    const std::size_t hard = rng.bits() % 4;
    std::vector<HalfSpace<D>> h;
    for (std::size_t i = 0; i < hard; ++i) h.push_back({unit_vector<D>(rng), -s * rng.uniform()});
    const bool overlap = hard > 0 && trial % 5 == 0;
    if (overlap) h[0].b = s * (1.0 + rng.uniform());
    const auto soft = random_half_spaces<D>(rng, 2 + rng.bits() % 9, s, -0.5 * s, 1.5 * s);
    h.insert(h.end(), soft.begin(), soft.end());
    const Vec<D> v_pref = uniform_in_ball<D>(rng, 1.5 * s);

    Vec<D> v;
    const orca::Outcome outcome = orca::orca_velocity<D>(h, hard, s, v_pref, v);
    if (outcome == orca::Outcome::feasible) {
      ASSERT_FALSE(overlap) << "trial " << trial << ": an obstacle beyond the speed limit was met";
      continue;
    }
    ++checked;
    ASSERT_LE(v.norm(), s + 1e-9) << "trial " << trial;
    if (overlap) {
      // the obstacles cannot all be met (one needs n . v > s): every half-space is relaxed
      ++all_soft;
      ASSERT_EQ(outcome, orca::Outcome::all_soft) << "trial " << trial;
      ASSERT_NEAR(largest_soft_violation<D>(h, 0, v), brute_force_least_violation<D>(h, 0, s), 1e-7)
          << "trial " << trial;
    } else {
      // obstacles that keep v = 0 stay hard, the others are relaxed
      ASSERT_EQ(outcome, orca::Outcome::least_violation) << "trial " << trial;
      for (std::size_t i = 0; i < hard; ++i) ASSERT_LE(orca::violation(h[i], v), 1e-9) << "trial " << trial;
      ASSERT_NEAR(largest_soft_violation<D>(h, hard, v), brute_force_least_violation<D>(h, hard, s), 1e-7)
          << "trial " << trial;
    }
  }
  std::cout << "checked " << checked << " all_soft " << all_soft << "\n";
  EXPECT_GT(checked, trials / 3);
  EXPECT_GT(all_soft, trials / 50);
}

TEST(OrcaLp, LeastViolation2DAgreesWithBruteForce) { check_least_violation<2>(21, 1500); }
TEST(OrcaLp, LeastViolation3DAgreesWithBruteForce) { check_least_violation<3>(22, 600); }

// --- the ORCA half-space against the velocity obstacle by its definition ---------------------
//
// VO = { v : exists t in [0, tau] with ||t v - p|| < R } (tau -> time_step and only the
// cut-off disk when already overlapping). With v_opt = 0 and responsibility 1 the half-space's
// boundary passes through q = rel_vel + u, which must be on VO's boundary with n its outward
// normal, and no point of VO's boundary may be nearer rel_vel than q.
template <int D>
bool in_vo(const Vec<D>& v, const Vec<D>& p, double R, double tau) {
  const double v2 = v.squaredNorm();
  const double t = v2 > 0 ? std::clamp(v.dot(p) / v2, 0.0, tau) : 0.0;
  return (t * v - p).norm() < R;
}

template <int D>
void check_half_space(std::uint64_t seed) {
  Random rng(seed);
  const double tau = 10.0, dt = 0.25;
  int inside = 0, outside = 0, overlapping = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const double R = 3.0;
    const bool overlap = trial % 8 == 0;
    const Vec<D> p = unit_vector<D>(rng) * (overlap ? R * (0.2 + 0.7 * rng.uniform()) : R * (1.01 + 10 * rng.uniform()));
    const Vec<D> rel_vel = uniform_in_ball<D>(rng, 4.0);
    const HalfSpace<D> h = orca::orca_half_space<D>(p, rel_vel, R, tau, dt, 1.0, Vec<D>::Zero());
    ASSERT_NEAR(h.n.norm(), 1.0, 1e-12);
    // the effective obstacle: the truncated cone, or the one-step disk when overlapping
    auto vo = [&](const Vec<D>& v) {
      return overlap ? (v - p / dt).norm() < R / dt : in_vo<D>(v, p, R, tau);
    };
    const Vec<D> q = rel_vel + h.b * h.n;  // u = b n
    const double eps = 1e-7;
    ASSERT_TRUE(vo(q - eps * h.n)) << "trial " << trial << ": just inside q is not in VO";
    ASSERT_FALSE(vo(q + eps * h.n)) << "trial " << trial << ": just outside q is in VO";
    // u = b n is the shortest way out (or in): the open ball of radius |b| is all on one side
    const bool was_in = vo(rel_vel);
    (was_in ? inside : outside)++;
    overlapping += overlap;
    ASSERT_EQ(was_in, h.b > 0) << "trial " << trial;
    for (int k = 0; k < 3000; ++k) {
      const Vec<D> w = rel_vel + uniform_in_ball<D>(rng, (1.0 - 1e-6) * std::abs(h.b));
      ASSERT_EQ(vo(w), was_in) << "trial " << trial << ": a nearer boundary point";
    }
  }
  EXPECT_GT(inside, 50);
  EXPECT_GT(outside, 50);
  EXPECT_GT(overlapping, 20);
}

TEST(OrcaHalfSpace, TwoDMatchesTheVelocityObstacle) { check_half_space<2>(31); }
TEST(OrcaHalfSpace, ThreeDMatchesTheVelocityObstacle) { check_half_space<3>(32); }

TEST(OrcaHalfSpace, ThreeDInThePlaneIsTwoD) {
  Random rng(33);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec<2> p = unit_vector<2>(rng) * (3.0 + 20 * rng.uniform()), v = uniform_in_ball<2>(rng, 4.0),
                 vo = uniform_in_ball<2>(rng, 2.0);
    const auto h2 = orca::orca_half_space<2>(p, v, 3.0, 10.0, 0.25, 0.5, vo);
    const auto h3 = orca::orca_half_space<3>(Vec<3>(p.x(), p.y(), 0), Vec<3>(v.x(), v.y(), 0), 3.0, 10.0,
                                              0.25, 0.5, Vec<3>(vo.x(), vo.y(), 0));
    EXPECT_NEAR(h3.n.z(), 0.0, 1e-15);
    EXPECT_NEAR((h3.n.head<2>() - h2.n).norm(), 0.0, 1e-12);
    EXPECT_NEAR(h3.b, h2.b, 1e-12);
  }
}

// --- runs ------------------------------------------------------------------------------------

Summary run(nlohmann::json doc, const std::string& source = "test") {
  Scenario s = scenario_from_json(doc, source);
  Simulation sim(s, "orca");
  sim.run();
  const Summary out = sim.summary();
  std::cout << "  " << out.scenario << ": " << out.arrived << "/" << out.agents << " arrived, collisions "
            << out.counters.collisions << ", safety violations " << out.counters.safety_violations
            << ", min distance " << out.min_distance << " m, makespan " << out.makespan
            << " s, steps " << out.steps << ", wall " << out.wall_seconds << " s, "
            << out.agent_steps_per_second << " agent-steps/s\n";
  return out;
}

TEST(Orca, TwoAgentsHeadOnPassWithoutCollision) {
  for (int dim : {2, 3}) {
    nlohmann::json a = nlohmann::json::array({-10.0, 0.0}), b = nlohmann::json::array({10.0, 0.0});
    if (dim == 3) a.push_back(0.0), b.push_back(0.0);
    const nlohmann::json doc = {{"name", "head-on-" + std::to_string(dim) + "d"}, {"dimension", dim},
                                {"R", 30.0}, {"r", 0.5}, {"d_c", 1.2}, {"dt", 0.05}, {"t_end", 60.0},
                                {"goal_tolerance", 1e-3}, {"fence", false},
                                {"agents", {{{"start", a}, {"goal", b}}, {{"start", b}, {"goal", a}}}}};
    const Summary s = run(doc);
    EXPECT_TRUE(s.all_arrived) << dim << "D";
    EXPECT_EQ(s.counters.collisions, 0) << dim << "D";
    EXPECT_EQ(s.counters.safety_violations, 0) << dim << "D";  // ORCA plans with d_c / 2
    EXPECT_GE(s.min_distance, 1.2 - 1e-9) << dim << "D";
    // they had to swerve: a straight swap would have met at the centre
    EXPECT_GT(s.makespan, 20.0 / 2.0) << dim << "D";
  }
}

nlohmann::json builtin(const std::string& name) {
  auto doc = builtin_document(name);
  EXPECT_TRUE(doc.has_value()) << name;
  return doc.value_or(nlohmann::json::object());
}

TEST(Orca, Circle8WithoutCollision) {
  const Summary s = run(builtin("circle-8"), "built-in circle-8");
  EXPECT_TRUE(s.all_arrived);
  EXPECT_EQ(s.counters.collisions, 0);
  std::cout << "  infeasible programs (agent-steps): " << s.control.infeasible_events << "\n";
}

// An agent passing a static disk a little off its straight way: it goes round, never closer than
// r_s + 2 rho - r (orca.cpp). (Exactly on the way, ORCA's half-space is symmetric about the
// way and the agent stops in front of the disk: measured, a known limit of ORCA.)
TEST(Orca, StaticAgentIsAvoidedAsAnObstacle) {
  const nlohmann::json doc = {{"name", "static"}, {"dimension", 2}, {"R", 40.0}, {"r", 0.5}, {"d_c", 1.2},
                              {"dt", 0.05}, {"t_end", 60.0}, {"goal_tolerance", 1e-3}, {"fence", false},
                              {"agents", {{{"start", {-10.0, 0.0}}, {"goal", {10.0, 0.0}}}}},
                              {"static_agents", {{{"position", {0.0, 0.3}}, {"radius", 2.0}}}}};
  const Summary s = run(doc);
  EXPECT_TRUE(s.all_arrived);
  EXPECT_EQ(s.counters.collisions, 0);
  EXPECT_GE(s.min_distance, 2.0 + 2 * 0.6 - 0.5 - 1e-9);  // rho = d_c / 2 = 0.6
  EXPECT_GT(s.makespan, 20.0 / 2.0 + 0.05);  // it went round: the straight line is 10 s at 2 m/s
}

// RVO2's Circle example (scenarios/rvo2-circle.json): 250 agents across a circle of 200 m.
// Measured: every agent arrives, but the centre's jam makes many programs infeasible and the
// least-violation fallback then lets pairs come closer than 2r (docs/controllers.md, orca).
// ORCA's guarantee is only for feasible programs: a collision needs an infeasible one.
TEST(Orca, Rvo2CircleAllArrive) {
  const Summary s = run(builtin("rvo2-circle"), "built-in rvo2-circle");
  std::cout << "  infeasible programs (agent-steps): " << s.control.infeasible_events << "\n";
  EXPECT_EQ(s.agents, 250u);
  EXPECT_TRUE(s.all_arrived);
  if (s.counters.collisions > 0) {
    EXPECT_GT(s.control.infeasible_events, 0);
  }
}

// --- the controller against RVO2's computeNewVelocity, restated --------------------------------
//
// RVO2 (Agent.cc) in its own terms, independently of orca_lp.cpp: the 10 nearest agents within
// neighbor_dist by brute force; per neighbour a directed line (point, direction) with the
// allowed side on its left: the cut-off circle when w = v_rel - p / tau points back past the
// circle (w . p < 0 and (w . p)^2 > R^2 |w|^2), else the left or right leg by the sign of
// det(p, w), rotated from p by the angle whose sine is R / |p|; in an overlap the circle of
// time dt; point = v_i + u / 2. The program by the brute-force enumeration above (its optimum,
// or the least largest violation by bisection when there is none).
struct Rvo2Line {
  Vec<2> point, direction;
};

double det2(const Vec<2>& a, const Vec<2>& b) { return a.x() * b.y() - a.y() * b.x(); }

Rvo2Line rvo2_line(const Vec<2>& p, const Vec<2>& v_rel, const Vec<2>& v_i, double R, double tau, double dt) {
  const double dist2 = p.squaredNorm(), R2 = R * R;
  Vec<2> direction, u;
  if (dist2 > R2) {
    const Vec<2> w = v_rel - p / tau;
    const double w2 = w.squaredNorm(), wp = w.dot(p);
    if (wp < 0.0 && wp * wp > R2 * w2) {
      const Vec<2> unit_w = w / std::sqrt(w2);
      direction = Vec<2>(unit_w.y(), -unit_w.x());
      u = (R / tau - std::sqrt(w2)) * unit_w;
    } else {
      const double leg = std::sqrt(dist2 - R2);
      if (det2(p, w) > 0.0)
        direction = Vec<2>(p.x() * leg - p.y() * R, p.x() * R + p.y() * leg) / dist2;
      else
        direction = -Vec<2>(p.x() * leg + p.y() * R, -p.x() * R + p.y() * leg) / dist2;
      u = v_rel.dot(direction) * direction - v_rel;
    }
  } else {
    const Vec<2> w = v_rel - p / dt;
    const Vec<2> unit_w = w.normalized();
    direction = Vec<2>(unit_w.y(), -unit_w.x());
    u = (R / dt - w.norm()) * unit_w;
  }
  return {v_i + 0.5 * u, direction};
}

// Measured on a 64-agent circle with RVO2's Circle parameters (the spacing of rvo2-circle, 5 m):
// velocities equal RVO2's, programs infeasible in the jam, and pairs then closer than 2r. The
// collisions are ORCA's (docs/controllers.md, orca), not a departure from RVO2.
TEST(Orca, VelocitiesAreRvo2sOnADenseCircle) {
  nlohmann::json doc = builtin("rvo2-circle");
  doc["generator"] = {{"type", "circle"}, {"count", 64}, {"radius", 51.2}};
  doc["options"].erase("pref_speed");  // preferred speed = max_speed, as v_pref below
  doc["R"] = 60.0;
  doc["t_end"] = 250.0;
  const Scenario s = scenario_from_json(doc, "test");
  Simulation sim(s, "orca");
  const std::size_t n = s.N();
  const double rho = 0.5 * s.params.d_c, tau = 10.0, dt = s.params.dt, v_max = 2.0;
  int compared = 0, infeasible = 0;
  while (!sim.stopped()) {
    const State& st = sim.state();
    if (st.steps % 4 == 0) {
      for (std::size_t i = 0; i < n; ++i) {
        if (st.arrived[i]) continue;
        const Vec<2> x_i(st.x[2 * i], st.x[2 * i + 1]), v_i(st.v[2 * i], st.v[2 * i + 1]);
        std::vector<std::pair<double, std::size_t>> near;
        for (std::size_t j = 0; j < n; ++j) {
          const double d2 = (Vec<2>(st.x[2 * j], st.x[2 * j + 1]) - x_i).squaredNorm();
          if (j != i && d2 <= 15.0 * 15.0) near.push_back({d2, j});
        }
        std::sort(near.begin(), near.end());
        if (near.size() > 10) near.resize(10);
        bool arrived_neighbour = false;
        std::vector<HalfSpace<2>> h;
        for (const auto& [d2, j] : near) {
          arrived_neighbour = arrived_neighbour || st.arrived[j];
          const Vec<2> p = Vec<2>(st.x[2 * j], st.x[2 * j + 1]) - x_i;
          const Rvo2Line line = rvo2_line(p, Vec<2>(v_i - Vec<2>(st.v[2 * j], st.v[2 * j + 1])), v_i, 2.0 * rho, tau, dt);
          // allowed: left of the direction, i.e. n . v >= n . point with n the direction turned +90 degrees
          const Vec<2> normal(-line.direction.y(), line.direction.x());
          h.push_back({normal, normal.dot(line.point)});
        }
        if (arrived_neighbour) continue;  // RVO2 has no arrived agents: ftnav's are obstacles
        const Vec<2> to_goal = Vec<2>(s.goal[2 * i], s.goal[2 * i + 1]) - x_i;
        const Vec<2> v_pref = (std::min(v_max, to_goal.norm() / dt) / to_goal.norm()) * to_goal;
        const Vec<2> v(std::span<const double>(sim.state().velocity)[2 * i], std::span<const double>(sim.state().velocity)[2 * i + 1]);
        const auto best = brute_force_nearest<2>(h, v_max, v_pref, 1e-9);
        ASSERT_LE(v.norm(), v_max + 1e-9) << "t " << st.t << " agent " << i;
        if (best) {
          ASSERT_NEAR((v - *best).norm(), 0.0, 1e-6) << "t " << st.t << " agent " << i;
        } else {
          ++infeasible;
          ASSERT_NEAR(largest_soft_violation<2>(h, 0, v), brute_force_least_violation<2>(h, 0, v_max), 1e-6)
              << "t " << st.t << " agent " << i;
        }
        ++compared;
      }
    }
    sim.step();
  }
  const Summary out = sim.summary();
  std::cout << "  compared " << compared << " velocities, " << infeasible << " infeasible; arrived " << out.arrived
            << ", collisions " << out.counters.collisions << ", min distance " << out.min_distance << "\n";
  EXPECT_GT(compared, 3000);
  EXPECT_GT(infeasible, 100);  // the jam is reached: the fallback is compared too
  EXPECT_TRUE(out.all_arrived);
}

// pref_speed: an agent alone (a static agent far off its way) moves at the preferred speed.
TEST(Orca, PreferredSpeedIsPrefSpeed) {
  for (double pref : {0.5, 1.0, 2.0}) {
    const nlohmann::json doc = {{"name", "alone"}, {"dimension", 2}, {"R", 30.0}, {"r", 0.5}, {"d_c", 1.2},
                                {"dt", 0.25}, {"t_end", 100.0}, {"goal_tolerance", 1e-3}, {"fence", false},
                                {"controller", "orca"}, {"options", {{"max_speed", 2.0}, {"pref_speed", pref}}},
                                {"agents", {{{"start", {-10.0, 0.0}}, {"goal", {10.0, 0.0}}}}},
                                {"static_agents", {{{"position", {0.0, -28.0}}, {"radius", 0.5}}}}};
    const Summary s = run(doc);
    EXPECT_TRUE(s.all_arrived) << pref;
    EXPECT_NEAR(s.makespan, 20.0 / pref, 0.25 + 1e-9) << pref;
    EXPECT_NEAR(s.max_speed, pref, 1e-9) << pref;
  }
}

TEST(Orca, RejectsBadOptions) {
  nlohmann::json doc = builtin("circle-8");
  doc["options"] = {{"max_neighbors", 2.5}};
  const Scenario s = scenario_from_json(doc, "test");
  EXPECT_THROW(make_controller("orca", s, "test"), InputError);
  doc["options"] = {{"time_horizon", 0.0}};
  EXPECT_THROW(make_controller("orca", scenario_from_json(doc, "test"), "test"), InputError);
  doc["options"] = {{"max_speed", 1.0}, {"pref_speed", 1.5}};  // faster than the limit
  EXPECT_THROW(make_controller("orca", scenario_from_json(doc, "test"), "test"), InputError);
  doc["options"] = {{"radius", 1.0}, {"max_speed", 3.0}, {"pref_speed", 1.0}};
  EXPECT_NO_THROW(make_controller("orca", scenario_from_json(doc, "test"), "test"));
}


// --- obstacles: the controller against RVO2's obstacle lines, restated --------------------------
//
// RVO2's obstacles in its own terms, written again here as plain records and loops,
// independently of src/solvers/orca_obstacles.cpp: RVOSimulator::addObstacle (a record per
// vertex: point, unit direction to the next vertex, convexity, neighbours), the obstacle query
// of its kd-tree by brute force (every edge the agent is strictly right of, i.e. outside,
// within (tau_obst max_speed + radius)^2 of it, nearest first, ties in vertex order), the
// obstacle part of Agent::computeNewVelocity (RVO2's directed lines: point and direction,
// allowed side on the left), the agents' lines (rvo2_line above) and linearProgram1-3 (the
// obstacle lines hard). The tree's only other effect, splitting edges that cross a splitting
// line, does not happen for the Blocks (no edge's line crosses another block).
struct Rvo2Vertex {
  Vec<2> point, unit_dir;
  std::size_t prev = 0, next = 0;
  bool convex = true;
};

double rvo2_left_of(const Vec<2>& a, const Vec<2>& b, const Vec<2>& c) { return det2(a - c, b - a); }

// RVOSimulator::addObstacle: the vertices counter-clockwise (2: a segment, both sides)
void rvo2_add_obstacle(std::vector<Rvo2Vertex>& all, const std::vector<Vec<2>>& v) {
  const std::size_t first = all.size(), n = v.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t before = i == 0 ? n - 1 : i - 1, after = i == n - 1 ? 0 : i + 1;
    Rvo2Vertex o;
    o.point = v[i];
    o.prev = first + before;
    o.next = first + after;
    o.unit_dir = (v[after] - v[i]).normalized();
    o.convex = n == 2 || rvo2_left_of(v[before], v[i], v[after]) >= 0.0;
    all.push_back(o);
  }
}

// every case of the obstacle part of computeNewVelocity, counted where the restatement takes it
enum Rvo2Case {
  kAlreadyCovered, kCollideLeftVertex, kCollideLeftNonConvex, kCollideRightVertex, kCollideRightSkipped,
  kCollideEdge, kObliqueLeftVertex, kObliqueRightVertex, kObliqueNonConvex, kLeftLegNonConvex,
  kRightLegNonConvex, kLeftLegForeign, kRightLegForeign, kLeftCutoffCircle, kRightCutoffCircle, kCutoffLine,
  kLeftLeg, kRightLeg, kForeignLegNoLine, kCaseCount
};
const char* const kCaseNames[kCaseCount] = {
    "already covered", "collision left vertex", "collision left vertex non-convex (no line)",
    "collision right vertex", "collision right vertex left to the next edge (no line)", "collision edge",
    "oblique, left vertex", "oblique, right vertex", "oblique, non-convex vertex (no line)",
    "left leg at a non-convex vertex", "right leg at a non-convex vertex", "left leg foreign",
    "right leg foreign", "projection on the left cut-off circle", "projection on the right cut-off circle",
    "projection on the cut-off line", "projection on the left leg", "projection on the right leg",
    "projection on a foreign leg (no line)"};
using Rvo2Counts = std::array<long, kCaseCount>;

// the tangent directions from the origin to the disk of radius R at p (RVO2's leg formulas)
Vec<2> rvo2_left_leg(const Vec<2>& p, double R) {
  const double d2 = p.squaredNorm(), leg = std::sqrt(d2 - R * R);
  return Vec<2>(p.x() * leg - p.y() * R, p.x() * R + p.y() * leg) / d2;
}
Vec<2> rvo2_right_leg(const Vec<2>& p, double R) {
  const double d2 = p.squaredNorm(), leg = std::sqrt(d2 - R * R);
  return Vec<2>(p.x() * leg + p.y() * R, -p.x() * R + p.y() * leg) / d2;
}

// the line with `direction` whose allowed side begins R / tau left of `from`
Rvo2Line rvo2_shifted(const Vec<2>& from, const Vec<2>& direction, double R_over_tau) {
  return {from + R_over_tau * Vec<2>(-direction.y(), direction.x()), direction};
}

// Over 80 lines: RVO2's obstacle loop in one piece, as it is written there, so that the two
// writings can be read side by side.
std::vector<Rvo2Line> rvo2_obstacle_lines(const std::vector<Rvo2Vertex>& obs, const Vec<2>& pos, const Vec<2>& vel,
                                          double radius, double tau_obst, double max_speed, Rvo2Counts& count) {
  const double range = tau_obst * max_speed + radius;
  std::vector<std::pair<double, std::size_t>> near;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Vec<2> a = obs[k].point, b = obs[obs[k].next].point;
    if (rvo2_left_of(a, b, pos) >= 0.0) continue;  // the tree takes an edge only from its right
    const double r = (pos - a).dot(b - a) / (b - a).squaredNorm();
    const double d2 = r < 0.0 ? (pos - a).squaredNorm() : r > 1.0 ? (pos - b).squaredNorm()
                                                             : (pos - (a + r * (b - a))).squaredNorm();
    if (d2 < range * range) near.push_back({d2, k});
  }
  std::stable_sort(near.begin(), near.end(), [](const auto& p, const auto& q) { return p.first < q.first; });

  const double inv = 1.0 / tau_obst, R2 = radius * radius;
  std::vector<Rvo2Line> lines;
  for (const auto& [d2, k] : near) {
    std::size_t o1 = k, o2 = obs[k].next;
    const Vec<2> rel1 = obs[o1].point - pos, rel2 = obs[o2].point - pos;
    bool covered = false;
    for (const Rvo2Line& l : lines)
      if (det2(inv * rel1 - l.point, l.direction) - inv * radius >= -1e-5 &&
          det2(inv * rel2 - l.point, l.direction) - inv * radius >= -1e-5) {
        covered = true;
        break;
      }
    if (covered) {
      ++count[kAlreadyCovered];
      continue;
    }
    const double dist1 = rel1.squaredNorm(), dist2 = rel2.squaredNorm();
    const Vec<2> edge = obs[o2].point - obs[o1].point;
    const double s = (-rel1).dot(edge) / edge.squaredNorm(), dist_line = (-rel1 - s * edge).squaredNorm();
    if (s < 0.0 && dist1 <= R2) {
      if (obs[o1].convex) {
        ++count[kCollideLeftVertex];
        lines.push_back({Vec<2>::Zero(), Vec<2>(-rel1.y(), rel1.x()).normalized()});
      } else {
        ++count[kCollideLeftNonConvex];
      }
      continue;
    }
    if (s > 1.0 && dist2 <= R2) {
      if (obs[o2].convex && det2(rel2, obs[o2].unit_dir) >= 0.0) {
        ++count[kCollideRightVertex];
        lines.push_back({Vec<2>::Zero(), Vec<2>(-rel2.y(), rel2.x()).normalized()});
      } else {
        ++count[kCollideRightSkipped];
      }
      continue;
    }
    if (s >= 0.0 && s < 1.0 && dist_line <= R2) {
      ++count[kCollideEdge];
      lines.push_back({Vec<2>::Zero(), -obs[o1].unit_dir});
      continue;
    }
    Vec<2> left_dir, right_dir;
    if (s < 0.0 && dist_line <= R2) {
      if (!obs[o1].convex) {
        ++count[kObliqueNonConvex];
        continue;
      }
      ++count[kObliqueLeftVertex];
      o2 = o1;
      left_dir = rvo2_left_leg(rel1, radius);
      right_dir = rvo2_right_leg(rel1, radius);
    } else if (s > 1.0 && dist_line <= R2) {
      if (!obs[o2].convex) {
        ++count[kObliqueNonConvex];
        continue;
      }
      ++count[kObliqueRightVertex];
      o1 = o2;
      left_dir = rvo2_left_leg(rel2, radius);
      right_dir = rvo2_right_leg(rel2, radius);
    } else {
      if (obs[o1].convex) {
        left_dir = rvo2_left_leg(rel1, radius);
      } else {
        ++count[kLeftLegNonConvex];
        left_dir = -obs[o1].unit_dir;
      }
      if (obs[o2].convex) {
        right_dir = rvo2_right_leg(rel2, radius);
      } else {
        ++count[kRightLegNonConvex];
        right_dir = obs[o1].unit_dir;
      }
    }
    bool left_foreign = false, right_foreign = false;
    if (obs[o1].convex && det2(left_dir, -obs[obs[o1].prev].unit_dir) >= 0.0) {
      ++count[kLeftLegForeign];
      left_dir = -obs[obs[o1].prev].unit_dir;
      left_foreign = true;
    }
    if (obs[o2].convex && det2(right_dir, obs[o2].unit_dir) <= 0.0) {
      ++count[kRightLegForeign];
      right_dir = obs[o2].unit_dir;
      right_foreign = true;
    }
    const Vec<2> left_cutoff = inv * (obs[o1].point - pos), right_cutoff = inv * (obs[o2].point - pos);
    const Vec<2> cutoff_vec = right_cutoff - left_cutoff;
    const bool same = o1 == o2;
    const double t = same ? 0.5 : (vel - left_cutoff).dot(cutoff_vec) / cutoff_vec.squaredNorm();
    const double t_left = (vel - left_cutoff).dot(left_dir), t_right = (vel - right_cutoff).dot(right_dir);
    if ((t < 0.0 && t_left < 0.0) || (same && t_left < 0.0 && t_right < 0.0)) {
      ++count[kLeftCutoffCircle];
      const Vec<2> w = (vel - left_cutoff).normalized();
      lines.push_back({left_cutoff + radius * inv * w, Vec<2>(w.y(), -w.x())});
      continue;
    }
    if (t > 1.0 && t_right < 0.0) {
      ++count[kRightCutoffCircle];
      const Vec<2> w = (vel - right_cutoff).normalized();
      lines.push_back({right_cutoff + radius * inv * w, Vec<2>(w.y(), -w.x())});
      continue;
    }
    const double inf = std::numeric_limits<double>::infinity();
    const double d_cut = (t < 0.0 || t > 1.0 || same) ? inf : (vel - (left_cutoff + t * cutoff_vec)).squaredNorm();
    const double d_left = t_left < 0.0 ? inf : (vel - (left_cutoff + t_left * left_dir)).squaredNorm();
    const double d_right = t_right < 0.0 ? inf : (vel - (right_cutoff + t_right * right_dir)).squaredNorm();
    if (d_cut <= d_left && d_cut <= d_right) {
      ++count[kCutoffLine];
      lines.push_back(rvo2_shifted(left_cutoff, -obs[o1].unit_dir, radius * inv));
    } else if (d_left <= d_right) {
      if (left_foreign) {
        ++count[kForeignLegNoLine];
        continue;
      }
      ++count[kLeftLeg];
      lines.push_back(rvo2_shifted(left_cutoff, left_dir, radius * inv));
    } else {
      if (right_foreign) {
        ++count[kForeignLegNoLine];
        continue;
      }
      ++count[kRightLeg];
      lines.push_back(rvo2_shifted(right_cutoff, -right_dir, radius * inv));
    }
  }
  return lines;
}

// RVO2's linearProgram1: the optimum on line `no` within the disk and lines [0, no)
bool rvo2_lp1(const std::vector<Rvo2Line>& lines, std::size_t no, double radius, const Vec<2>& opt, bool dir_opt,
              Vec<2>& result) {
  const Rvo2Line& l = lines[no];
  const double dot = l.point.dot(l.direction), disc = dot * dot + radius * radius - l.point.squaredNorm();
  if (disc < 0.0) return false;
  double t_left = -dot - std::sqrt(disc), t_right = -dot + std::sqrt(disc);
  for (std::size_t i = 0; i < no; ++i) {
    const double denominator = det2(l.direction, lines[i].direction);
    const double numerator = det2(lines[i].direction, l.point - lines[i].point);
    if (std::abs(denominator) <= 1e-5) {  // RVO_EPSILON: parallel
      if (numerator < 0.0) return false;
      continue;
    }
    const double t = numerator / denominator;
    if (denominator >= 0.0)
      t_right = std::min(t_right, t);
    else
      t_left = std::max(t_left, t);
    if (t_left > t_right) return false;
  }
  if (dir_opt)
    result = l.point + (opt.dot(l.direction) > 0.0 ? t_right : t_left) * l.direction;
  else
    result = l.point + std::clamp(l.direction.dot(opt - l.point), t_left, t_right) * l.direction;
  return true;
}

// RVO2's linearProgram2: returns the first line that failed (lines.size() if none)
std::size_t rvo2_lp2(const std::vector<Rvo2Line>& lines, double radius, const Vec<2>& opt, bool dir_opt,
                     Vec<2>& result) {
  if (dir_opt)
    result = radius * opt;
  else
    result = opt.squaredNorm() > radius * radius ? Vec<2>(radius * opt.normalized()) : opt;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (det2(lines[i].direction, lines[i].point - result) > 0.0) {
      const Vec<2> before = result;
      if (!rvo2_lp1(lines, i, radius, opt, dir_opt, result)) {
        result = before;
        return i;
      }
    }
  }
  return lines.size();
}

// RVO2's linearProgram3: least largest violation of the lines past the hard first `hard`
void rvo2_lp3(const std::vector<Rvo2Line>& lines, std::size_t hard, std::size_t begin, double radius, Vec<2>& result) {
  double distance = 0.0;
  for (std::size_t i = begin; i < lines.size(); ++i) {
    if (det2(lines[i].direction, lines[i].point - result) <= distance) continue;
    std::vector<Rvo2Line> proj(lines.begin(), lines.begin() + static_cast<std::ptrdiff_t>(hard));
    for (std::size_t j = hard; j < i; ++j) {
      Rvo2Line line;
      const double determinant = det2(lines[i].direction, lines[j].direction);
      if (std::abs(determinant) <= 1e-5) {
        if (lines[i].direction.dot(lines[j].direction) > 0.0) continue;  // same direction
        line.point = 0.5 * (lines[i].point + lines[j].point);
      } else {
        line.point = lines[i].point +
                     (det2(lines[j].direction, lines[i].point - lines[j].point) / determinant) * lines[i].direction;
      }
      line.direction = (lines[j].direction - lines[i].direction).normalized();
      proj.push_back(line);
    }
    const Vec<2> before = result;
    if (rvo2_lp2(proj, radius, Vec<2>(-lines[i].direction.y(), lines[i].direction.x()), true, result) < proj.size())
      result = before;
    distance = det2(lines[i].direction, lines[i].point - result);
  }
}

// the world RVO2 is given: its obstacle records, and the polygons (to keep states outside them)
struct Rvo2World {
  std::vector<Rvo2Vertex> vertices;
  std::vector<std::vector<Vec<2>>> shapes;  ///< as added: polygons counter-clockwise, segments

  void add(const std::vector<Vec<2>>& ccw) {
    rvo2_add_obstacle(vertices, ccw);
    shapes.push_back(ccw);
  }
  bool inside(const Vec<2>& x) const {
    for (const auto& poly : shapes) {
      if (poly.size() < 3) continue;
      bool in = false;
      for (std::size_t k = 0; k < poly.size(); ++k) {
        const Vec<2>& a = poly[k];
        const Vec<2>& b = poly[(k + 1) % poly.size()];
        if ((a.y() > x.y()) != (b.y() > x.y()) && x.x() < a.x() + (x.y() - a.y()) / (b.y() - a.y()) * (b.x() - a.x()))
          in = !in;
      }
      if (in) return true;
    }
    return false;
  }
};

// ORCA's parameters in the comparison: RVO2's Blocks example (radius, max speed, horizons)
constexpr double kBlocksRadius = 2.0, kBlocksSpeed = 2.0, kBlocksTau = 5.0, kBlocksTauObst = 5.0;

struct Rvo2Comparison {
  long compared = 0, infeasible = 0, obstacles_infeasible = 0, arrived_neighbour = 0, flat = 0;
  double max_difference = 0.0;             ///< max |v - v_RVO2| over feasible programs [m/s]
  double max_difference_infeasible = 0.0;  ///< the same over infeasible ones [m/s]
  double max_line_difference = 0.0;        ///< max over obstacle lines of |n - n'| + |b - b'|
  Rvo2Counts cases{};
};

// The largest violation of lines [from, end) by v [m/s] (RVO2's det(direction, point - v)).
double largest_violation(const std::vector<Rvo2Line>& lines, std::size_t from, const Vec<2>& v) {
  double worst = 0.0;
  for (std::size_t k = from; k < lines.size(); ++k)
    worst = std::max(worst, det2(lines[k].direction, lines[k].point - v));
  return worst;
}

// ftnav's obstacle half-spaces (solvers/orca_obstacles.hpp) against RVO2's lines as half-planes
// n . v >= n . point, n the direction turned by +90 degrees: the same lines in the same order.
void compare_obstacle_lines(const Scenario& s, const ObstacleMap& map, const orca::ObstacleLoops& loops,
                            const Vec<2>& x, const Vec<2>& v, const std::vector<Rvo2Line>& rvo2,
                            Rvo2Comparison& out) {
  orca::ObstacleScratch<2> scratch;
  std::vector<HalfSpace<2>> h;
  orca::obstacle_half_spaces<2>(s, map, loops, x, v, {kBlocksRadius, kBlocksSpeed, kBlocksTauObst, s.params.dt},
                                scratch, h);
  ASSERT_EQ(h.size(), rvo2.size()) << "at (" << x.x() << ", " << x.y() << ")";
  for (std::size_t k = 0; k < h.size(); ++k) {
    const Vec<2> n(-rvo2[k].direction.y(), rvo2[k].direction.x());
    const double d = (h[k].n - n).norm() + std::abs(h[k].b - n.dot(rvo2[k].point));
    out.max_line_difference = std::max(out.max_line_difference, d);
    ASSERT_LE(d, 1e-9) << "line " << k << " at (" << x.x() << ", " << x.y() << ")";
  }
}

// ftnav's velocities v at state st against RVO2's, restated, for every agent that has not
// arrived and has no arrived neighbour (ftnav's arrived agents are obstacles; RVO2 has none)
// (in infeasible programs whose optimum is flat, where velocities far apart are as good, the
// least largest violations are compared instead, and the velocities to 1e-6); and ftnav's
// obstacle half-spaces against RVO2's lines. Over 80 lines: RVO2's computeNewVelocity and the
// checks in one reading order.
void compare_with_rvo2(const Scenario& s, const ObstacleMap& map, const State& st, std::span<const double> v,
                       const Rvo2World& world, Rvo2Comparison& out) {
  const std::size_t n = s.N();
  const orca::ObstacleLoops loops(s.obstacles);
  for (std::size_t i = 0; i < n; ++i) {
    if (st.arrived[i]) continue;
    const Vec<2> x_i(st.x[2 * i], st.x[2 * i + 1]), v_i(st.v[2 * i], st.v[2 * i + 1]);
    std::vector<std::pair<double, std::size_t>> near;
    for (std::size_t j = 0; j < n; ++j) {
      const double d2 = (Vec<2>(st.x[2 * j], st.x[2 * j + 1]) - x_i).squaredNorm();
      if (j != i && d2 < 15.0 * 15.0) near.push_back({d2, j});
    }
    std::sort(near.begin(), near.end());
    if (near.size() > 10) near.resize(10);
    if (std::any_of(near.begin(), near.end(), [&](const auto& p) { return st.arrived[p.second] != 0; })) {
      ++out.arrived_neighbour;
      continue;
    }
    Rvo2Counts cases{};
    std::vector<Rvo2Line> lines =
        rvo2_obstacle_lines(world.vertices, x_i, v_i, kBlocksRadius, kBlocksTauObst, kBlocksSpeed, cases);
    const std::size_t hard = lines.size();
    compare_obstacle_lines(s, map, loops, x_i, v_i, lines, out);
    if (::testing::Test::HasFatalFailure()) return;
    for (const auto& [d2, j] : near) {
      const Vec<2> p = Vec<2>(st.x[2 * j], st.x[2 * j + 1]) - x_i;
      lines.push_back(rvo2_line(p, Vec<2>(v_i - Vec<2>(st.v[2 * j], st.v[2 * j + 1])), v_i, 2.0 * kBlocksRadius,
                                kBlocksTau, s.params.dt));
    }
    const Vec<2> to_goal = Vec<2>(st.target[2 * i], st.target[2 * i + 1]) - x_i;
    const double dist = to_goal.norm();
    const Vec<2> v_pref =
        dist > 0.0 ? Vec<2>((std::min(kBlocksSpeed, dist / s.params.dt) / dist) * to_goal) : Vec<2>::Zero();
    Vec<2> rvo2;
    const std::size_t fail = rvo2_lp2(lines, kBlocksSpeed, v_pref, false, rvo2);
    if (fail < hard) {  // RVO2 then keeps a velocity that leaves an obstacle line; ftnav relaxes all
      ++out.obstacles_infeasible;
      continue;
    }
    const bool feasible = fail == lines.size();
    if (!feasible) {
      ++out.infeasible;
      rvo2_lp3(lines, hard, fail, kBlocksSpeed, rvo2);
    }
    const Vec<2> mine(v[2 * i], v[2 * i + 1]);
    const double difference = (mine - rvo2).norm();
    double& largest = feasible ? out.max_difference : out.max_difference_infeasible;
    largest = std::max(largest, difference);
    std::ostringstream where;
    where << "t " << st.t << " agent " << i << " at (" << x_i.x() << ", " << x_i.y() << ") v (" << v_i.x() << ", "
          << v_i.y() << "): ftnav (" << mine.x() << ", " << mine.y() << "), RVO2 (" << rvo2.x() << ", " << rvo2.y()
          << ")";
    if (feasible || difference <= 1e-9) {
      ASSERT_LE(difference, 1e-9) << where.str();
    } else {
      // a flat optimum: as small a largest violation of the agents' lines, every obstacle line met
      ++out.flat;
      ASSERT_NEAR(largest_violation(lines, hard, mine), largest_violation(lines, hard, rvo2), 1e-9) << where.str();
      const std::vector<Rvo2Line> obstacle_lines(lines.begin(), lines.begin() + static_cast<std::ptrdiff_t>(hard));
      ASSERT_LE(largest_violation(obstacle_lines, 0, mine), 1e-9) << where.str();
      ASSERT_LE(difference, 1e-6) << where.str();
    }
    for (int c = 0; c < kCaseCount; ++c) out.cases[c] += cases[c];
    ++out.compared;
  }
}

// Agent-steps of a run measured against the obstacles: centres inside one, closer to one than
// the agent's radius (a collision) and than the obstacle clearance r_i + m; the least distance
// less clearance [m].
struct ObstacleTally {
  long inside = 0, in_contact = 0, below_clearance = 0;
  double min_clearance = std::numeric_limits<double>::infinity();

  void measure(const Scenario& s, const ObstacleMap& map, const State& st) {
    const std::size_t dim = static_cast<std::size_t>(s.dimension);
    for (std::size_t i = 0; i < s.N(); ++i) {
      const ObstacleContact c = map.nearest(&st.x[i * dim], 1e6);
      inside += c.distance < 0.0;
      in_contact += c.distance < s.radius_of(i);
      below_clearance += c.distance < s.obstacle_clearance(i);
      min_clearance = std::min(min_clearance, c.distance - s.obstacle_clearance(i));
    }
  }
  void print(const Summary& out) const {
    std::cout << "  " << out.scenario << ": " << out.arrived << "/" << out.agents << " arrived (" << out.stop_reason
              << ", t " << out.t_final << " s), collisions " << out.counters.collisions << ", safety violations "
              << out.counters.safety_violations << ", min clearance " << out.min_clearance
              << " m, infeasible programs " << out.control.infeasible_events << "; against obstacles (agent-steps): "
              << "centres inside " << inside << ", collisions " << in_contact << ", below clearance "
              << below_clearance << ", min clearance " << min_clearance << " m\n";
  }
};

// RVO2's Blocks example (examples/Blocks.cc): four square blocks, 100 agents in four 5 x 5 groups
// at (+-(55 + 10 i), +-(55 + 10 j)), each to -start.
std::vector<std::vector<Vec<2>>> blocks() {
  return {{{-10, 40}, {-40, 40}, {-40, 10}, {-10, 10}},
          {{10, 40}, {10, 10}, {40, 10}, {40, 40}},
          {{10, -40}, {40, -40}, {40, -10}, {10, -10}},
          {{-10, -40}, {-10, -10}, {-40, -10}, {-40, -40}}};
}

nlohmann::json polygon_json(const std::vector<Vec<2>>& vs) {
  nlohmann::json pts = nlohmann::json::array();
  for (const Vec<2>& p : vs) pts.push_back({p.x(), p.y()});
  return pts;
}

nlohmann::json blocks_document() {
  nlohmann::json agents = nlohmann::json::array(), obstacles = nlohmann::json::array();
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (const double sx : {1.0, -1.0})
        for (const double sy : {1.0, -1.0}) {
          const double x = sx * (55.0 + 10.0 * i), y = sy * (55.0 + 10.0 * j);
          agents.push_back({{"start", {x, y}}, {"goal", {-x, -y}}});
        }
  for (const auto& b : blocks()) obstacles.push_back({{"polygon", polygon_json(b)}});
  // ORCA's planning radii are RVO2's 2 m (radius, obstacle_radius); d_c > 2 r needs r < 2
  return {{"name", "rvo2-blocks"}, {"dimension", 2}, {"workspace", {{"none", nlohmann::json::object()}}},
          {"r", 1.9}, {"d_c", 4.0}, {"dt", 0.25}, {"t_end", 700.0}, {"goal_tolerance", 0.01}, {"fence", false},
          {"controller", "orca"},
          {"options", {{"radius", kBlocksRadius}, {"obstacle_radius", kBlocksRadius}, {"neighbor_dist", 15},
                       {"max_neighbors", 10}, {"time_horizon", kBlocksTau}, {"time_horizon_obst", kBlocksTauObst},
                       {"max_speed", kBlocksSpeed}}},
          {"agents", agents}, {"obstacles", obstacles}};
}

// A point near one of the world's shapes and outside every polygon: a point of its boundary (a
// vertex one time in three) moved up to 3.5 m (RVO2's radius 2 plus 1.5) in a random direction.
Vec<2> near_a_shape(Random& rng, const Rvo2World& world) {
  for (;;) {
    const auto& shape = world.shapes[rng.bits() % world.shapes.size()];
    const std::size_t k = rng.bits() % shape.size();
    const Vec<2>& a = shape[k];
    const Vec<2>& b = shape[(k + 1) % shape.size()];
    const Vec<2> on = rng.bits() % 3 == 0 ? a : Vec<2>(a + rng.uniform() * (b - a));
    const Vec<2> x = on + uniform_in_ball<2>(rng, 3.5);
    if (!world.inside(x)) return x;
  }
}

// ftnav's velocities at a state made by hand
std::vector<double> orca_velocities(const Scenario& s, const ObstacleMap& map, const Controller& c, State& st) {
  test::Surroundings env;
  env.index(s, st);  // targets: the goals
  std::vector<double> v(st.x.size(), 0.0);
  ControlStats stats;
  auto ws = c.make_workspace(s);
  c.compute({s, st, env.nb, env.grid, false, map}, ws.get(), v, stats);
  return v;
}

// Moves `count` agents of st that have not arrived near random shapes, with random velocities
// (speed <= max_speed, as RVO2's velocities are).
void perturb(Random& rng, const Rvo2World& world, std::size_t count, State& st) {
  const std::size_t n = st.arrived.size();
  for (std::size_t c = 0; c < count; ++c) {
    const std::size_t i = rng.bits() % n;
    if (st.arrived[i]) continue;
    const Vec<2> x = near_a_shape(rng, world), v = uniform_in_ball<2>(rng, kBlocksSpeed);
    st.x[2 * i] = x.x();
    st.x[2 * i + 1] = x.y();
    st.v[2 * i] = v.x();
    st.v[2 * i + 1] = v.y();
  }
}

void print_cases(const Rvo2Comparison& c, const char* what) {
  std::cout << "  " << what << ": compared " << c.compared << " velocities, max |v - v_RVO2| " << c.max_difference
            << " m/s; " << c.infeasible << " infeasible programs: max |v - v_RVO2| " << c.max_difference_infeasible
            << " m/s (" << c.flat << " flat optima); obstacle lines: max |n - n'| + |b - b'| "
            << c.max_line_difference << "; skipped " << c.arrived_neighbour << " with an arrived neighbour, "
            << c.obstacles_infeasible << " whose obstacle lines alone were infeasible\n";
  for (int k = 0; k < kCaseCount; ++k) std::cout << "    " << kCaseNames[k] << ": " << c.cases[k] << "\n";
}

// The Blocks run: every second step the run's state, and every fifth step that state with 20
// agents moved near the blocks with random velocities (collisions, oblique views, covered edges).
// Measured: velocities within 2e-12 m/s of RVO2's restated (4.5e-11 in infeasible programs),
// obstacle lines within 7e-16; all 100 arrive (658 s: the crossing at the centre jams, RVO2's
// example perturbs the preferred velocities, here they are not); no centre comes closer to a
// block than the 2 m planned with (0.1 m inside the clearance r + m = 2.1 m, since obstacle_radius
// is RVO2's 2, not the default 2.1); 351 agent-steps with a pair closer than 2r = 3.8 m, ORCA's
// fallback in the jam (50001 infeasible programs).
TEST(OrcaObstacles, VelocitiesAreRvo2sOnTheBlocks) {
  const Scenario s = scenario_from_json(blocks_document(), "test");
  Rvo2World world;
  for (const auto& b : blocks()) world.add(b);
  const ObstacleMap map(s);
  const auto controller = make_controller("orca", s, "test");
  Simulation sim(s, "orca");
  Random rng(41);
  Rvo2Comparison run, perturbed;
  ObstacleTally tally;
  while (!sim.stopped()) {
    const State& st = sim.state();
    tally.measure(s, map, st);
    if (st.steps % 2 == 0) compare_with_rvo2(s, map, st, sim.state().velocity, world, run);
    if (st.steps % 5 == 0) {
      State moved = st;
      perturb(rng, world, 20, moved);
      compare_with_rvo2(s, map, moved, orca_velocities(s, map, *controller, moved), world, perturbed);
    }
    if (::testing::Test::HasFatalFailure()) return;
    sim.step();
  }
  const Summary out = sim.summary();
  print_cases(run, "the run");
  print_cases(perturbed, "perturbed states");
  tally.print(out);
  EXPECT_GT(run.compared, 10000);
  EXPECT_GT(perturbed.compared, 10000);
  // Every case but those of non-convex vertices (the blocks are convex) and the right vertex's
  // collision: at a right angle, a centre within R of B past the edge's end is outside the next
  // edge too, which takes it (as its left vertex).
  for (int k = 0; k < kCaseCount; ++k) {
    if (k != kCollideLeftNonConvex && k != kObliqueNonConvex && k != kLeftLegNonConvex && k != kRightLegNonConvex &&
        k != kCollideRightVertex) {
      EXPECT_GT(run.cases[k] + perturbed.cases[k], 0) << kCaseNames[k];
    }
  }
}

// Non-convex vertices (a notch and an L, the L given clockwise), a segment and the blocks:
// random states of 10 agents near them. Every case of RVO2's obstacle loop is reached
// (measured: each at least 63 times in 40000 velocities). RVO2's tree might split an edge of
// the L or the notch where another edge's line crosses it; the comparison is of the lines
// RVO2 builds for whole edges.
TEST(OrcaObstacles, VelocitiesAreRvo2sAtNonConvexVerticesAndSegments) {
  const std::vector<Vec<2>> notch = {{100, 60}, {130, 60}, {130, 70}, {115, 66}, {100, 70}};
  const std::vector<Vec<2>> ell = {{100, 0}, {120, 0}, {120, 6}, {106, 6}, {106, 20}, {100, 20}};
  const std::vector<Vec<2>> segment = {{100, -30}, {120, -26}};
  nlohmann::json doc = blocks_document();
  doc["obstacles"].push_back({{"polygon", polygon_json(notch)}});
  doc["obstacles"].push_back({{"polygon", polygon_json(std::vector<Vec<2>>(ell.rbegin(), ell.rend()))}});  // clockwise
  doc["obstacles"].push_back({{"segment", polygon_json(segment)}});
  nlohmann::json agents = nlohmann::json::array();
  for (int k = 0; k < 10; ++k) agents.push_back({{"start", {300.0 + 10 * k, 0.0}}, {"goal", {300.0 + 10 * k, 50.0}}});
  doc["agents"] = agents;
  const Scenario s = scenario_from_json(doc, "test");
  Rvo2World world;
  for (const auto& b : blocks()) world.add(b);
  world.add(notch);
  world.add(ell);
  world.add(segment);
  const ObstacleMap map(s);
  const auto controller = make_controller("orca", s, "test");
  Simulation sim(s, "orca");
  Random rng(42);
  Rvo2Comparison out;
  for (int trial = 0; trial < 4000; ++trial) {
    State st = sim.state();
    perturb(rng, world, 40, st);  // moves most of the 10 agents
    compare_with_rvo2(s, map, st, orca_velocities(s, map, *controller, st), world, out);
    if (::testing::Test::HasFatalFailure()) return;
  }
  print_cases(out, "random states");
  EXPECT_GT(out.compared, 20000);
  for (int k = 0; k < kCaseCount; ++k) EXPECT_GT(out.cases[k], 0) << kCaseNames[k];
}

// --- obstacles: runs ------------------------------------------------------------------------

Summary run_with_tally(const Scenario& s, ObstacleTally& tally) {
  const ObstacleMap map(s);
  Simulation sim(s, "orca");
  tally.measure(s, map, sim.state());
  while (sim.step()) tally.measure(s, map, sim.state());
  const Summary out = sim.summary();
  tally.print(out);
  return out;
}

// A doorway: a wall of two polygons across a box workspace leaves a gap of 4 m; a pillar (a
// circle) and a segment stand on the way. Six agents on each side swap through the gap, routed
// through it (visibility routing; ORCA alone would hold those facing the wall against it).
// Measured: all arrive (37.3 s); against the obstacles no centre inside, no agent-step below
// the obstacle clearance (least margin 3.2e-7 m: the obstacle lines are hard and the programs
// whose agents' lines were infeasible, 1218, kept them); between agents, 304 agent-steps below
// d_c (least clearance -3.4e-3 m) from those infeasible programs, no collision.
TEST(OrcaObstacles, DoorwayWithPolygons) {
  nlohmann::json agents = nlohmann::json::array();
  for (int k = 0; k < 6; ++k) {
    const double x = -5.0 + 2.0 * k;
    agents.push_back({{"start", {x, 9.0}}, {"goal", {x, -9.0}}});
    agents.push_back({{"start", {x + 1.0, -9.0}}, {"goal", {x + 1.0, 9.0}}});
  }
  const nlohmann::json doc = {
      {"name", "doorway"}, {"dimension", 2},
      {"workspace", {{"box", {{"min", {-15.0, -12.0}}, {"max", {15.0, 12.0}}}}}},
      {"r", 0.5}, {"d_c", 1.2}, {"dt", 0.05}, {"t_end", 200.0}, {"goal_tolerance", 0.01}, {"fence", false},
      {"controller", "orca"}, {"options", {{"time_horizon", 5.0}, {"time_horizon_obst", 2.0}}},
      {"routing", "visibility"}, {"agents", agents},
      {"obstacles",
       {{{"polygon", {{-15.0, -0.5}, {-2.0, -0.5}, {-2.0, 0.5}, {-15.0, 0.5}}}, {"label", "wall left"}},
        {{"polygon", {{2.0, 0.5}, {2.0, -0.5}, {15.0, -0.5}, {15.0, 0.5}}}, {"label", "wall right"}},
        {{"circle", {{"center", {5.0, 5.0}}, {"radius", 1.0}}}, {"label", "pillar"}},
        {{"segment", {{-6.0, -5.0}, {-3.0, -6.0}}}, {"label", "bench"}}}}};
  ObstacleTally tally;
  const Summary out = run_with_tally(scenario_from_json(doc, "test"), tally);
  EXPECT_EQ(tally.inside, 0);
  EXPECT_EQ(tally.in_contact, 0);
  EXPECT_EQ(tally.below_clearance, 0);
  EXPECT_TRUE(out.all_arrived);
  EXPECT_EQ(out.counters.collisions, 0);
  // ORCA's fallback gives no guarantee between agents: what the run shows, not a bound
  std::cout << "  between agents and against obstacles: " << out.counters.safety_violations << " safety violations\n";
}

// 3D: two agents swap past a sphere and a box a little off their way, in a box workspace: they
// go round both and keep the obstacle clearance (measured: least margin 6.5e-5 m). A box is
// its nearest point: an agent heading straight at a face sees that point dead ahead and stops
// in front of it (ORCA's symmetric case, as before a static disk), so the ways here graze an
// edge of the box.
TEST(OrcaObstacles, SphereAndBoxIn3D) {
  const nlohmann::json doc = {
      {"name", "3d-obstacles"}, {"dimension", 3},
      {"workspace", {{"box", {{"min", {-20.0, -10.0, -10.0}}, {"max", {20.0, 10.0, 10.0}}}}}},
      {"r", 0.5}, {"d_c", 1.2}, {"dt", 0.05}, {"t_end", 60.0}, {"goal_tolerance", 0.01}, {"fence", false},
      {"agents", {{{"start", {-15.0, 0.0, 0.0}}, {"goal", {15.0, 0.0, 0.0}}},
                  {{"start", {15.0, -0.2, 0.2}}, {"goal", {-15.0, -0.2, 0.2}}}}},
      {"obstacles",
       {{{"sphere", {{"center", {-5.0, 0.4, 0.1}}, {"radius", 2.0}}}},
        {{"box", {{"min", {4.0, 0.3, -1.0}}, {"max", {6.0, 3.0, 1.5}}}}}}}};
  ObstacleTally tally;
  const Summary out = run_with_tally(scenario_from_json(doc, "test"), tally);
  EXPECT_EQ(tally.inside, 0);
  EXPECT_EQ(tally.below_clearance, 0);
  EXPECT_TRUE(out.all_arrived);
  EXPECT_EQ(out.counters.collisions, 0);
}


// A centre inside a polygon or a box (which RVO2 does not handle: it sees no edge from inside):
// the line through 0 across the nearest edge's (face's) outward normal, so an agent whose goal
// lies deeper does not go deeper, even with a neighbour coming in behind it.
TEST(OrcaObstacles, InsideAnObstacleGoesNoDeeper) {
  const nlohmann::json doc = {
      {"name", "inside"}, {"dimension", 2}, {"workspace", {{"none", nlohmann::json::object()}}},
      {"r", 0.5}, {"d_c", 1.2}, {"dt", 0.05}, {"t_end", 10.0}, {"fence", false}, {"controller", "orca"},
      {"agents", {{{"start", {-20.0, 0.0}}, {"goal", {-20.0, 5.0}}}, {{"start", {-30.0, 0.0}}, {"goal", {-30.0, 5.0}}},
                  {{"start", {-40.0, 0.0}}, {"goal", {-40.0, 5.0}}}}},
      {"obstacles", {{{"polygon", {{0.0, 0.0}, {10.0, 0.0}, {10.0, 10.0}, {0.0, 10.0}}}},
                     {{"box", {{"min", {20.0, 0.0}}, {"max", {30.0, 10.0}}}}}}}};
  const Scenario s = scenario_from_json(doc, "test");
  const ObstacleMap map(s);
  const auto controller = make_controller("orca", s, "test");
  // agent 0 inside the polygon near its edge x = 0, agent 1 inside the box near x = 20, both
  // steering deeper (+x); agent 2 just outside the polygon, coming in at agent 0 from the left
  State st;
  st.x = {1.0, 5.0, 21.0, 5.0, -0.2, 5.0};
  st.v = {0.0, 0.0, 0.0, 0.0, 2.0, 0.0};
  st.arrived.assign(3, 0);
  test::Surroundings env;
  env.index(s, st);
  st.target = {9.0, 5.0, 29.0, 5.0, 9.0, 5.0};
  std::vector<double> v(6, 0.0);
  ControlStats stats;
  auto ws = controller->make_workspace(s);
  controller->compute({s, st, env.nb, env.grid, false, map}, ws.get(), v, stats);
  EXPECT_LE(v[0], 1e-12) << "inside the polygon: deeper along +x";
  EXPECT_LE(v[2], 1e-12) << "inside the box: deeper along +x";
  for (const double c : v) EXPECT_TRUE(std::isfinite(c));
}

}  // namespace
}  // namespace ftnav
