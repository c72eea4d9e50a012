// apf (src/controllers/apf.cpp): the velocity against central differences of the potential
// written out here, the speed limit, and runs on circle-8 and a head-on pair.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iostream>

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

using Eigen::VectorXd;

// One kinetic agent (index 0) and its surroundings for one compute().
struct World : test::Surroundings {
  Scenario scenario;
  State state;

  std::vector<double> compute(const nlohmann::json& options, ControlStats& stats) {
    scenario.options = options;
    index(scenario, state);
    auto c = make_controller("apf", scenario);
    std::vector<double> v(state.x.size(), 0.0);
    c->compute({scenario, state, nb, grid}, c->make_workspace(scenario).get(), v, stats);
    return v;
  }
};

struct Gains {
  double k_att = 1.0, d_star = 5.0, k_rep = 1.0, rho0 = 2.0;
};

// The potential the brief names, written out again (not taken from the controller), m^2/s:
//   U_att = 1/2 k_att ||e||^2                     ||e|| <= d*
//         = k_att d* (||e|| - d*/2)               otherwise      (C^1 at ||e|| = d*)
//   U_rep = 1/2 k_rep (1/rho - 1/rho0)^2          rho = ||x - x_j|| - d_c < rho0, else 0
// The velocity is -grad U.
double potential(const VectorXd& x, const VectorXd& goal, const std::vector<VectorXd>& others, double d_c,
                 const Gains& g) {
  const double e = (x - goal).norm();
  double U = e <= g.d_star ? 0.5 * g.k_att * e * e : g.k_att * g.d_star * (e - 0.5 * g.d_star);
  for (const VectorXd& o : others) {
    const double rho = (x - o).norm() - d_c;
    if (rho < g.rho0) U += 0.5 * g.k_rep * std::pow(1.0 / rho - 1.0 / g.rho0, 2);
  }
  return U;
}

VectorXd minus_gradient(const VectorXd& x, const VectorXd& goal, const std::vector<VectorXd>& others, double d_c,
                        const Gains& g) {
  const double h = 1e-6;
  VectorXd f(x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    VectorXd xp = x, xm = x;
    xp[k] += h;
    xm[k] -= h;
    f[k] = -(potential(xp, goal, others, d_c, g) - potential(xm, goal, others, d_c, g)) / (2.0 * h);
  }
  return f;
}

// Agent 0 at a random point, its goal at 1..12 m (both sides of d*), two kinetic and two
// static neighbours at clearances in (0.2, 2.6) m: some inside rho0, some beyond it.
World random_world(int dim, Random& rng, std::vector<VectorXd>& others) {
  World w;
  Scenario& s = w.scenario;
  s.dimension = dim;
  s.R = 100.0;
  s.params.dt = 1e-3;
  auto direction = [&] {
    VectorXd u(dim);
    for (;;) {
      for (int k = 0; k < dim; ++k) u[k] = 2.0 * rng.uniform() - 1.0;
      if (u.norm() > 0.1 && u.norm() <= 1.0) return VectorXd(u.normalized());
    }
  };
  VectorXd x0(dim);
  for (int k = 0; k < dim; ++k) x0[k] = 10.0 * (rng.uniform() - 0.5);
  const VectorXd goal = x0 + (1.0 + 11.0 * rng.uniform()) * direction();
  others.clear();
  for (int k = 0; k < 4; ++k) others.push_back(x0 + (s.params.d_c + 0.2 + 2.4 * rng.uniform()) * direction());
  auto push = [](std::vector<double>& to, const VectorXd& p) { to.insert(to.end(), p.data(), p.data() + p.size()); };
  push(s.start, x0);
  push(s.goal, goal);
  for (int k = 0; k < 2; ++k) {  // kinetic neighbours, goals far away
    push(s.start, others[k]);
    push(s.goal, others[k] + 50.0 * direction());
  }
  for (int k = 2; k < 4; ++k) {
    push(s.static_position, others[k]);
    s.static_radius.push_back(s.params.r);
    s.static_label.push_back("obstacle");
  }
  w.state.x = s.start;
  w.state.v.assign(s.start.size(), 0.0);
  w.state.arrived.assign(s.N(), 0);
  w.state.target = s.goal;
  w.state.leg.assign(s.N(), 0);
  return w;
}

