// Threads do not change results (STYLE.md 3; Box2D's test_determinism.c): the final state of a
// short run hashes to the same value for 1, 2 and 4 threads, for every controller that
// `ftnav controllers` lists, in 2D (random-2000), 3D (random-500 in the ball) and on a ring
// (circle-3000, whose agents the grid indexes in a sparse layer, built in parallel), and for
// the adaptive count (threads 0) and a count that changes at every step. Every
// per-agent array the run keeps is compared bit for bit, and so are the summary's counters.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "ftnav/controller_registry.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/controller.hpp"
#include "neighbors.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"

namespace ftnav {
namespace {

// 64-bit FNV-1a over raw bytes
struct Hash {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t k = 0; k < n; ++k) h = (h ^ c[k]) * 1099511628211ull;
  }
  template <class T>
  void span(std::span<const T> s) { bytes(s.data(), s.size_bytes()); }
  template <class T>
  void value(const T& x) { bytes(&x, sizeof x); }
};

struct Outcome {
  std::uint64_t hash = 0;
  std::vector<double> x, v, v_next, B;
  std::int64_t steps = 0;
  std::string stop;
};

Scenario scenario_for(const std::string& name, int dimension, double steps) {
  nlohmann::json doc = *builtin_document(name);
  doc["dimension"] = dimension;
  doc["t_end"] = steps * doc["dt"].get<double>();
  return scenario_from_json(doc, "test " + name);
}

// threads 0: adaptive (src/thread_tuner.hpp, whatever counts it measures and takes); -1: a
// different count at every step, 1, 2, 3, 4, 1, ... (what the adaptive count may do at worst)
Outcome run(const Scenario& scenario, const std::string& controller, int threads) {
  Simulation sim(scenario, controller);
  sim.set_threads(threads >= 0 ? threads : 1);
  if (threads > 0) {
    EXPECT_EQ(sim.threads(), threads);
  }
  EXPECT_EQ(sim.adaptive_threads(), threads == 0);
  for (;;) {
    if (threads < 0) sim.set_threads(1 + static_cast<int>(sim.state().steps % 4));
    if (!sim.step()) break;
  }
  Outcome o;
  Hash h;
  const State& st = sim.state();
  h.value(st.t);
  h.value(st.steps);
  h.span(std::span<const double>(st.x));
  h.span(std::span<const double>(st.v));
  h.span(std::span<const std::uint8_t>(st.arrived));
  h.span(std::span<const double>(sim.state().velocity));
  h.span(std::span<const double>(sim.state().barrier));
  h.span(std::span<const std::size_t>(sim.state().neighborhood.nearest));
  const Summary s = sim.summary();
  h.value(s.min_distance);
  h.value(s.max_speed);
  h.value(s.counters.safety_violations);
  h.value(s.counters.collisions);
  h.value(s.counters.barrier_increases);
  h.value(s.counters.rejected_steps);
  h.value(s.arrived);
  h.value(s.control);  // seven int64 counters, no padding
  for (const auto& a : s.per_agent) {
    h.value(a.arrival_time);
    h.value(a.path_length);
  }
  o.hash = h.h;
  o.x = st.x;
  o.v = st.v;
  o.v_next.assign(std::span<const double>(sim.state().velocity).begin(), std::span<const double>(sim.state().velocity).end());
  o.B.assign(std::span<const double>(sim.state().barrier).begin(), std::span<const double>(sim.state().barrier).end());
  o.steps = st.steps;
  o.stop = s.stop_reason;
  return o;
}

class SameForAnyThreadCount : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(SameForAnyThreadCount, FinalStateHashesEqual) {
  const auto& [controller, layout] = GetParam();
  const Scenario scenario = layout == "2d"   ? scenario_for("random-2000", 2, 10)
                            : layout == "3d" ? scenario_for("random-500", 3, 10)
                                             : scenario_for("circle-3000", 2, 10);
  if (layout == "ring") {  // the case is there for the sparse layer: check that it has one
    UniformGrid grid;
    grid.build(2, scenario.start, scenario.static_position);
    ASSERT_TRUE(grid.sparse(true));
  }
  const Outcome one = run(scenario, controller, 1);
  ASSERT_GT(one.steps, 0);
  ASSERT_NE(one.x, scenario.start) << "the agents did not move: nothing was compared";
  for (int threads : {2, 4, 0, -1}) {
    SCOPED_TRACE(threads > 0 ? std::to_string(threads) + " threads" : threads == 0 ? "adaptive" : "a count per step");
    const Outcome many = run(scenario, controller, threads);
    EXPECT_EQ(many.steps, one.steps);
    EXPECT_EQ(many.stop, one.stop);
    EXPECT_TRUE(many.x == one.x);  // bit for bit (== on doubles; no NaN in positions)
    EXPECT_EQ(std::memcmp(many.v.data(), one.v.data(), one.v.size() * sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(many.v_next.data(), one.v_next.data(), one.v_next.size() * sizeof(double)), 0);
    ASSERT_EQ(many.B.size(), one.B.size());
    if (!one.B.empty()) {  // no barrier (orca, cbf-qp, apf): data() may be null, and memcmp(null, ..., 0) is UB
      EXPECT_EQ(std::memcmp(many.B.data(), one.B.data(), one.B.size() * sizeof(double)), 0);
    }
    EXPECT_EQ(many.hash, one.hash);
  }
}

std::vector<std::string> controller_names() {
  std::vector<std::string> names;
  for (const auto& c : controllers()) names.push_back(c.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(
    AllControllers, SameForAnyThreadCount,
    ::testing::Combine(::testing::ValuesIn(controller_names()), ::testing::Values("2d", "3d", "ring")),
    [](const auto& info) {
      std::string n = std::get<0>(info.param) + "_" + std::get<1>(info.param);
      for (char& c : n)
        if (c == '-') c = '_';
      return n;
    });

}  // namespace
}  // namespace ftnav
