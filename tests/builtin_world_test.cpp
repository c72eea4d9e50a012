// Runs among obstacles (src/builtin_world.cpp's scenarios and small worlds): what each
// controller keeps, checked from the recorded run by `ftnav verify`'s own brute force
// (src/verify_world.cpp), not by the simulation's counters alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/verify.hpp"

namespace ftnav {
namespace {

using nlohmann::json;

struct RunResult {
  json summary;
  VerifyReport verify;
};

// `ftnav run NAME --controller C EXTRA` into a fresh directory, every step recorded (verify judges the
// frames), its summary and verify's report
RunResult run(const std::string& name, const std::string& controller, const std::string& extra = "") {
  test::TempDir dir("world-run");
  std::string args = "run " + test::shell_quote(name) + " --out r --quiet --record-every 1 --controller " + controller + " " + extra;
  if (name.ends_with(".json")) {
    // the file is the name's text: written into the directory first
    test::write_text(dir.work() / "w.json", name.substr(0, name.size() - 5));
    args = "run w.json --out r --quiet --record-every 1 --controller " + controller + " " + extra;
  }
  const test::CliResult r = dir.ftnav(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  RunResult out;
  out.summary = json::parse(test::read_text(dir.work() / "r" / "summary.json"));
  out.verify = verify_run(dir.work() / "r");
  return out;
}

TEST(BuiltinWorld, EveryBuiltinReadsAndNamesWhereItComesFrom) {
  for (const char* name : {"rvo2-blocks", "rvo2-roadmap", "doorway-10", "corridor-10", "pillars-20", "pillars-20-3",
                           "boxes-20", "boxes-20-2"}) {
    std::string source;
    const Scenario s = scenario_from_json(load_document(name, source), source);
    EXPECT_FALSE(s.note.empty()) << name;
    EXPECT_FALSE(s.obstacles.empty() && s.workspace != WorkspaceShape::box) << name;
    EXPECT_EQ(s.controller, "lbf") << name;
  }
  // the same seed, the same world; another seed, another
  std::string a, b, c;
  EXPECT_EQ(load_document("pillars-20-3", a)["obstacles"], load_document("pillars-20-3", b)["obstacles"]);
  EXPECT_NE(load_document("pillars-20-3", a)["obstacles"], load_document("pillars-20-4", c)["obstacles"]);
}

TEST(BuiltinWorld, LbfKeepsEveryClearanceAndArrives) {
  for (const char* name : {"doorway-10", "pillars-20", "boxes-20"}) {
    const RunResult r = run(name, "lbf");
    EXPECT_TRUE(r.summary["all_arrived"].get<bool>()) << name;
    EXPECT_EQ(r.summary["safety_violations"], 0) << name;
    EXPECT_EQ(r.summary["collisions"], 0) << name;
    EXPECT_TRUE(r.verify.passed()) << name << "\n" << format_report(r.verify);
    EXPECT_TRUE(r.verify.obstacles);
    EXPECT_GE(r.verify.min_obstacle_clearance, 0.0) << name;
    // the simulation's own minimum agrees with verify's (every step is recorded)
    EXPECT_NEAR(r.summary["min_clearance"].get<double>(), std::min(r.verify.min_clearance, r.verify.min_obstacle_clearance),
                1e-9)
        << name;
  }
}

// a straight run at a thin wall: the certified steps never cross it, however long a step
TEST(BuiltinWorld, CertifiedStepsNeverCrossAThinWall) {
  const std::string doc = R"({"name": "wall", "workspace": {"none": {}}, "dt": 0.5, "t_end": 40,
    "obstacles": [{"segment": [[0, -3], [0, 3]]}],
    "agents": [{"start": [-6, 0.2], "goal": [6, 0.2]}, {"start": [-6, 20], "goal": [6, 20]}]})";
  // no speed limit: up to 34 m/s, steps of 17 m (with a limit lbf keeps 3.6 m from the wall
  // and no step needs shortening)
  const RunResult r = run(doc + ".json", "lbf", "");
  EXPECT_TRUE(r.summary["all_arrived"].get<bool>());
  EXPECT_EQ(r.summary["safety_violations"], 0);
  EXPECT_GE(r.verify.min_obstacle_clearance, 0.0);
  EXPECT_GT(r.summary["rejected_steps"].get<int>(), 0);  // long steps had to be shortened
}

// a controller that ignores an obstacle: the counters and verify say so
TEST(BuiltinWorld, GoingThroughAnObstacleIsCountedAndFailsVerify) {
  const std::string doc = R"({"name": "rock", "R": 30, "fence": false, "dt": 0.01, "t_end": 20,
    "obstacles": [{"circle": {"center": [0, 0], "radius": 2}}],
    "agents": [{"start": [-8, 0], "goal": [8, 0]}, {"start": [-8, 20], "goal": [8, 20]}]})";
  const RunResult r = run(doc + ".json", "apf", "--set options.k_rep=0");
  EXPECT_GT(r.summary["safety_violations"].get<int>(), 0);
  EXPECT_GT(r.summary["collisions"].get<int>(), 0);
  EXPECT_LT(r.summary["min_clearance"].get<double>(), -2.0);  // through the middle of the rock
  // apf promises no safety (docs/outputs.md, "ftnav verify"): the safety verdict fails, reported
  // but not in the exit code
  const auto safety = std::find_if(r.verify.verdicts.begin(), r.verify.verdicts.end(),
                                   [](const VerifyVerdict& v) { return v.promise == "safety"; });
  ASSERT_NE(safety, r.verify.verdicts.end());
  EXPECT_FALSE(safety->kept);
  EXPECT_FALSE(safety->promised);
  EXPECT_LT(r.verify.min_obstacle_clearance, -2.0);
}

TEST(BuiltinWorld, TheBaselinesKeepClearOfObstaclesToo) {
  for (const char* controller : {"cbf-qp", "apf"}) {
    const RunResult r = run("doorway-10", controller, "--t-end 60");
    EXPECT_EQ(r.summary["safety_violations"], 0) << controller;
    EXPECT_GE(r.verify.min_obstacle_clearance, 0.0) << controller;
  }
}

TEST(BuiltinWorld, WaypointsAreVisitedBeforeTheGoal) {
  // the agent must pass (0, 10) and (10, 10) before its goal (10, 0)
  const std::string doc = R"({"name": "wp", "workspace": {"box": {"min": [-20, -20], "max": [20, 20]}}, "dt": 0.01,
    "t_end": 60, "max_speed": 2, "waypoint_tolerance": 0.5,
    "agents": [{"start": [0, 0], "goal": [10, 0], "waypoints": [[0, 10], [10, 10]]},
               {"start": [-15, -15], "goal": [-15, 15]}]})";
  Scenario s = scenario_from_json(json::parse(doc), "wp");
  Simulation sim(Model(s, "lbf"));
  double closest[2] = {1e9, 1e9};
  while (sim.step()) {
    const auto& x = sim.state().x;
    closest[0] = std::min(closest[0], std::hypot(x[0] - 0.0, x[1] - 10.0));
    closest[1] = std::min(closest[1], std::hypot(x[0] - 10.0, x[1] - 10.0));
  }
  EXPECT_TRUE(sim.state().arrived[0]);
  EXPECT_LE(closest[0], 0.5 + 1e-9);
  EXPECT_LE(closest[1], 0.5 + 1e-9);
  // along the three legs: at least 10 + 10 + 10 less the corners cut within the tolerance
  EXPECT_GT(sim.state().path_length[0], 28.0);
}

}  // namespace
}  // namespace ftnav
