// Pairs that come too close within a step, not only at its ends, are counted (issue 16, item
// 10): two agents that swap places in one straight step pass through each other at the
// origin; before, summary.json reported 0 collisions and 0 safety violations for them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>
#include <vector>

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

// Each agent a fixed random velocity (from its index): a share `fast` of them 50-500 m/s (5-50 m
// per step of 0.1 s), the others 0-5 m/s, so that the metrics take both ways: the disk search of
// slow agents and the segment search of fast ones (src/step.cpp, fast_candidates).
class Scatter final : public Controller {
 public:
  Scatter(double fast, double scale) : fast_(fast), scale_(scale) {}
  std::string_view name() const override { return "test-scatter"; }
  bool uses_barrier() const override { return false; }
  void compute(const ControlInput& in, ControllerWorkspace*, std::span<double> v, ControlStats&) const override {
    for (std::size_t i = 0; i < in.scenario.N(); ++i) {
      std::mt19937_64 rng(i);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      const bool fast = u(rng) < fast_;
      const double speed = fast ? (50.0 + 450.0 * u(rng)) * scale_ : 5.0 * u(rng), a = 2.0 * std::acos(-1.0) * u(rng);
      v[2 * i] = speed * std::cos(a);
      v[2 * i + 1] = speed * std::sin(a);
    }
  }

 private:
  double fast_, scale_;
};

const bool scatter_registered = [] {
  register_controller({"test-scatter", "fixed random velocities (tests/within_step_test.cpp)",
                       {OptionSpec::number("fast", "0.1", 0.0, 1.0, "share of fast agents"),
                        OptionSpec::number("scale", "1", 1.0, 1e300, "fast agents' speed factor")},
                       [](const Scenario&, const OptionReader& o) {
                         return std::make_unique<Scatter>(o.number("fast", 0.1), o.number("scale", 1.0));
                       }});
  return true;
}();

struct Frames final : Recorder {
  std::vector<std::vector<double>> x;
  void record(const Frame& f) override { x.emplace_back(f.x.begin(), f.x.end()); }
};

// The counters, pair by pair from the recorded frames: below the safety distance (contact:
// below r_i + r_j) at a frame, or else, clear at both ends, within the straight step before it
// deeper than 1e-6 sd (src/step.cpp's closed form, restated).
std::pair<long long, long long> brute_force(const Scenario& s, const std::vector<std::vector<double>>& x) {
  const std::size_t n = s.N(), m = s.M();
  long long below = 0, contact = 0;
  auto at = [&](const std::vector<double>& f, std::size_t j, int k) {
    return j < n ? f[2 * j + k] : s.static_position[2 * (j - n) + k];
  };
  for (std::size_t f = 0; f < x.size(); ++f)
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n + m; ++j) {
        const double sd = s.safety_distance(i, j), rr = s.radius_of(i) + s.radius_of(j);
        const double dx = at(x[f], i, 0) - at(x[f], j, 0), dy = at(x[f], i, 1) - at(x[f], j, 1);
        const double d = std::hypot(dx, dy);
        if (d < sd) {
          ++below;
          contact += d < rr;
          continue;
        }
        if (f == 0) continue;
        const double px = at(x[f - 1], i, 0) - at(x[f - 1], j, 0), py = at(x[f - 1], i, 1) - at(x[f - 1], j, 1);
        if (std::hypot(px, py) < sd) continue;  // counted at the frame before
        const double qx = dx - px, qy = dy - py, qq = qx * qx + qy * qy;
        if (qq == 0.0) continue;
        const double t = std::clamp(-(px * qx + py * qy) / qq, 0.0, 1.0);
        const double dm = std::hypot(px + t * qx, py + t * qy);
        below += dm < sd * (1.0 - 1e-6);
        contact += dm < rr;
      }
  return {below, contact};
}

void expect_counts_as_brute_force(double fast, std::size_t n, double scale = 1.0) {
  (void)scatter_registered;
  nlohmann::json doc = {{"name", "scatter"}, {"R", 60}, {"dt", 0.1}, {"t_end", 0.5}, {"controller", "test-scatter"},
                        {"fence", false}, {"options", {{"fast", fast}, {"scale", scale}}},
                        {"generator", {{"type", "random"}, {"count", n}, {"radius", {0.5, 1.2}}}}, {"seed", 3},
                        {"static_agents", {{{"position", {0, 0}}, {"radius", 1.5}}, {{"position", {20, -10}}}}}};
  Simulation sim(scenario_from_json(doc, "within_step_test"));
  Frames frames;
  sim.set_recorder(&frames, 1);
  sim.run();
  const Summary s = sim.summary();
  ASSERT_EQ(frames.x.size(), static_cast<std::size_t>(s.steps) + 1);
  const auto [below, contact] = brute_force(sim.scenario(), frames.x);
  EXPECT_GT(below, 0);
  EXPECT_EQ(s.counters.safety_violations, below);
  EXPECT_EQ(s.counters.collisions, contact);
}

TEST(WithinStep, FewFastAgentsAmongSlowOnesAreCountedAsByBruteForce) { expect_counts_as_brute_force(0.05, 400); }

TEST(WithinStep, MostlyFastAgentsAreCountedAsByBruteForce) { expect_counts_as_brute_force(0.9, 400); }

// beyond kFastBrute (1024) fast agents the threshold rises to keep 1024 of them; the same counts
TEST(WithinStep, MoreFastAgentsThanThePairwiseBoundAreCountedAsByBruteForce) {
  expect_counts_as_brute_force(1.0, 1200);
}

// agents that diverge (steps of 5e8 to 5e9 m: the paper's law among obstacles without a workspace
// bound): their segments cross the swarm's grid billions of cells long, and every agent is
// taken instead of a query per cell (a run of lbf-paper on rvo2-blocks once took minutes per step)
TEST(WithinStep, StepsOfBillionsOfMetresAreCountedAsByBruteForce) { expect_counts_as_brute_force(0.05, 400, 1e8); }

}  // namespace
}  // namespace ftnav
