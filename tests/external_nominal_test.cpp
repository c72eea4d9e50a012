// lbf with the caller's nominal (option nominal "external", Simulation::set_nominal and
// set_nominal_source): a nominal that keeps every clearance row is applied unchanged, one that
// does not is changed to the nearest that does, and a user's own go-to-goal law at 1 m/s runs
// without a pair below its safety distance; a new nominal evaluates the velocity alone, with
// the bits of a full evaluation (State::nominal_stale against State::stale).
#include <gtest/gtest.h>

#include <cmath>

#include "ftnav/ftnav.hpp"

namespace ftnav {
namespace {

Scenario two_agents(double gap) {
  return scenario_from_json({{"name", "external"}, {"R", 30}, {"dt", 0.01}, {"t_end", 60}, {"controller", "lbf"},
                             {"options", {{"nominal", "external"}}},
                             {"agents",
                              {{{"start", {-gap / 2, 0}}, {"goal", {10, 0}}}, {{"start", {gap / 2, 0}}, {"goal", {-10, 0}}}}}},
                            "external_nominal_test");
}

TEST(ExternalNominal, ANominalThatKeepsTheRowsIsAppliedUnchanged) {
  Simulation sim(two_agents(20.0));  // far apart: no clearance row binds
  const std::vector<double> nominal = {0.3, -0.7, -1.1, 0.2};
  sim.set_nominal(nominal);
  sim.settle();
  EXPECT_EQ(sim.state().velocity, nominal);
  EXPECT_EQ(sim.state().control.infeasible_events, 0);
}

TEST(ExternalNominal, ANominalIntoANeighbourIsCutToTheNearestThatKeepsTheClearanceRow) {
  Simulation sim(two_agents(2.5));  // 0.5 m above d_c = 2, heading into each other at 10 m/s
  const std::vector<double> nominal = {10.0, 0.0, -10.0, 0.0};
  sim.set_nominal(nominal);
  sim.settle();
  const auto& v = sim.state().velocity;
  // the mutual pair's row, solved jointly: -u.(v_i - v_j) <= kappa (d - d_c'), symmetric
  const double kappa = 5.0, d = 2.5, floor = 2.0 * (1.0 + 1e-6);
  EXPECT_NEAR(v[0] - v[2], kappa * (d - floor), 1e-9);
  EXPECT_NEAR(v[0], -v[2], 1e-12);
  EXPECT_NEAR(v[1], 0.0, 1e-12);
}

TEST(ExternalNominal, AUsersGoToGoalLawRunsWithoutAPairBelowItsSafetyDistance) {
  // eight agents on a circle to the opposite points, the user's law: 1 m/s straight to the goal
  nlohmann::json agents = nlohmann::json::array();
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * M_PI * k / 8;
    agents.push_back({{"start", {10 * std::cos(a), 10 * std::sin(a)}}, {"goal", {-10 * std::cos(a), -10 * std::sin(a)}}});
  }
  Simulation sim(scenario_from_json({{"name", "circle-external"}, {"R", 20}, {"dt", 0.02}, {"t_end", 120},
                                     {"controller", "lbf"}, {"options", {{"nominal", "external"}}}, {"agents", agents}},
                                    "external_nominal_test"));
  sim.set_nominal_source([](const State& st, std::span<double> v) {
    for (std::size_t i = 0; i < st.x.size() / 2; ++i) {
      const double ex = st.target[2 * i] - st.x[2 * i], ey = st.target[2 * i + 1] - st.x[2 * i + 1];
      const double e = std::hypot(ex, ey);
      if (e > 0) {
        v[2 * i] = std::min(1.0, e / 0.02) * ex / e;
        v[2 * i + 1] = std::min(1.0, e / 0.02) * ey / e;
      }
    }
  });
  sim.run();
  const Summary s = sim.summary();
  EXPECT_EQ(s.counters.safety_violations, 0);
  EXPECT_GE(s.min_distance, 2.0);
  EXPECT_GT(s.counters.rejected_steps + s.steps, 0);
  // the symmetric circle deadlocks a plain go-to-goal law: report what it reached, do not hide it
  RecordProperty("arrived", static_cast<int>(s.arrived));
}

// the user's law of the test above, turned by 20 degrees at agents of odd index
void turned_go_to_goal(const State& st, std::span<double> v) {
  const double c = std::cos(0.35), s = std::sin(0.35);
  for (std::size_t i = 0; i < st.x.size() / 2; ++i) {
    const double ex = st.target[2 * i] - st.x[2 * i], ey = st.target[2 * i + 1] - st.x[2 * i + 1];
    const double e = std::hypot(ex, ey), k = e > 0 ? std::min(1.5, e / 0.02) / e : 0.0;
    v[2 * i] = i % 2 ? k * (c * ex - s * ey) : k * ex;
    v[2 * i + 1] = i % 2 ? k * (s * ex + c * ey) : k * ey;
  }
}

TEST(ExternalNominal, ANewNominalGivesTheVelocityOfAFullEvaluation) {
  // circle-16 at 2 m/s with the caller's nominal: one state refreshed for its nominal only
  // (nominal_stale: the velocity from the grid, neighbours and B it had), one evaluated anew
  // (stale) every step; their states must agree bit for bit, counters included
  Overrides o;
  o.settings = {"options.nominal=external", "max_speed=2", "t_end=20"};
  const Model model(resolve_scenario("circle-16", o), "lbf");
  State a, b;
  Workspace wa(model), wb(model);
  init(model, a, wa);
  init(model, b, wb);
  std::vector<double> nominal(a.x.size());
  int cut = 0;  // steps at which the rows changed the nominal of some agent
  for (int k = 0; k < 20000 && !a.stopped(); ++k) {
    turned_go_to_goal(a, nominal);
    a.nominal = nominal;
    a.nominal_stale = true;
    b.nominal = nominal;
    b.stale = true;
    step(model, a, wa);
    step(model, b, wb);
    cut += a.v != nominal;
    ASSERT_EQ(a.x, b.x) << "step " << k;
    ASSERT_EQ(a.velocity, b.velocity) << "step " << k;
    ASSERT_EQ(a.v, b.v) << "step " << k;
    ASSERT_EQ(a.counters, b.counters) << "step " << k;
    ASSERT_EQ(a.control, b.control) << "step " << k;
    ASSERT_EQ(a.stop_reason, b.stop_reason);
  }
  EXPECT_GT(a.steps, 1000);
  EXPECT_GT(cut, 100) << "the rows hardly bound: the test would not see a difference";
}

TEST(ExternalNominal, AWrongSizeOrANonFiniteNominalIsRefused) {
  Simulation sim(two_agents(20.0));
  const std::vector<double> short_one = {1.0, 2.0, 3.0}, bad = {1.0, NAN, 0.0, 0.0};
  EXPECT_THROW(sim.set_nominal(short_one), InputError);
  EXPECT_THROW(sim.set_nominal(bad), InputError);
  EXPECT_TRUE(sim.state().nominal.empty());
}

}  // namespace
}  // namespace ftnav
