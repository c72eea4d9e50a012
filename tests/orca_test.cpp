// ORCA (src/controllers/orca*.cpp): the half-spaces against a brute-force velocity obstacle,
// the linear programs against brute-force enumeration, and the controller in runs.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <vector>

#include "solvers/orca_lp.hpp"  // private to the library: tested directly
#include "ftnav/controller_registry.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/controller.hpp"
#include "ftnav/error.hpp"
#include "ftnav/generators.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"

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

}  // namespace
}  // namespace ftnav
