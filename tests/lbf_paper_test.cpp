// lbf-paper (src/controllers/lbf_paper.cpp): the paper's eq. 5 against its restatement here
// (tests/eq5_test_util.hpp), with g checked against finite differences of the barrier's
// definition (barrier_value, eq. 4):
//  - random two-agent configurations, 2D and 3D, random k1 and alpha, random sensed v_j
//    (State::v): v_i = -k1 ||g||^(alpha-1) g + gamma v_j to 1e-9 of the terms' size;
//  - a static neighbour (v_j = 0) leaves the gradient term alone; an agent at its goal gets 0;
//  - the singular guard: where g . v_j is numerically 0 (|g . v_j| <= 1e-12 ||g|| ||v_j||) the
//    compensation is dropped and one singular event is counted, and just outside the guard
//    the division is done;
//  - neighbor_velocity = "simultaneous": the velocities written are a fixed point of eq. 5 for
//    a mutual pair, and a follower uses its leader's velocity of the same instant.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "eq5_test_util.hpp"

namespace ftnav {
namespace {

using test::close;
using test::Eq5;
using test::eq5_gamma;
using test::eq5_terms;
using test::VectorXd;
using test::World;

using test::agent;

// eq. 5 for agent i of w with the neighbour j and its velocity v_j.
VectorXd eq5(const World& w, std::size_t i, const VectorXd& x_j, const VectorXd& v_j, double* scale = nullptr) {
  const Eq5 t = eq5_terms(w.scenario.params, w.x(i), w.goal(i), x_j);
  const double gamma = v_j.norm() > 0.0 ? eq5_gamma(t, v_j) : 0.0;
  if (scale) *scale = t.nominal.norm() + std::abs(gamma) * v_j.norm();
  return t.nominal + gamma * v_j;
}

template <int D>
void random_pairs(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int checked = 0;
  double worst_fd = 0.0;
  for (int trial = 0; trial < 400; ++trial) {
    World w = test::random_world(D, 2, rng);
    ControlStats stats;
    const std::vector<double> v = w.compute("lbf-paper", nlohmann::json::object(), stats);
    EXPECT_EQ(stats.singular_events, 0);
    for (std::size_t i = 0; i < 2; ++i) {
      const std::size_t j = 1 - i;
      ASSERT_EQ(w.around.nb.nearest[i], j);
      // g as restated against the finite differences of B_i
      const Eq5 t = eq5_terms(w.scenario.params, w.x(i), w.goal(i), w.x(j));
      const VectorXd fd = test::barrier_gradient_fd<D>(w.scenario.params, w.x(i), w.goal(i), w.x(j));
      // relative to the size of g's two terms (g itself vanishes at Lemma 4's critical point)
      worst_fd = std::max(worst_fd, (fd - t.g).norm() / (2.0 * t.e.norm() / t.x0));
      double scale = 0.0;
      const VectorXd expected = eq5(w, i, w.x(j), w.sensed(j), &scale);
      EXPECT_TRUE(close(agent(v, i, D), expected, 1e-9, scale)) << "trial " << trial << " agent " << i;
      ++checked;
    }
  }
  EXPECT_LT(worst_fd, 1e-6) << "the restated g is not the gradient of barrier_value";
  EXPECT_EQ(checked, 800);
}

TEST(LbfPaper, RandomPairsFollowEq5In2D) { random_pairs<2>(1); }
TEST(LbfPaper, RandomPairsFollowEq5In3D) { random_pairs<3>(2); }

// The nearest agent is static: v_j = 0, only the gradient term; at the goal: 0.
TEST(LbfPaper, StaticNeighbourGivesTheGradientTermAndTheGoalZero) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    World w = test::random_world(2, 2, rng);
    // agent 1 becomes a static agent at its place: one kinetic agent and one static
    Scenario& s = w.scenario;
    s.static_position = {w.state.x[2], w.state.x[3]};
    s.static_radius = {s.params.r};
    s.static_label = {"rock"};
    const VectorXd rock = agent(w.state.x, 1, 2);
    w.state.x.resize(2);
    w.state.v.resize(2);
    w.state.arrived.resize(1);
    s.start.resize(2);
    s.goal.resize(2);
    ControlStats stats;
    const std::vector<double> v = w.compute("lbf-paper", nlohmann::json::object(), stats);
    ASSERT_EQ(w.around.nb.nearest[0], 1u);  // the static agent, numbered N + 0
    const Eq5 t = eq5_terms(s.params, w.x(0), w.goal(0), rock);
    EXPECT_TRUE(close(agent(v, 0, 2), t.nominal, 1e-12, t.nominal.norm())) << trial;
    EXPECT_EQ(stats.singular_events, 0);
  }
  // an agent on its goal gets 0 whatever its neighbour does
  World w = test::random_world(2, 2, rng);
  w.scenario.goal[0] = w.state.x[0];
  w.scenario.goal[1] = w.state.x[1];
  ControlStats stats;
  const std::vector<double> v = w.compute("lbf-paper", nlohmann::json::object(), stats);
  EXPECT_EQ(v[0], 0.0);
  EXPECT_EQ(v[1], 0.0);
}

