// Suites (src/suite.cpp):
//  - every suite that suites() lists has cases, and every case resolves (its scenario and
//    overrides are good input); "all" is the concatenation it says; an unknown name gets the
//    nearest one;
//  - run_suite on 3 small cases x 2 controllers: results ordered by case then controller,
//    each the run of its case as Simulation gives it by hand, the same for 1 and 2 jobs
//    (summaries compared without their wall-clock fields);
//  - summarize: one row per (controller, group) in the order they first appear, counters
//    summed and the other columns as defined, checked on hand-made results with distinct
//    values and on the run's results;
//  - rows_csv / cases_csv: one header with a column for every counter of both tables, one
//    line per row, the counters in their columns;
//  - describe(Overrides): dt and t_end in the shortest form that reads back ("dt=1e-07").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "csv_test_util.hpp"
#include "ftnav/counters.hpp"
#include "ftnav/error.hpp"
#include "ftnav/model.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/suite.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {
namespace {

// --- the suites ------------------------------------------------------------------------------

TEST(Suites, EveryCaseOfEverySuiteResolves) {
  const std::vector<SuiteInfo> all = suites();
  ASSERT_GE(all.size(), 5u);
  std::map<std::string, Scenario> resolved;  // by scenario and overrides: "all" repeats the others
  for (const SuiteInfo& info : all) {
    SCOPED_TRACE(info.name);
    EXPECT_FALSE(info.summary.empty());
    const std::vector<SuiteCase> cases = suite_cases(info.name);
    EXPECT_FALSE(cases.empty());
    for (const SuiteCase& c : cases) {
      SCOPED_TRACE(c.scenario + " " + describe(c.overrides));
      EXPECT_FALSE(c.group.empty());
      const std::string key = c.scenario + "|" + describe(c.overrides);
      if (resolved.count(key)) continue;
      try {
        resolved.emplace(key, resolve_scenario(c.scenario, c.overrides));
      } catch (const std::exception& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
  // the suites' own promises, on a few: random-3d is 3D, dense is 200 agents in R = 98
  const Scenario& three = resolved.at("random-20-1|dimension=3");
  EXPECT_EQ(three.dimension, 3);
  const Scenario& dense = resolved.at("random-200-1|R=98 t_end=120");
  EXPECT_EQ(dense.N(), 200u);
  EXPECT_EQ(dense.R, 98.0);
  EXPECT_EQ(dense.params.t_end, 120.0);
}

TEST(Suites, AllIsTheOthersTogether) {
  std::vector<std::string> expected;
  for (const char* name : {"paper", "random-20", "circle", "dense", "random-3d"})
    for (const SuiteCase& c : suite_cases(name)) expected.push_back(c.group + "|" + c.scenario + "|" + describe(c.overrides));
  std::vector<std::string> got;
  for (const SuiteCase& c : suite_cases("all")) got.push_back(c.group + "|" + c.scenario + "|" + describe(c.overrides));
  EXPECT_EQ(got, expected);
  EXPECT_EQ(suite_cases("random-20").size(), 100u);
}

// matched: at 5 m/s the cases of its first version (their settings as they were, so results stay
// comparable), and at 2 and 1 m/s the same cases with t_end and dt 5 / v times theirs: as many
// steps, as far per step at full speed
TEST(Suites, MatchedScalesTimeWithTheSpeedLimit) {
  std::map<std::string, Scenario> at;  // by group|scenario
  std::map<std::string, std::string> settings;
  for (const SuiteCase& c : suite_cases("matched")) {
    at.emplace(c.group + "|" + c.scenario, resolve_scenario(c.scenario, c.overrides));
    settings[c.group + "|" + c.scenario] = describe(c.overrides);
  }
  EXPECT_EQ(at.size(), 3u * (100 + 6 + 10 + 5 + 20));
  EXPECT_EQ(settings.at("random-20, 5 m/s|random-20-7"), "max_speed=5");
  EXPECT_EQ(settings.at("circle-64, 5 m/s|circle-64"), "max_speed=5");
  EXPECT_EQ(settings.at("dense-200, 5 m/s|random-200-3"), "R=98 t_end=120 max_speed=5");
  for (const char* group : {"random-20", "circle-32", "circle-256", "dense-200", "dense-400", "random-3d-20"}) {
    const std::string name = std::string(group).starts_with("random-20") || std::string(group).starts_with("random-3d")
                                 ? "random-20-2"
                             : std::string(group).starts_with("circle") ? std::string(group)
                             : std::string(group) == "dense-200"       ? "random-200-2"
                                                                        : "random-400-2";
    const Scenario& fast = at.at(std::string(group) + ", 5 m/s|" + name);
    EXPECT_EQ(fast.speed_limit(0, 0.0), 5.0) << group;
    for (double v : {2.0, 1.0}) {
      std::ostringstream key;
      key << group << ", " << v << " m/s|" << name;
      const Scenario& slow = at.at(key.str());
      EXPECT_EQ(slow.speed_limit(0, 0.0), v) << key.str();
      EXPECT_NEAR(slow.params.t_end, fast.params.t_end * 5.0 / v, 1e-9) << key.str();
      EXPECT_NEAR(slow.params.dt, fast.params.dt * 5.0 / v, 1e-15) << key.str();
      EXPECT_EQ(slow.start, fast.start) << key.str();
      EXPECT_EQ(slow.dimension, fast.dimension) << key.str();
    }
  }
  EXPECT_EQ(at.at("dense-400, 1 m/s|random-400-5").N(), 400u);
  EXPECT_EQ(at.at("dense-400, 1 m/s|random-400-5").R, 98.0);
  EXPECT_EQ(at.at("random-3d-20, 2 m/s|random-20-20").dimension, 3);
  EXPECT_GT(at.at("circle-256, 5 m/s|circle-256").params.t_end, 60.0);  // its circle is 122 m
}

TEST(Suites, AnUnknownNameGetsTheNearest) {
  auto error_of = [](const std::string& name) {
    try {
      (void)suite_cases(name);
      return std::string();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(error_of("cor"), "command line: suite: unknown suite \"cor\" (did you mean \"core\"?)");
  EXPECT_EQ(error_of("random20"), "command line: suite: unknown suite \"random20\" (did you mean \"random-20\"?)");
  EXPECT_EQ(error_of("qqqqqqqqqq"), "command line: suite: unknown suite \"qqqqqqqqqq\" (see: ftnav suite --list)");
}

// --- run_suite ---------------------------------------------------------------------------------

Overrides short_run(double t_end) {
  Overrides o;
  o.dt = 0.01;
  o.t_end = t_end;
  return o;
}

// Two cases in group "circle", one in group "random", at dt = 0.01 s, at most 800 steps each:
// lbf arrives in all three (at 6.25, 3.01 and 4.29 s), gradient in none.
std::vector<SuiteCase> small_cases() {
  return {{"circle", "circle-4", short_run(8.0)},
          {"circle", "circle-5", short_run(8.0)},
          {"random", "random-5-2", short_run(5.0)}};
}
const std::vector<std::string> kControllers = {"lbf", "gradient"};

// summary.json without the two wall-clock fields
std::string without_timing(const Summary& s) {
  nlohmann::ordered_json j = to_json(s);
  j.erase("wall_seconds");
  j.erase("agent_steps_per_second");
  return j.dump();
}

class RunSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    one_job_ = new std::vector<CaseResult>(run_suite(small_cases(), kControllers, 1));
    std::vector<std::size_t> done;
    two_jobs_ = new std::vector<CaseResult>(
        run_suite(small_cases(), kControllers, 2, [&](std::size_t d, std::size_t total, const CaseResult&) {
          done.push_back(d);
          EXPECT_EQ(total, 6u);
        }));
    progress_ = new std::vector<std::size_t>(done);
  }
  static void TearDownTestSuite() {
    delete one_job_;
    delete two_jobs_;
    delete progress_;
  }
  static std::vector<CaseResult>* one_job_;
  static std::vector<CaseResult>* two_jobs_;
  static std::vector<std::size_t>* progress_;
};
std::vector<CaseResult>* RunSuite::one_job_ = nullptr;
std::vector<CaseResult>* RunSuite::two_jobs_ = nullptr;
std::vector<std::size_t>* RunSuite::progress_ = nullptr;

TEST_F(RunSuite, ResultsAreOrderedByCaseThenController) {
  const std::vector<SuiteCase> cases = small_cases();
  for (const std::vector<CaseResult>* results : {one_job_, two_jobs_}) {
    ASSERT_EQ(results->size(), 6u);
    for (std::size_t k = 0; k < 6; ++k) {
      const CaseResult& r = (*results)[k];
      EXPECT_EQ(r.spec.scenario, cases[k / 2].scenario) << k;
      EXPECT_EQ(r.spec.group, cases[k / 2].group) << k;
      EXPECT_EQ(r.controller, kControllers[k % 2]) << k;
      EXPECT_EQ(r.summary.controller, kControllers[k % 2]) << k;
    }
  }
  // progress: once per case and controller, counting up
  EXPECT_EQ(*progress_, (std::vector<std::size_t>{1, 2, 3, 4, 5, 6}));
}

TEST_F(RunSuite, EachResultIsItsCaseRunByHand) {
  const std::vector<SuiteCase> cases = small_cases();
  for (std::size_t k = 0; k < 6; ++k) {
    SCOPED_TRACE(k);
    const SuiteCase& c = cases[k / 2];
    const Scenario s = resolve_scenario(c.scenario, c.overrides);
    Simulation sim(Model(s, kControllers[k % 2]));
    sim.run(nullptr, 0);
    EXPECT_EQ(without_timing((*one_job_)[k].summary), without_timing(sim.summary()));
    EXPECT_EQ((*one_job_)[k].summary.dt, 0.01);  // the overrides were applied
    // the straight lines, ||start_i - goal_i||
    const CaseResult& r = (*one_job_)[k];
    ASSERT_EQ(r.straight_line_of.size(), s.N());
    for (std::size_t i = 0; i < s.N(); ++i)
      EXPECT_NEAR(r.straight_line_of[i],
                  std::hypot(s.start[2 * i] - s.goal[2 * i], s.start[2 * i + 1] - s.goal[2 * i + 1]), 1e-12);
  }
  // the cases are what the comment says: lbf arrives, gradient does not
  for (std::size_t k = 0; k < 6; ++k) EXPECT_EQ((*one_job_)[k].summary.all_arrived, k % 2 == 0) << k;
}

TEST_F(RunSuite, OneJobAndTwoJobsGiveTheSameResults) {
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(without_timing((*one_job_)[k].summary), without_timing((*two_jobs_)[k].summary)) << k;
    EXPECT_EQ((*one_job_)[k].straight_line_of, (*two_jobs_)[k].straight_line_of) << k;
  }
}

TEST(CheckSuite, RunsTheLargestCasesFirstEachWithItsControllersInOrder) {
  // by agents (kinetic and static) x step budget, as check_suite weighs them: random-40 first;
  // the two equal circle-4 cases keep their order
  const auto with = [](const char* scenario, double t_end) {
    SuiteCase c{scenario, scenario, {}};
    c.overrides.t_end = t_end;
    return c;
  };
  const std::vector<SuiteCase> cases = {with("circle-4", 1.0), with("random-40", 2.0), with("circle-4", 1.0),
                                        with("random-10", 2.0)};
  const std::vector<std::string> controllers = {"lbf", "orca"};
  std::vector<double> work;
  for (const SuiteCase& c : cases) {
    const Scenario s = resolve_scenario(c.scenario, c.overrides);
    work.push_back(static_cast<double>(s.N() + s.M()) * static_cast<double>(step_budget(s.params)));
  }
  const std::vector<std::size_t> order = check_suite(cases, controllers);
  ASSERT_EQ(order.size(), 8u);
  std::vector<std::size_t> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t k = 0; k < 8; ++k) EXPECT_EQ(sorted[k], k);  // a permutation of the runs
  for (std::size_t q = 0; q < 8; q += 2) {
    EXPECT_EQ(order[q] % 2, 0u);  // a case's controllers together, in their order
    EXPECT_EQ(order[q + 1], order[q] + 1);
  }
  for (std::size_t q = 2; q < 8; q += 2) {
    const std::size_t a = order[q - 2] / 2, b = order[q] / 2;
    EXPECT_TRUE(work[a] > work[b] || (work[a] == work[b] && a < b)) << "case " << a << " before case " << b;
  }
  EXPECT_EQ(order[0] / 2, 1u);  // random-40: the largest
}

TEST_F(RunSuite, RowsSumTheirCasesCounters) {
  const std::vector<GroupRow> rows = summarize(*one_job_);
  ASSERT_EQ(rows.size(), 4u);
  const std::pair<std::string, std::string> order[] = {
      {"lbf", "circle"}, {"gradient", "circle"}, {"lbf", "random"}, {"gradient", "random"}};
  for (std::size_t g = 0; g < 4; ++g) {
    SCOPED_TRACE(g);
    EXPECT_EQ(rows[g].controller, order[g].first);
    EXPECT_EQ(rows[g].group, order[g].second);
    RunCounters run;
    ControlStats control;
    std::size_t cases = 0, arrived = 0;
    for (const CaseResult& r : *one_job_)
      if (r.controller == rows[g].controller && r.spec.group == rows[g].group) {
        run += r.summary.counters;
        control += r.summary.control;
        ++cases;
        arrived += r.summary.all_arrived;
      }
    EXPECT_EQ(rows[g].cases, cases);
    EXPECT_EQ(rows[g].all_arrived, arrived);
    EXPECT_EQ(rows[g].counters, run);
    EXPECT_EQ(rows[g].control, control);
  }
  EXPECT_EQ(rows[0].cases, 2u);
  EXPECT_EQ(rows[2].cases, 1u);
}

// --- summarize on hand-made results ---------------------------------------------------------

// A result with counters from `base` (run counters base+1.., control counters base+101..).
CaseResult made(const std::string& controller, const std::string& group, bool all_arrived, double makespan,
                std::int64_t base, std::vector<AgentOutcome> agents, std::vector<double> straight) {
  CaseResult r;
  r.spec.group = group;
  r.spec.scenario = "made-" + group;
  r.controller = controller;
  r.summary.controller = controller;
  r.summary.all_arrived = all_arrived;
  r.summary.makespan = makespan;
  std::int64_t k = 1;
  for (const auto& c : kRunCounters) r.summary.counters.*c.member = base + k++;
  for (const auto& c : kControlCounters) r.summary.control.*c.member = base + 100 + k++;
  r.summary.min_distance = 2.0 + static_cast<double>(base) / 1000.0;
  r.summary.max_speed = 1.0 + static_cast<double>(base) / 100.0;
  r.summary.wall_seconds = 0.5;
  r.summary.per_agent = std::move(agents);
  r.summary.agents = r.summary.per_agent.size();
  r.straight_line_of = std::move(straight);
  return r;
}

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<CaseResult> made_results() {
  std::vector<CaseResult> v = {
      // A / g1: two cases, both arrived (makespans 10 and 14)
      made("A", "g1", true, 10.0, 10, {{5.0, 12.0, 0.0}, {10.0, 22.0, 0.0}}, {10.0, 20.0}),
      made("B", "g1", false, kNaN, 20, {{kNaN, 3.0, 4.0}, {6.0, 9.0, 0.0}}, {5.0, 8.0}),
      made("A", "g2", false, kNaN, 30, {{kNaN, 1.0, 2.0}}, {7.0}),
      made("A", "g1", true, 14.0, 40, {{14.0, 33.0, 0.0}}, {30.0}),
      made("B", "g1", true, 8.0, 50, {{8.0, 10.0, 0.0}, {7.0, 11.0, 0.0}}, {10.0, 10.0}),
      made("A", "g1", false, kNaN, 60, {{kNaN, 2.0, 1.0}}, {3.0}),
  };
  v[3].summary.counters.safety_violations = 0;  // a success: all arrived, no pair below d_c
  v[4].summary.counters.left_workspace = 0;
  v[5].summary.stop_reason = "uncertifiable step";
  v[5].summary.diverged = false;
  v[1].summary.diverged = true;
  v[1].summary.stop_reason = "diverged";
  return v;
}

TEST(SuiteSummarize, GroupsPerControllerAndGroupInFirstAppearanceOrder) {
  const std::vector<CaseResult> results = made_results();
  const std::vector<GroupRow> rows = summarize(results);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].controller, "A");
  EXPECT_EQ(rows[0].group, "g1");
  EXPECT_EQ(rows[1].controller, "B");
  EXPECT_EQ(rows[1].group, "g1");
  EXPECT_EQ(rows[2].controller, "A");
  EXPECT_EQ(rows[2].group, "g2");