// With no speed limit in reach, the velocity is minus the gradient of the potential.
TEST(Apf, VelocityIsMinusTheGradientOfThePotential) {
  int repelled = 0, conic = 0;
  for (int dim = 2; dim <= 3; ++dim)
    for (std::uint64_t seed = 1; seed <= 100; ++seed) {
      Random rng(seed * 31 + dim);
      std::vector<VectorXd> others;
      World w = random_world(dim, rng, others);
      const Gains g{0.5 + rng.uniform(), 2.0 + 6.0 * rng.uniform(), 0.1 + rng.uniform(), 1.0 + rng.uniform()};
      ControlStats stats;
      const auto v = w.compute({{"k_att", g.k_att},
                                {"attractive_radius", g.d_star},
                                {"k_rep", g.k_rep},
                                {"rho0", g.rho0},
                                {"max_speed", 1e9}},
                               stats);
      const VectorXd u = Eigen::Map<const VectorXd>(v.data(), dim);
      const VectorXd x = Eigen::Map<const VectorXd>(w.scenario.start.data(), dim);
      const VectorXd goal = Eigen::Map<const VectorXd>(w.scenario.goal.data(), dim);
      const VectorXd ref = minus_gradient(x, goal, others, w.scenario.params.d_c, g);
      const std::string where = "dim " + std::to_string(dim) + " seed " + std::to_string(seed);
      EXPECT_LE((u - ref).norm(), 1e-6 * (1.0 + ref.norm())) << where;
      EXPECT_EQ(stats.singular_events, 0) << where;
      for (const VectorXd& o : others) repelled += (x - o).norm() - w.scenario.params.d_c < g.rho0;
      conic += (x - goal).norm() > g.d_star;
    }
  EXPECT_GT(repelled, 200);  // repulsion is exercised, and so is each side of d*
  EXPECT_GT(conic, 40);
  EXPECT_LT(conic, 160);
}

// The speed limit scales the field down and keeps its direction.
TEST(Apf, SpeedLimitKeepsTheDirection) {
  int limited = 0;
  for (int dim = 2; dim <= 3; ++dim)
    for (std::uint64_t seed = 1; seed <= 100; ++seed) {
      Random rng(seed * 17 + dim);
      std::vector<VectorXd> others;
      World w = random_world(dim, rng, others);
      const double max_speed = 0.2 + 3.0 * rng.uniform();
      ControlStats stats;
      const auto v = w.compute({{"max_speed", max_speed}}, stats);
      const VectorXd u = Eigen::Map<const VectorXd>(v.data(), dim);
      const VectorXd x = Eigen::Map<const VectorXd>(w.scenario.start.data(), dim);
      const VectorXd goal = Eigen::Map<const VectorXd>(w.scenario.goal.data(), dim);
      // the defaults: k_att 1, d* = max_speed / k_att, k_rep 1, rho0 = d_c
      const VectorXd ref = minus_gradient(x, goal, others, w.scenario.params.d_c,
                                          Gains{1.0, max_speed, 1.0, w.scenario.params.d_c});
      const std::string where = "dim " + std::to_string(dim) + " seed " + std::to_string(seed);
      EXPECT_LE(u.norm(), max_speed * (1.0 + 1e-12)) << where;
      if (ref.norm() > max_speed * (1.0 + 1e-6)) {
        ++limited;
        EXPECT_NEAR(u.norm(), max_speed, 1e-9 * max_speed) << where;
        EXPECT_LE((u.normalized() - ref.normalized()).norm(), 1e-6) << where;
      } else if (ref.norm() < max_speed * (1.0 - 1e-6)) {
        EXPECT_LE((u - ref).norm(), 1e-6 * (1.0 + ref.norm())) << where;
      }
    }
  EXPECT_GT(limited, 40);
}

