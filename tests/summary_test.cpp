// summary.json and the counters (src/summary.cpp, counters.hpp):
//  - to_json has one key for every counter of kRunCounters and kControlCounters, holding the
//    member the table names (distinct values 1..12 set through the tables, read back by name);
//  - what did not happen is null: a NaN makespan, an infinite min_distance, a NaN arrival time;
//  - counters_markdown() has one row per counter, in the tables' order, and docs/outputs.md
//    holds it exactly between <!-- counters:begin --> and <!-- counters:end -->;
//  - operator+= adds every member (the tables' member pointers, distinct values).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>

#include "ftnav/counters.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {
namespace {

// Every counter set to a value of its own: the step's 1..5, the controller's 6..12.
Summary with_distinct_counters() {
  Summary s;
  std::int64_t value = 1;
  for (const auto& c : kRunCounters) s.counters.*c.member = value++;
  for (const auto& c : kControlCounters) s.control.*c.member = value++;
  return s;
}

TEST(SummaryJson, HasEveryCounterWithItsValue) {
  const Summary s = with_distinct_counters();
  const nlohmann::ordered_json j = to_json(s);
  std::set<std::string> names;
  std::int64_t expected = 1;
  for (const auto& c : kRunCounters) {
    SCOPED_TRACE(c.name);
    names.insert(c.name);
    ASSERT_TRUE(j.contains(c.name));
    EXPECT_EQ(j[c.name].get<std::int64_t>(), expected++);
  }
  for (const auto& c : kControlCounters) {
    SCOPED_TRACE(c.name);
    names.insert(c.name);
    ASSERT_TRUE(j.contains(c.name));
    EXPECT_EQ(j[c.name].get<std::int64_t>(), expected++);
  }
  // twelve names, none shared between the tables, none another field's
  EXPECT_EQ(names.size(), kRunCounters.size() + kControlCounters.size());
  EXPECT_EQ(names.size(), 12u);
  for (const char* other : {"scenario", "controller", "steps", "makespan", "min_distance", "diverged", "per_agent"})
    EXPECT_EQ(names.count(other), 0u) << other;
  // and the values land in the members named: a few by hand
  EXPECT_EQ(j["safety_violations"], s.counters.safety_violations);
  EXPECT_EQ(j["rejected_steps"], s.counters.rejected_steps);
  EXPECT_EQ(j["singular_events"], s.control.singular_events);
  EXPECT_EQ(j["deadlocks_resolved"], s.control.deadlocks_resolved);
}

TEST(SummaryJson, WhatDidNotHappenIsNull) {
  Summary s;
  s.per_agent = {{std::numeric_limits<double>::quiet_NaN(), 3.5, 0.25}, {1.5, 2.0, 0.0}};
  s.per_agent[1].id = 1;  // the agent column is the stable id
  const nlohmann::ordered_json j = to_json(s);
  EXPECT_TRUE(std::isnan(s.makespan));
  EXPECT_TRUE(j["makespan"].is_null());
  EXPECT_TRUE(j["min_distance"].is_null());  // infinity: no pair was ever measured
  EXPECT_TRUE(j["divergence_reason"].is_null());
  EXPECT_TRUE(j["uncertifiable_reason"].is_null());
  ASSERT_EQ(j["per_agent"].size(), 2u);
  EXPECT_TRUE(j["per_agent"][0]["arrival_time"].is_null());
  EXPECT_EQ(j["per_agent"][0]["path_length"], 3.5);
  EXPECT_EQ(j["per_agent"][0]["agent"], 0);
  EXPECT_EQ(j["per_agent"][1]["arrival_time"], 1.5);
  EXPECT_EQ(j["per_agent"][1]["agent"], 1);
  // the text has no NaN or Infinity in it (they are not JSON)
  const std::string text = j.dump();
  EXPECT_EQ(text.find("NaN"), std::string::npos);
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_EQ(text.find("Infinity"), std::string::npos);
  EXPECT_TRUE(nlohmann::json::accept(text));

  s.makespan = 12.25;
  s.min_distance = 2.5;
  s.diverged = true;
  s.divergence_reason = "non-finite velocity of agent 3 at t = 1 s";
  const nlohmann::ordered_json k = to_json(s);
  EXPECT_EQ(k["makespan"], 12.25);
  EXPECT_EQ(k["min_distance"], 2.5);
  EXPECT_EQ(k["divergence_reason"], s.divergence_reason);
}

TEST(CountersMarkdown, HasOneRowPerCounterInTheTablesOrder) {
  const std::string md = counters_markdown();
  std::istringstream lines(md);
  std::vector<std::string> rows;
  std::size_t header_lines = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| `", 0) == 0)
      rows.push_back(line);
    else
      ++header_lines;
  }
  EXPECT_EQ(header_lines, 2u);  // the column names and the |---| line
  ASSERT_EQ(rows.size(), kRunCounters.size() + kControlCounters.size());
  std::size_t k = 0;
  for (const auto& c : kRunCounters) {
    EXPECT_EQ(rows[k].rfind(std::string("| `") + c.name + "` |", 0), 0u) << rows[k];
    EXPECT_NE(rows[k].find(c.meaning), std::string::npos) << rows[k];
    ++k;
  }
  for (const auto& c : kControlCounters) {
    EXPECT_EQ(rows[k].rfind(std::string("| `") + c.name + "` |", 0), 0u) << rows[k];
    EXPECT_NE(rows[k].find(c.meaning), std::string::npos) << rows[k];
    ++k;
  }
  EXPECT_EQ(md.back(), '\n');
}

// The documentation's table is the one the code makes: exactly the lines between the markers.
TEST(CountersMarkdown, DocsOutputsHoldsIt) {
  std::ifstream in(FTNAV_SOURCE_DIR "/docs/outputs.md", std::ios::binary);
  ASSERT_TRUE(in) << "cannot read docs/outputs.md";
  std::ostringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::string begin = "<!-- counters:begin -->\n", end = "<!-- counters:end -->";
  const std::size_t b = doc.find(begin);
  ASSERT_NE(b, std::string::npos) << "docs/outputs.md has no line " << begin;
  EXPECT_TRUE(b == 0 || doc[b - 1] == '\n') << "the begin marker is not a line of its own";
  const std::size_t from = b + begin.size();
  const std::size_t e = doc.find(end, from);
  ASSERT_NE(e, std::string::npos) << "docs/outputs.md has no line " << end << " after the begin marker";
  EXPECT_TRUE(e + end.size() == doc.size() || doc[e + end.size()] == '\n') << "the end marker is not a line of its own";
  EXPECT_EQ(doc.substr(from, e - from), counters_markdown())
      << "docs/outputs.md's counter table differs from counters_markdown() (`ftnav controllers --counters`)";
  EXPECT_EQ(doc.find(begin, from), std::string::npos) << "two begin markers";
}

TEST(Counters, PlusEqualsAddsEveryMember) {
  RunCounters a, b;
  ControlStats c, d;
  std::int64_t k = 1;
  for (const auto& row : kRunCounters) {
    a.*row.member = k;
    b.*row.member = 1000 * k;
    ++k;
  }
  for (const auto& row : kControlCounters) {
    c.*row.member = k;
    d.*row.member = 1000 * k;
    ++k;
  }
  a += b;
  c += d;
  k = 1;
  for (const auto& row : kRunCounters) {
    EXPECT_EQ(a.*row.member, 1001 * k) << row.name;
    EXPECT_EQ(b.*row.member, 1000 * k) << row.name;  // the right side is left alone
    ++k;
  }
  for (const auto& row : kControlCounters) {
    EXPECT_EQ(c.*row.member, 1001 * k) << row.name;
    ++k;
  }
  // by name too: the tables point at the members they say
  EXPECT_EQ(a.safety_violations, 1001);
  EXPECT_EQ(a.rejected_steps, 5005);
  EXPECT_EQ(c.singular_events, 6006);
  EXPECT_EQ(c.deadlocks_resolved, 12012);
  // equality compares every member
  RunCounters e = a;
  EXPECT_EQ(e, a);
  e.collisions += 1;
  EXPECT_NE(e, a);
}

// No two rows point at the same member (with the size check of counters.hpp: every member
// has exactly one row).
template <class Table>
void expect_distinct_members(const Table& table) {
  for (std::size_t a = 0; a < table.size(); ++a)
    for (std::size_t b = a + 1; b < table.size(); ++b)
      EXPECT_NE(table[a].member, table[b].member) << table[a].name << " and " << table[b].name;
}

TEST(Counters, EveryMemberHasOneRow) {
  expect_distinct_members(kRunCounters);
  expect_distinct_members(kControlCounters);
}

}  // namespace
}  // namespace ftnav

namespace ftnav {
namespace {

// The settling time against the law integrated here with small steps: d||e||/dt =
// -min(v_max, k1 ||e||^alpha) from e0 until ||e|| reaches 0.
double integrated(double e0, double k1, double alpha, double v_max) {
  double e = e0, t = 0.0;
  const double h = 1e-4;
  while (e > 0.0) {
    // midpoint rule: the law is smooth away from e = 0, and the last step is cut to reach 0
    auto speed = [&](double x) { return v_max > 0.0 ? std::min(v_max, k1 * std::pow(x, alpha)) : k1 * std::pow(x, alpha); };
    const double half = e - 0.5 * h * speed(e);
    const double s = half > 0.0 ? speed(half) : speed(e);
    if (s * h >= e) return t + e / s;
    e -= s * h;
    t += h;
  }
  return t;
}

TEST(SettlingTime, MatchesTheLawIntegrated) {
  for (const double e0 : {0.5, 7.0, 100.0})
    for (const double alpha : {1.0 / 3.0, 0.5, 0.8})
      for (const double v_max : {0.0, 1.0, 5.0}) {
        const double k1 = 2.0, T = settling_time(e0, k1, alpha, v_max), ref = integrated(e0, k1, alpha, v_max);
        EXPECT_NEAR(T, ref, 2e-3 * ref) << "e0 " << e0 << " alpha " << alpha << " v_max " << v_max;
      }
  // Bhat-Bernstein's form without a limit: 100^(2/3) / (10 (2/3)) = 3.23 s (docs/controllers.md)
  EXPECT_NEAR(settling_time(100.0, 10.0, 1.0 / 3.0, 0.0), std::pow(100.0, 2.0 / 3.0) / (10.0 * 2.0 / 3.0), 1e-12);
  EXPECT_EQ(settling_time(0.0, 10.0, 1.0 / 3.0, 0.0), 0.0);
  // a limit above the law's largest speed changes nothing
  EXPECT_EQ(settling_time(8.0, 1.0, 0.5, 100.0), settling_time(8.0, 1.0, 0.5, 0.0));
}

TEST(SettlingTime, ArrivalOverBoundSkipsAgentsThatDidNotArriveOrStartedThere) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<AgentOutcome> a(5);
  a[0].arrival_time = 2.0, a[0].settling_bound = 1.0;   // 2
  a[1].arrival_time = 3.0, a[1].settling_bound = 3.0;   // 1
  a[2].arrival_time = nan, a[2].settling_bound = 1.0;   // never arrived
  a[3].arrival_time = 0.0, a[3].settling_bound = 0.0;   // started at its goal
  a[4].arrival_time = 6.0, a[4].settling_bound = 1.5;   // 4
  const BoundRatio r = arrival_over_bound(a);
  EXPECT_EQ(r.median, 2.0);
  EXPECT_EQ(r.max, 4.0);
  EXPECT_TRUE(std::isnan(arrival_over_bound({}).median));
}

TEST(SettlingTime, EachAgentOfARunHasItsBound) {
  Simulation sim(resolve_scenario("circle-8"), "lbf");
  sim.run(nullptr, 0);
  const Summary s = sim.summary();
  ASSERT_TRUE(s.all_arrived);
  const Params& p = sim.scenario().params;
  for (std::size_t i = 0; i < s.per_agent.size(); ++i) {
    const double e0 = std::hypot(sim.scenario().start[2 * i] - sim.scenario().goal[2 * i],
                                 sim.scenario().start[2 * i + 1] - sim.scenario().goal[2 * i + 1]);
    EXPECT_DOUBLE_EQ(s.per_agent[i].settling_bound, settling_time(e0, p.k1, p.alpha, 0.0));
  }
  EXPECT_EQ(s.arrival_over_bound.median, arrival_over_bound(s.per_agent).median);
  EXPECT_GE(s.arrival_over_bound.median, 0.95) << "arrival cannot beat the nominal law alone by much";
}

}  // namespace
}  // namespace ftnav