  // A / g1: results 0, 3, 5
  const GroupRow& a = rows[0];
  EXPECT_EQ(a.cases, 3u);
  EXPECT_EQ(a.all_arrived, 2u);
  EXPECT_EQ(a.successes, 1u);  // result 3 only: result 0 has safety violations
  EXPECT_EQ(a.uncertifiable, 1u);
  EXPECT_EQ(a.diverged, 0u);
  EXPECT_EQ(a.left_workspace, 3u);  // every case with left_workspace > 0
  std::int64_t k = 1;
  for (const auto& c : kRunCounters) {
    const std::int64_t sum = (10 + k) + (c.member == &RunCounters::safety_violations ? 0 : 40 + k) + (60 + k);
    EXPECT_EQ(a.counters.*c.member, sum) << c.name;
    ++k;
  }
  for (const auto& c : kControlCounters) {
    EXPECT_EQ(a.control.*c.member, (110 + k) + (140 + k) + (160 + k)) << c.name;
    ++k;
  }
  EXPECT_EQ(a.median_makespan, 12.0);  // of 10 and 14
  EXPECT_EQ(a.max_makespan, 14.0);
  EXPECT_DOUBLE_EQ(a.min_distance, 2.01);
  EXPECT_DOUBLE_EQ(a.max_speed, 1.6);
  EXPECT_EQ(a.wall_seconds, 1.5);
  // arrived agents only: (12 + 22 + 33) / (10 + 20 + 30); result 5's agent did not arrive
  EXPECT_DOUBLE_EQ(a.path_ratio, 67.0 / 60.0);

