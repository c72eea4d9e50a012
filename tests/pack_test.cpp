// A Summary as bytes and back (src/pack.cpp), as a suite's results travel between MPI ranks:
//  - every field comes back bit for bit: one set by hand to values of its own (NaN, infinity,
//    -0.0, routes, an agent removed), compared field by field and through summary.json;
//  - a real run's summary (lbf on random-20) the same;
//  - bytes cut short, or with bytes past the end, are refused (IoError), not read as a summary.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "pack.hpp"

namespace ftnav {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

Summary every_field_set() {
  Summary s;
  s.scenario = "random-20-7", s.controller = "lbf", s.dimension = 3, s.agents = 2, s.static_agents = 5;
  s.steps = 12345, s.dt = 1e-3, s.t_final = 12.345, s.arrived = 1, s.all_arrived = true, s.makespan = kNaN;
  s.d_c = 0.25, s.min_distance = kInf, s.min_clearance = -0.0, s.max_speed = 5.0;
  std::int64_t v = 1;
  for (const auto& c : kRunCounters) s.counters.*c.member = v++;
  for (const auto& c : kControlCounters) s.control.*c.member = v++ * 1000003;
  s.diverged = true, s.divergence_reason = "agent 3 at t = 1 s: x is NaN", s.stop_reason = "diverged";
  s.uncertifiable_reason = "pair (1, 2)", s.certified = true, s.interrupted = true, s.integrator = "rk45";
  s.dt_min = 1.0 / 3.0, s.wall_seconds = 0.125, s.agent_steps_per_second = 1.5e7;
  s.per_agent.push_back({1.5, 10.25, 1e-9, 0.5, 3.25, {1, 2, 3, 4, 5, 6}, 7, 0.0, kNaN, 0.0});
  s.per_agent.push_back({kNaN, 0.0, 2.0, 1.5, 0.0, {}, 8, 2.5, 4.75, 1.25});
  s.agents_changed = true, s.arrival_over_bound = {1.1, kNaN};
  return s;
}

void expect_same(const Summary& a, const Summary& b) {
  EXPECT_EQ(to_json(a).dump(), to_json(b).dump());
  EXPECT_EQ(a.scenario, b.scenario);
  EXPECT_EQ(a.controller, b.controller);
  EXPECT_EQ(a.dimension, b.dimension);
  EXPECT_EQ(a.agents, b.agents);
  EXPECT_EQ(a.static_agents, b.static_agents);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.arrived, b.arrived);
  EXPECT_EQ(a.all_arrived, b.all_arrived);
  for (auto [x, y] : {std::pair{a.dt, b.dt}, {a.t_final, b.t_final}, {a.makespan, b.makespan}, {a.d_c, b.d_c},
                      {a.min_distance, b.min_distance}, {a.min_clearance, b.min_clearance},
                      {a.max_speed, b.max_speed}, {a.dt_min, b.dt_min}, {a.wall_seconds, b.wall_seconds},
                      {a.agent_steps_per_second, b.agent_steps_per_second},
                      {a.arrival_over_bound.median, b.arrival_over_bound.median},
                      {a.arrival_over_bound.max, b.arrival_over_bound.max}})
    EXPECT_TRUE(same_bits(x, y)) << x << " against " << y;
  EXPECT_EQ(a.counters, b.counters);
  EXPECT_EQ(a.control, b.control);
  EXPECT_EQ(a.diverged, b.diverged);
  EXPECT_EQ(a.divergence_reason, b.divergence_reason);
  EXPECT_EQ(a.stop_reason, b.stop_reason);
  EXPECT_EQ(a.uncertifiable_reason, b.uncertifiable_reason);
  EXPECT_EQ(a.certified, b.certified);
  EXPECT_EQ(a.interrupted, b.interrupted);
  EXPECT_EQ(a.integrator, b.integrator);
  EXPECT_EQ(a.agents_changed, b.agents_changed);
  ASSERT_EQ(a.per_agent.size(), b.per_agent.size());
  for (std::size_t i = 0; i < a.per_agent.size(); ++i) {
    const AgentOutcome &p = a.per_agent[i], &q = b.per_agent[i];
    EXPECT_EQ(p.id, q.id);
    for (auto [x, y] : {std::pair{p.arrival_time, q.arrival_time}, {p.path_length, q.path_length},
                        {p.final_error, q.final_error}, {p.radius, q.radius}, {p.settling_bound, q.settling_bound},
                        {p.added_at, q.added_at}, {p.removed_at, q.removed_at}, {p.goal_set_at, q.goal_set_at}})
      EXPECT_TRUE(same_bits(x, y)) << "agent " << i << ": " << x << " against " << y;
    EXPECT_EQ(p.route, q.route);
  }
}

TEST(Pack, EveryFieldComesBackBitForBit) {
  const Summary s = every_field_set();
  expect_same(s, unpack_summary(pack(s)));
}

TEST(Pack, ARunsSummaryComesBack) {
  Simulation sim(Model(resolve_scenario("random-20"), "lbf"));
  sim.run(nullptr, 0);
  const Summary s = sim.summary();
  ASSERT_EQ(s.per_agent.size(), 20u);
  expect_same(s, unpack_summary(pack(s)));
}

TEST(Pack, CutOrLongerBytesAreRefused) {
  const std::string bytes = pack(every_field_set());
  for (std::size_t n : {std::size_t{0}, std::size_t{7}, bytes.size() / 2, bytes.size() - 1})
    EXPECT_THROW(unpack_summary(std::string_view(bytes).substr(0, n)), IoError) << n << " bytes";
  EXPECT_THROW(unpack_summary(bytes + "x"), IoError);
  // a length field that claims more than there is: refused before anything is allocated
  std::string huge = bytes;
  const std::size_t n = ~std::size_t{0} / 2;
  huge.replace(0, sizeof n, reinterpret_cast<const char*>(&n), sizeof n);
  EXPECT_THROW(unpack_summary(huge), IoError);
}

}  // namespace
}  // namespace ftnav