// Inside the safety distance the clearance is floored at rho_floor: finite, and straight away
// from the neighbour at full speed once repulsion dominates; coincident centres count singular.
TEST(Apf, InsideTheSafetyDistancePushesStraightAway) {
  World w;
  Scenario& s = w.scenario;
  s.dimension = 2;
  s.R = 100.0;
  s.start = {0.0, 0.0, 1.5, 0.0, 0.0, 0.0};  // agent 1 at 1.5 m < d_c, agent 2 on agent 0
  s.goal = {20.0, 0.0, 30.0, 0.0, -20.0, 0.0};
  w.state.x = s.start;
  w.state.v.assign(6, 0.0);
  w.state.arrived = {0, 0, 0};
  ControlStats stats;
  const auto v = w.compute(nlohmann::json::object(), stats);
  // agents 0 and 2 coincide: no direction from each other, counted; agent 1 pushes both to -x
  EXPECT_EQ(stats.singular_events, 2);
  EXPECT_NEAR(v[0], -5.0, 1e-9);
  EXPECT_NEAR(v[1], 0.0, 1e-9);
  EXPECT_NEAR(v[2], 5.0, 1e-9);  // agent 1: away from both, towards its goal too
  for (double c : v) EXPECT_TRUE(std::isfinite(c));
}

Summary run_doc(const nlohmann::json& doc) {
  Scenario s = scenario_from_json(doc, "test");
  Simulation sim(s, "apf");
  sim.run(nullptr, 0);
  return sim.summary();
}

// circle-8: eight agents meet in the middle. What apf must do there is not collide; a
// symmetric field may stop agents in a local minimum (reported, not asserted away).
TEST(Apf, Circle8WithoutCollision) {
  std::string source;
  const Summary s = run_doc(load_document("circle-8", source));
  EXPECT_EQ(s.counters.collisions, 0);
  EXPECT_FALSE(s.diverged);
  EXPECT_EQ(s.counters.left_workspace, 0);
  std::cout << "[ apf circle-8 ] arrived " << s.arrived << "/" << s.agents << ", min_distance "
            << s.min_distance << ", safety_violations " << s.counters.safety_violations << ", t_final "
            << s.t_final << " s\n";
}

// An exactly head-on pair is the textbook local minimum: they stop facing each other, apart.
// With a lateral offset the field turns them past each other and both arrive.
TEST(Apf, HeadOnPairStopsApartOrPasses) {
  auto head_on = [](double offset) {
    return nlohmann::json{{"name", "head-on"},     {"dimension", 2}, {"R", 30.0},  {"r", 0.99},
                          {"d_c", 2.0},           {"goal_tolerance", 1e-3},     {"dt", 1e-3},
                          {"t_end", 30.0},
                          {"agents", {{{"start", {-10.0, 0.0}}, {"goal", {10.0, 0.0}}},
                                      {{"start", {10.0, offset}}, {"goal", {-10.0, offset}}}}}};
  };
  const Summary exact = run_doc(head_on(0.0));
  EXPECT_EQ(exact.counters.collisions, 0);
  EXPECT_EQ(exact.counters.safety_violations, 0);
  EXPECT_EQ(exact.arrived, 0u);
  const Summary offset = run_doc(head_on(1.0));
  EXPECT_EQ(offset.counters.collisions, 0);
  EXPECT_TRUE(offset.all_arrived);
}

TEST(Apf, RejectsBadOptions) {
  std::string source;
  Scenario s = scenario_from_json(load_document("circle-8", source), source);
  s.options = {{"rho0", 0.0}};
  EXPECT_THROW(make_controller("apf", s), InputError);
  s.options = {{"max_speed", -1.0}};
  EXPECT_THROW(make_controller("apf", s), InputError);
  s.options = {{"k_rep", "big"}};
  EXPECT_THROW(make_controller("apf", s), InputError);
}

}  // namespace
}  // namespace ftnav
