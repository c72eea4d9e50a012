// gradient (src/controllers/gradient.cpp): eq. 5's first term alone, against its restatement
// (tests/eq5_test_util.hpp, g checked against finite differences of barrier_value there and in
// lbf_paper_test):
//  - random configurations of 2 and 5 agents, 2D and 3D, random k1 and alpha: each agent's
//    v_i = -k1 ||g||^(alpha-1) g against its nearest agent, to 1e-12; the sensed velocities
//    (State::v) change nothing; no counter moves;
//  - a static nearest agent is a neighbour like any other; an agent on its goal gets 0;
//  - at Lemma 4's critical point (g = 0 away from the goal) the law stalls: v ~ 0.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "eq5_test_util.hpp"

namespace ftnav {
namespace {

using test::close;
using test::Eq5;
using test::eq5_terms;
using test::VectorXd;
using test::World;

using test::agent;

template <int D>
void random_configurations(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = trial % 2 ? 5 : 2;
    World w = test::random_world(D, n, rng);
    ControlStats stats;
    const std::vector<double> v = w.compute("gradient", nlohmann::json::object(), stats);
    EXPECT_EQ(stats, ControlStats{});
    for (std::size_t i = 0; i < n; ++i) {
      // the nearest agent, by brute force
      std::size_t j = n;
      for (std::size_t k = 0; k < n; ++k)
        if (k != i && (j == n || (w.x(k) - w.x(i)).norm() < (w.x(j) - w.x(i)).norm())) j = k;
      ASSERT_EQ(w.around.nb.nearest[i], j);
      const Eq5 t = eq5_terms(w.scenario.params, w.x(i), w.goal(i), w.x(j));
      EXPECT_TRUE(close(agent(v, i, D), t.nominal, 1e-12, t.nominal.norm())) << "trial " << trial << " agent " << i;
      // its speed is k1 ||g||^alpha
      EXPECT_NEAR(agent(v, i, D).norm(), w.scenario.params.k1 * std::pow(t.g.norm(), w.scenario.params.alpha),
                  1e-12 * t.nominal.norm());
      ++checked;
    }
    // the neighbours' sensed velocities play no part
    for (double& c : w.state.v) c = -7.0 * c + 1.0;
    ControlStats again;
    EXPECT_EQ(w.compute("gradient", nlohmann::json::object(), again), v);
  }
  EXPECT_EQ(checked, 100 * 2 + 100 * 5);
}

TEST(Gradient, IsTheGradientTermOfEq5In2D) { random_configurations<2>(11); }
TEST(Gradient, IsTheGradientTermOfEq5In3D) { random_configurations<3>(12); }

TEST(Gradient, StaticNeighbourAndGoal) {
  std::mt19937_64 rng(13);
  World w = test::random_world(2, 2, rng);
  Scenario& s = w.scenario;
  // agent 1 becomes a static agent where it stands
  const VectorXd rock = w.x(1);
  s.static_position = {w.state.x[2], w.state.x[3]};
  s.static_radius = {0.5};
  s.static_label = {"rock"};
  w.state.x.resize(2);
  w.state.v.resize(2);
  w.state.arrived.resize(1);
  s.start.resize(2);
  s.goal.resize(2);
  ControlStats stats;
  std::vector<double> v = w.compute("gradient", nlohmann::json::object(), stats);
  ASSERT_EQ(w.around.nb.nearest[0], 1u);
  // the barrier against a static agent of its own radius: d_c is the pair's safety distance,
  // r_0 + r_s + (d_c - 2 r)
  Params pair = s.params;
  pair.d_c = s.params.r + 0.5 + (s.params.d_c - 2.0 * s.params.r);
  EXPECT_NEAR(s.safety_distance(0, 1), pair.d_c, 1e-15);
  const Eq5 t = eq5_terms(pair, w.x(0), w.goal(0), rock);
  EXPECT_TRUE(close(agent(v, 0, 2), t.nominal, 1e-12, t.nominal.norm()));
  // on its goal: 0
  s.goal = {w.state.x[0], w.state.x[1]};
  v = w.compute("gradient", nlohmann::json::object(), stats);
  EXPECT_EQ(v, (std::vector<double>{0.0, 0.0}));
}

// Lemma 4: behind the neighbour as seen from the goal, at x* = tau + 2 (||x_j - tau|| + d_c -
// 1/eps) (x_j - tau) / ||x_j - tau||, g = 0 although x* != tau: the gradient law stops there.
TEST(Gradient, StallsAtLemma4sCriticalPoint) {
  for (const int dim : {2, 3}) {
    SCOPED_TRACE(dim);
    World w;
    Scenario& s = w.scenario;
    s.dimension = dim;
    s.R = 50.0;
    const VectorXd tau = VectorXd::Zero(dim);
    VectorXd x_j = VectorXd::Zero(dim);
    x_j[0] = 6.0;
    x_j[1] = 2.0;
    const double n = x_j.norm();
    const VectorXd star = tau + 2.0 * (n + s.params.d_c - 1.0 / s.params.eps) * x_j / n;
    // the restated g vanishes there (to rounding), and the library's critical point is this one
    const Eq5 t = eq5_terms(s.params, star, tau, x_j);
    EXPECT_LT(t.g.norm(), 1e-12 * (2.0 * t.e.norm() / t.x0));
    if (dim == 2) {
      const Vec<2> lib = lemma4_critical_point<2>(Vec<2>(tau), Vec<2>(x_j), s.params.d_c, s.params.eps);
      EXPECT_NEAR((VectorXd(lib) - star).norm(), 0.0, 1e-12);
    }
    // agent 0 at x*, agent 1 (its nearest) at x_j with its goal where it is
    w.state.x.assign(star.data(), star.data() + dim);
    w.state.x.insert(w.state.x.end(), x_j.data(), x_j.data() + dim);
    s.start = w.state.x;
    s.goal.assign(tau.data(), tau.data() + dim);
    s.goal.insert(s.goal.end(), x_j.data(), x_j.data() + dim);
    w.state.v.assign(2 * dim, 0.0);
    w.state.arrived.assign(2, 0);
    w.state.target = s.goal;
    w.state.leg.assign(2, 0);
    ControlStats stats;
    const std::vector<double> v = w.compute("gradient", nlohmann::json::object(), stats);
    // ||v|| = k1 ||g||^alpha with ||g|| at rounding level: tiny against the 10 m/s or so of
    // an agent this far from its goal
    EXPECT_LT(agent(v, 0, dim).norm(), 1e-3) << "at " << star.transpose();
    EXPECT_GT(t.e.norm(), 10.0);
  }
}

}  // namespace
}  // namespace ftnav
