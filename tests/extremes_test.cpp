// Extreme but valid scenarios through the command line, for every controller that
// `ftnav controllers` lists: one agent, agents already at their goals, agents touching the
// fence, R = 10^6 m, dt = 10^-9 s, 3D, and 10^5 agents for one step. Each run must end
// normally (exit 0, not diverged) with a summary whose every number is finite and consistent.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"

namespace ftnav::test {
namespace {

using nlohmann::json;

// Runs `ftnav run FILE ARGS` (FILE written from doc unless doc is null) and returns summary.json.
json run_summary(const TempDir& dir, const json& doc, const std::string& args) {
  std::string target;
  if (!doc.is_null()) {
    write_text(dir.work() / "s.json", doc.dump());
    target = "s.json";
  }
  const CliResult r = dir.ftnav("run " + target + " " + args + " --quiet --threads 1 --out out");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const std::string text = read_text(dir.work() / "out/summary.json");
  if (text.empty()) return json::object();
  return json::parse(text);
}

// The invariants of any summary of a normal run of n agents with the given dt and t_end.
void expect_sensible(const json& s, std::size_t n, double dt, double t_end) {
  ASSERT_TRUE(s.contains("per_agent")) << "no summary";
  EXPECT_EQ(s["agents"].get<std::size_t>(), n);
  EXPECT_EQ(s["diverged"], false) << s["divergence_reason"];
  EXPECT_EQ(s["interrupted"], false);
  const std::string stop = s["stop_reason"];
  EXPECT_TRUE(stop == "all arrived" || stop == "t_end") << stop;
  const auto steps = s["steps"].get<std::int64_t>();
  EXPECT_GE(steps, 0);
  EXPECT_LE(steps, static_cast<std::int64_t>(std::ceil(t_end / dt - 1e-9)));
  const double t_final = s["t_final"].get<double>();
  EXPECT_TRUE(std::isfinite(t_final) && t_final >= 0.0 && t_final <= t_end * (1 + 1e-12)) << t_final;
  if (stop == "t_end") {
    EXPECT_NEAR(t_final, t_end, 1e-9 * t_end);
  }
  ASSERT_TRUE(s["min_distance"].is_number()) << "min distance not finite";
  EXPECT_GT(s["min_distance"].get<double>(), 0.0);
  ASSERT_TRUE(s["max_speed"].is_number());
  const double v_max = s["max_speed"].get<double>();
  EXPECT_TRUE(std::isfinite(v_max) && v_max >= 0.0) << v_max;
  const auto arrived = s["arrived"].get<std::size_t>();
  EXPECT_LE(arrived, n);
  EXPECT_EQ(s["all_arrived"].get<bool>(), arrived == n);
  if (arrived == n) {
    ASSERT_TRUE(s["makespan"].is_number());
    EXPECT_LE(s["makespan"].get<double>(), t_final * (1 + 1e-12));
  } else {
    EXPECT_TRUE(s["makespan"].is_null());
  }
  ASSERT_EQ(s["per_agent"].size(), n);
  std::size_t counted = 0;
  for (const json& a : s["per_agent"]) {
    ASSERT_TRUE(a["path_length"].is_number() && a["final_error"].is_number()) << a;
    const double len = a["path_length"].get<double>();
    EXPECT_TRUE(std::isfinite(len) && len >= 0.0) << a;
    // an agent moves at most at the largest speed commanded
    EXPECT_LE(len, v_max * t_final * (1 + 1e-9) + 1e-12) << a;
    EXPECT_TRUE(std::isfinite(a["final_error"].get<double>()) && a["final_error"].get<double>() >= 0.0) << a;
    if (!a["arrival_time"].is_null()) {
      ++counted;
      EXPECT_LE(a["arrival_time"].get<double>(), t_final * (1 + 1e-12)) << a;
    }
  }
  EXPECT_EQ(counted, arrived);
}

// Every number in a trajectory.csv is finite (an empty field is a NaN B, allowed only there).
void expect_finite_csv(const fs::path& csv) {
  std::istringstream lines(read_text(csv));
  std::string line;
  std::getline(lines, line);  // header
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
    for (std::size_t k = 0; k < f.size(); ++k) {
      ASSERT_FALSE(f[k].empty()) << "empty field " << k << " in: " << line;
      EXPECT_TRUE(std::isfinite(std::stod(f[k]))) << line;
    }
  }
  EXPECT_GT(rows, 0u);
}

json small_doc() {
  return json::parse(R"({"name": "x", "R": 10, "dt": 0.01, "t_end": 30,
                         "agents": [{"start": [-3, 0], "goal": [3, 0]}]})");
}