  // B / g1: results 1, 4
  const GroupRow& b = rows[1];
  EXPECT_EQ(b.cases, 2u);
  EXPECT_EQ(b.diverged, 1u);
  EXPECT_EQ(b.all_arrived, 1u);
  EXPECT_EQ(b.successes, 0u);  // result 4 has safety violations
  EXPECT_EQ(b.left_workspace, 1u);
  EXPECT_EQ(b.median_makespan, 8.0);
  EXPECT_DOUBLE_EQ(b.path_ratio, (9.0 + 10.0 + 11.0) / (8.0 + 10.0 + 10.0));

  // A / g2: nobody arrived: no makespan, no path ratio
  const GroupRow& c = rows[2];
  EXPECT_EQ(c.cases, 1u);
  EXPECT_TRUE(std::isnan(c.median_makespan));
  EXPECT_TRUE(std::isnan(c.max_makespan));
  EXPECT_TRUE(std::isnan(c.path_ratio));
  EXPECT_EQ(c.counters, results[2].summary.counters);
  EXPECT_EQ(c.control, results[2].summary.control);
}

// --- CSV ----------------------------------------------------------------------------------------

using test::lines_of;
using test::split;

// The header has each counter once; every line has the header's width; the counter columns
// hold the values.
template <class Row, class Get>
void expect_counter_columns(const std::string& csv, const std::vector<Row>& rows, const Get& counters_of) {
  const std::vector<std::string> lines = lines_of(csv);
  ASSERT_EQ(lines.size(), rows.size() + 1);
  const std::vector<std::string> header = split(lines[0]);
  EXPECT_EQ(std::set<std::string>(header.begin(), header.end()).size(), header.size()) << "a column twice";
  auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << "no column " << name;
    return static_cast<std::size_t>(it - header.begin());
  };
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const std::vector<std::string> f = split(lines[r + 1]);
    ASSERT_EQ(f.size(), header.size()) << lines[r + 1];
    const auto [run, control] = counters_of(rows[r]);
    for (const auto& c : kRunCounters) EXPECT_EQ(f[column(c.name)], std::to_string(run.*c.member)) << c.name;
    for (const auto& c : kControlCounters) EXPECT_EQ(f[column(c.name)], std::to_string(control.*c.member)) << c.name;
  }
}

