// Pairs that come too close within a step, not only at its ends, are counted (issue 16, item
// 10): two agents that swap places in one straight step pass through each other at the
// origin; before, summary.json reported 0 collisions and 0 safety violations for them.
#include <gtest/gtest.h>

#include <cmath>

#include "ftnav/ftnav.hpp"

namespace ftnav {
namespace {

// Every agent straight at its goal at 60 m/s: with dt = 0.1 s, 6 m in one step.
class Jump final : public Controller {
 public:
  std::string_view name() const override { return "test-jump"; }
  bool uses_barrier() const override { return false; }
  void compute(const ControlInput& in, ControllerWorkspace*, std::span<double> v, ControlStats&) const override {
    const std::size_t dim = static_cast<std::size_t>(in.scenario.dimension);
    for (std::size_t i = 0; i < in.scenario.N(); ++i) {
      double e2 = 0.0;
      for (std::size_t k = 0; k < dim; ++k) e2 += std::pow(in.state.target[i * dim + k] - in.state.x[i * dim + k], 2);
      const double e = std::sqrt(e2);
      for (std::size_t k = 0; k < dim; ++k)
        v[i * dim + k] = e > 0.0 ? 60.0 * (in.state.target[i * dim + k] - in.state.x[i * dim + k]) / e : 0.0;
    }
  }
};

const bool registered = [] {
  register_controller({"test-jump", "straight at the goal at 60 m/s (tests/within_step_test.cpp)", {},
                       [](const Scenario&, const OptionReader&) { return std::make_unique<Jump>(); }});
  return true;
}();

Summary run(const nlohmann::json& agents, const nlohmann::json& statics = nlohmann::json::array()) {
  (void)registered;
  Simulation sim(scenario_from_json({{"name", "jump"}, {"R", 20}, {"dt", 0.1}, {"t_end", 1}, {"controller", "test-jump"},
                                     {"fence", false}, {"agents", agents}, {"static_agents", statics}},
                                    "within_step_test"));
  sim.run();
  return sim.summary();
}

TEST(WithinStep, TwoAgentsThatSwapInOneStepPassThroughEachOtherAndAreCounted) {
  const Summary s = run({{{"start", {-3, 0}}, {"goal", {3, 0}}}, {{"start", {3, 0}}, {"goal", {-3, 0}}}});
  EXPECT_TRUE(s.all_arrived);
  EXPECT_EQ(s.steps, 1);
  EXPECT_EQ(s.counters.safety_violations, 1);  // one pair-step below d_c, inside the step
  EXPECT_EQ(s.counters.collisions, 1);         // and below r_i + r_j: they met at the origin
}

TEST(WithinStep, AnAgentThatJumpsAcrossAStaticAgentIsCounted) {
  const Summary s = run({{{"start", {-3, 0}}, {"goal", {3, 0}}}, {{"start", {0, 10}}, {"goal", {0, 12}}}},
                        {{{"position", {0, 0.5}}, {"radius", 0.99}}});
  EXPECT_EQ(s.counters.collisions, 1);  // the first agent passes 0.5 m from the static one's centre
}

TEST(WithinStep, PairsThatStayClearDuringTheStepAreNotCounted) {
  // parallel lanes 3 m apart (d_c = 2): never closer than 3 m
  const Summary s = run({{{"start", {-3, 0}}, {"goal", {3, 0}}}, {{"start", {3, 3}}, {"goal", {-3, 3}}}});
  EXPECT_EQ(s.counters.safety_violations, 0);
  EXPECT_EQ(s.counters.collisions, 0);
}

}  // namespace
}  // namespace ftnav