TEST(Extremes, OneAgentReachesItsGoal) {
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, small_doc(), "--controller " + name);
    expect_sensible(s, 1, 0.01, 30);
    EXPECT_EQ(s["all_arrived"], true);
    EXPECT_LE(s["per_agent"][0]["final_error"].get<double>(), 1e-3);
    // at least the straight distance, 6 m, less the goal tolerance; no wild detour
    const double len = s["per_agent"][0]["path_length"].get<double>();
    EXPECT_GE(len, 6.0 - 1e-3 - 1e-9);
    EXPECT_LE(len, 9.0);
    EXPECT_EQ(s["collisions"], 0);
  }
}

TEST(Extremes, StartsAtGoalsAllArriveAtTimeZero) {
  json doc = small_doc();
  doc["agents"] = json::parse(R"([{"start": [-3, 0], "goal": [-3, 0]}, {"start": [2, 2], "goal": [2, 2]}])");
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, doc, "--controller " + name);
    expect_sensible(s, 2, 0.01, 30);
    EXPECT_EQ(s["steps"], 0);
    EXPECT_EQ(s["stop_reason"], "all arrived");
    EXPECT_EQ(s["makespan"], 0.0);
    for (const json& a : s["per_agent"]) {
      EXPECT_EQ(a["arrival_time"], 0.0);
      EXPECT_EQ(a["path_length"], 0.0);
      EXPECT_EQ(a["final_error"], 0.0);
    }
    expect_finite_csv(dir.work() / "out/trajectory.csv");
  }
}

TEST(Extremes, OneAgentAtItsGoalStaysPutWhileAnotherMoves) {
  json doc = small_doc();
  doc["t_end"] = 2;
  doc["agents"] = json::parse(R"([{"start": [0, 0], "goal": [0, 0]}, {"start": [-5, 3], "goal": [5, 3]}])");
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, doc, "--controller " + name);
    expect_sensible(s, 2, 0.01, 2);
    EXPECT_EQ(s["per_agent"][0]["arrival_time"], 0.0);
    EXPECT_EQ(s["per_agent"][0]["path_length"], 0.0);
    EXPECT_GT(s["per_agent"][1]["path_length"].get<double>(), 0.0);
  }
}

TEST(Extremes, AgentsTouchingTheFence) {
  // 8 fence agents on R = 10; starts and goals just over d_c = 2 from one of them
  json doc = small_doc();
  doc["t_end"] = 3;
  doc["fence"] = {{"count", 8}};
  const double c = std::sqrt(0.5) * 10.0, e = std::sqrt(0.5) * 2.0 * (1 + 1e-6);
  doc["agents"] = json::array({{{"start", {10 - 2.000001, 0}}, {"goal", {-3, 0}}},
                               {{"start", {0, -3}}, {"goal", {0, -(10 - 2.000001)}}},
                               {{"start", {c - e, c - e}}, {"goal", {-c + e, c - e}}}});
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, doc, "--controller " + name);
    expect_sensible(s, 3, 0.01, 3);
    EXPECT_EQ(s["static_agents"], 8);
    EXPECT_LE(s["min_distance"].get<double>(), 2.000001 + 1e-9);  // the start itself
    expect_finite_csv(dir.work() / "out/trajectory.csv");
  }
}