TEST(SuiteCsv, RowsHaveAColumnPerCounter) {
  const std::vector<GroupRow> rows = summarize(made_results());
  const std::string csv = rows_csv(rows);
  expect_counter_columns(csv, rows, [](const GroupRow& g) { return std::pair(g.counters, g.control); });
  const std::vector<std::string> first = split(lines_of(csv)[1]);
  EXPECT_EQ(first[0], "A");
  EXPECT_EQ(first[1], "g1");
  EXPECT_EQ(first[2], "3");
}

TEST(SuiteCsv, CasesHaveAColumnPerCounter) {
  const std::vector<CaseResult> results = made_results();
  const std::string csv = cases_csv(results);
  expect_counter_columns(csv, results,
                         [](const CaseResult& r) { return std::pair(r.summary.counters, r.summary.control); });
}

// --- describe -----------------------------------------------------------------------------------

TEST(Describe, OverridesInTheShortestFormThatReadsBack) {
  Overrides o;
  EXPECT_EQ(describe(o), "");
  o.dt = 1e-7;
  EXPECT_EQ(describe(o), "dt=1e-07");
  o.dt = 0.1 + 0.2;  // not 0.3: all 17 digits are needed
  EXPECT_EQ(describe(o), "dt=0.30000000000000004");
  o.dt = 0.001;
  o.t_end = 120.0;
  o.seed = 3;
  o.settings = {"R=98", "max_speed=5"};
  EXPECT_EQ(describe(o), "dt=0.001 t_end=120 seed=3 R=98 max_speed=5");
  Overrides settings_only;
  settings_only.settings = {"dimension=3"};
  EXPECT_EQ(describe(settings_only), "dimension=3");
}

}  // namespace
}  // namespace ftnav