// A sensed v_j at cos(angle to g) = c: v_j = 2 (c ghat + sqrt(1 - c^2) n), n orthogonal to g.
template <int D>
void singular_guard() {
  std::mt19937_64 rng(4);
  int singular = 0, divided = 0;
  for (int trial = 0; trial < 40; ++trial) {
    World w = test::random_world(D, 2, rng);
    // agent 1 senses agent 0 standing still: only agent 0 divides
    w.state.v[0 * D + 0] = w.state.v[0 * D + 1] = 0.0;
    if (D == 3) w.state.v[2] = 0.0;
    const Eq5 t = eq5_terms(w.scenario.params, w.x(0), w.goal(0), w.x(1));
    const VectorXd ghat = t.g.normalized();
    VectorXd other = VectorXd::Zero(D);
    other[0] = -ghat[1];
    other[1] = ghat[0];
    if (D == 3) {  // any direction orthogonal to g: a random one, made orthogonal
      for (int k = 0; k < D; ++k) other[k] = std::normal_distribution<double>()(rng);
      other -= other.dot(ghat) * ghat;
    }
    other.normalize();
    for (const double c : {0.0, 1e-13, -3e-13, 1e-9, -1e-8}) {
      SCOPED_TRACE(testing::Message() << "trial " << trial << " cos " << c);
      const VectorXd v_j = 2.0 * (c * ghat + std::sqrt(1.0 - c * c) * other);
      Eigen::Map<VectorXd>(&w.state.v[1 * D], D) = v_j;
      ControlStats stats;
      const std::vector<double> v = w.compute("lbf-paper", nlohmann::json::object(), stats);
      if (std::abs(c) <= 1e-12) {  // within the guard: the gradient term alone, one event
        EXPECT_EQ(stats.singular_events, 1);
        EXPECT_TRUE(close(agent(v, 0, D), t.nominal, 1e-12, t.nominal.norm()));
        ++singular;
      } else {  // outside: gamma ~ 1/c, huge; g . v_j has a relative rounding of ~1e-16 / c
        EXPECT_EQ(stats.singular_events, 0);
        double scale = 0.0;
        const VectorXd expected = eq5(w, 0, w.x(1), v_j, &scale);
        EXPECT_TRUE(close(agent(v, 0, D), expected, 1e-6, scale));
        EXPECT_GT(agent(v, 0, D).norm(), 1e3 * t.nominal.norm());  // the division was done
        ++divided;
      }
    }
  }
  EXPECT_EQ(singular, 120);
  EXPECT_EQ(divided, 80);
}

TEST(LbfPaper, SingularGuardIn2D) { singular_guard<2>(); }
TEST(LbfPaper, SingularGuardIn3D) { singular_guard<3>(); }

// Simultaneous: three agents on a line, A - B mutual nearest, C's nearest B (gaps g and
// 1.3 g). The pair is solved by fixed-point iteration of eq. 5, C is eq. 5 with v_B of the
// same instant, and the sensed velocities (State::v) play no part:
//  - C: v_C = f_C(v_B), always;
//  - the pair: the iteration ends with v_j = f_j(v_i) for one of them (its last update), and
//    where it converged (no singular event) v_i = f_i(v_j) too: a fixed point; where it did not,
//    exactly two singular events are counted (the iteration often does not: eq. 5 is not a
//    contraction; here in about 1 case of 6 at g = 4 m, 1 of 2 at g = 16 m).
TEST(LbfPaper, SimultaneousIsAFixedPointOfEq5) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int converged = 0, not_converged = 0;
  for (const double gap : {4.0, 8.0, 16.0})
    for (int trial = 0; trial < 50; ++trial) {
      SCOPED_TRACE(testing::Message() << "gap " << gap << " trial " << trial);
      World w = test::random_world(2, 3, rng);
      const double a = std::numbers::pi * u(rng);
      const VectorXd dir = (VectorXd(2) << std::cos(a), std::sin(a)).finished();
      const VectorXd o = (VectorXd(2) << 5.0 * u(rng), 5.0 * u(rng)).finished();
      const double along[3] = {0.0, gap, 2.3 * gap};
      for (int i = 0; i < 3; ++i) Eigen::Map<VectorXd>(&w.state.x[2 * i], 2) = o + along[i] * dir;
      w.scenario.start = w.state.x;
      ControlStats stats;
      const nlohmann::json simultaneous = {{"neighbor_velocity", "simultaneous"}};
      const std::vector<double> v = w.compute("lbf-paper", simultaneous, stats);
      ASSERT_EQ(w.around.nb.nearest, (std::vector<std::size_t>{1, 0, 1}));
      std::fill(w.state.v.begin(), w.state.v.end(), 0.0);
      ControlStats again;
      EXPECT_EQ(w.compute("lbf-paper", simultaneous, again), v);

      const VectorXd vA = agent(v, 0, 2), vB = agent(v, 1, 2), vC = agent(v, 2, 2);
      if (!vA.allFinite() || !vB.allFinite()) {  // the iteration ran away
        EXPECT_EQ(stats.singular_events, 2);
        ++not_converged;
        continue;
      }
      double sC = 0.0, sA = 0.0, sB = 0.0;
      const VectorXd fC = eq5(w, 2, w.x(1), vB, &sC), fA = eq5(w, 0, w.x(1), vB, &sA), fB = eq5(w, 1, w.x(0), vA, &sB);
      EXPECT_TRUE(close(vC, fC, 1e-12, sC));
      const bool a_last = (vA - fA).norm() <= 1e-12 * sA, b_last = (vB - fB).norm() <= 1e-12 * sB;
      EXPECT_TRUE(a_last || b_last) << "neither of the pair is eq. 5 of the other's velocity";
      if (stats.singular_events == 0) {
        // stopped at a relative change of 1e-12: the residual is that times eq. 5's sensitivity to v_j
        EXPECT_TRUE(close(vA, fA, 1e-8, sA));
        EXPECT_TRUE(close(vB, fB, 1e-8, sB));
        ++converged;
      } else {
        EXPECT_EQ(stats.singular_events, 2);
        ++not_converged;
      }
    }
  EXPECT_GE(converged, 20) << "too few configurations converged to test the fixed point";
  EXPECT_GE(not_converged, 20);
}

}  // namespace
}  // namespace ftnav