TEST(Extremes, HugeWorkspace) {
  // R = 10^6 m without a fence (it would hold 1.6 million agents; see the next test)
  json doc = small_doc();
  doc["R"] = 1e6;
  doc["fence"] = false;
  doc["t_end"] = 0.5;
  doc["agents"] = json::parse(R"([{"start": [-4e5, 1], "goal": [4e5, -1]}, {"start": [3, -9e5], "goal": [-3, 9e5]},
                                 {"start": [999990, 0], "goal": [0, -999990]}])");
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, doc, "--controller " + name);
    expect_sensible(s, 3, 0.01, 0.5);
    EXPECT_GT(s["min_distance"].get<double>(), 1e5);
    EXPECT_EQ(s["safety_violations"], 0);
    expect_finite_csv(dir.work() / "out/trajectory.csv");
  }
}

// 1.6 million fence agents (about 15 s, most of it writing them into scenario.json)
TEST(Extremes, HugeWorkspaceWithItsFenceOneStep) {
  json doc = small_doc();
  doc["R"] = 1e6;
  doc["t_end"] = 0.01;
  doc["agents"] = json::parse(R"([{"start": [-4e5, 1], "goal": [4e5, -1]}, {"start": [0, 999997], "goal": [0, 0]}])");
  TempDir dir("extremes");
  const json s = run_summary(dir, doc, "--record-every 0");
  expect_sensible(s, 2, 0.01, 0.01);
  EXPECT_GT(s["static_agents"].get<std::size_t>(), 1000000u);
  EXPECT_EQ(s["steps"], 1);
}

TEST(Extremes, TinyTimeStep) {
  json doc = small_doc();
  doc["dt"] = 1e-9;
  doc["t_end"] = 2e-7;  // 200 steps
  doc["agents"] = json::parse(R"([{"start": [-3, 0], "goal": [3, 0]}, {"start": [0, -3], "goal": [0, 3]}])");
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, doc, "--controller " + name + " --record-every 20");
    expect_sensible(s, 2, 1e-9, 2e-7);
    EXPECT_EQ(s["steps"], 200);
    EXPECT_EQ(s["stop_reason"], "t_end");
    EXPECT_EQ(s["dt_min"], 1e-9);
    for (const json& a : s["per_agent"]) EXPECT_GT(a["final_error"].get<double>(), 5.9);  // barely moved
    expect_finite_csv(dir.work() / "out/trajectory.csv");
  }
}

TEST(Extremes, ThreeDimensions) {
  const json doc = json::parse(R"({"name": "ball", "dimension": 3, "R": 8, "dt": 0.01, "t_end": 1,
    "agents": [{"start": [-3, 0, 0.2], "goal": [3, 0, -0.2]}, {"start": [0, -3, -0.1], "goal": [0, 3, 0.3]},
               {"start": [0.2, 0.1, 3], "goal": [-0.1, 0.2, -3]}]})");
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, doc, "--controller " + name);
    expect_sensible(s, 3, 0.01, 1);
    EXPECT_EQ(s["dimension"], 3);
    EXPECT_GT(s["static_agents"].get<int>(), 4);  // the default fence on the sphere
    const std::string csv = read_text(dir.work() / "out/trajectory.csv");
    EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,agent,x,y,z,vx,vy,vz,B");
    expect_finite_csv(dir.work() / "out/trajectory.csv");
  }
}

// about 2 s per controller
TEST(Extremes, HundredThousandAgentsOneStep) {
  // random-100000: R = 1581 m, no fence; dt = 2 ms, so t_end = dt is a single step
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    TempDir dir("extremes");
    const json s = run_summary(dir, nullptr, "random-100000 --t-end 0.002 --record-every 0 --controller " + name);
    expect_sensible(s, 100000, 0.002, 0.002);
    EXPECT_EQ(s["steps"], 1);
    EXPECT_GT(s["max_speed"].get<double>(), 0.0);
  }
}

}  // namespace
}  // namespace ftnav::test
