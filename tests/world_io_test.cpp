// Reading the world (src/world_io.cpp, src/scenario_io.cpp): every bad shape, point or route is
// refused with one line naming its field; a good world reads back from scenario.json the same.
#include <gtest/gtest.h>

#include "cli_test_util.hpp"
#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {
namespace {

using nlohmann::json;

// two agents crossing a box of 40 m with one square block in the middle
json base() {
  return json::parse(R"({
    "name": "w", "workspace": {"box": {"min": [-20, -20], "max": [20, 20]}},
    "obstacles": [{"polygon": [[-3, -3], [3, -3], [3, 3], [-3, 3]], "label": "block"}],
    "agents": [{"start": [-15, 0], "goal": [15, 0]}, {"start": [0, -15], "goal": [0, 15]}]
  })");
}

// the message of the InputError that reading doc throws ("" if it reads)
std::string error_of(const json& doc) {
  try {
    scenario_from_json(doc, "w.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(WorldIo, BadShapesNameTheirField) {
  auto with_obstacle = [](const json& ob) {
    json d = base();
    d["obstacles"] = json::array({ob});
    return d;
  };
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"polygon": [[0, 0], [4, 4], [4, 0], [0, 4]]})"))),
            "w.json: obstacles[0].polygon: not simple: edges 0 and 2 intersect");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"polygon": [[0, 0], [1, 1], [2, 2]]})"))),
            "w.json: obstacles[0].polygon: edges 0 and 2 overlap (degenerate)");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"polygon": [[0, 0], [1, 0], [1, 0], [0, 1]]})"))),
            "w.json: obstacles[0].polygon[2]: repeats the vertex before it (a zero-length edge)");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"polygon": [[0, 0], [1, 0]]})"))),
            "w.json: obstacles[0].polygon: needs at least 3 vertices, got 2");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"segment": [[1, 1], [1, 1]]})"))),
            "w.json: obstacles[0].segment: has zero length");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"box": {"min": [0, 5], "max": [1, 2]}})"))),
            "w.json: obstacles[0].box.min: must be < max in every coordinate, got 5 >= 2 in coordinate 1");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"circle": {"center": [0, 0], "radius": 0}})"))),
            "w.json: obstacles[0].circle.radius: must be > 0, got 0");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"sphere": {"center": [0, 0], "radius": 1}})"))),
            "w.json: obstacles[0].sphere: a sphere is a 3D shape; a 2D scenario takes circle");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"circle": {"center": [0, 0], "radius": 1}, "segment": []})"))),
            "w.json: obstacles[0]: give one shape per obstacle");
  EXPECT_EQ(error_of(with_obstacle(json::parse(R"({"polgon": [[0, 0], [1, 0], [0, 1]]})"))),
            "w.json: obstacles[0].polgon: unknown field (did you mean \"polygon\"?)");
  // a 2D shape in a 3D scenario
  json d3 = json::parse(R"({"name": "w3", "dimension": 3, "obstacles": [{"polygon": [[0, 0], [1, 0], [0, 1]]}],
    "agents": [{"start": [-5, 0, 0], "goal": [5, 0, 0]}, {"start": [0, -5, 0], "goal": [0, 5, 0]}]})");
  EXPECT_EQ(error_of(d3), "w.json: obstacles[0].polygon: a polygon is a 2D shape; a 3D scenario takes box or sphere");
}

TEST(WorldIo, PointsMustKeepTheirClearance) {
  json d = base();
  d["agents"][0]["start"] = {0, 0};  // inside the block
  EXPECT_EQ(error_of(d), "w.json: agents[0].start: inside obstacles[0] (polygon block), closer than its obstacle "
                         "clearance r_i + d_c - 2 r = 1.01");
  d = base();
  d["agents"][1]["goal"] = {0, 3.5};  // 0.5 m from the block, less than 1.01 m
  EXPECT_EQ(error_of(d), "w.json: agents[1].goal: 0.5 m from obstacles[0] (polygon block), closer than its obstacle "
                         "clearance r_i + d_c - 2 r = 1.01");
  d = base();
  d["agents"][1]["goal"] = {0, 19.5};  // 0.5 m from the box's wall
  EXPECT_EQ(error_of(d), "w.json: agents[1].goal: 0.5 m from a wall of the workspace box, closer than its obstacle "
                         "clearance r_i + d_c - 2 r = 1.01");
  d = base();
  d["agents"][0]["waypoints"] = json::parse("[[-10, 10], [2, 2]]");
  EXPECT_EQ(error_of(d), "w.json: agents[0].waypoints[1]: inside obstacles[0] (polygon block), closer than its "
                         "obstacle clearance r_i + d_c - 2 r = 1.01");
  d = base();
  d["agents"][0]["radius"] = 2.0;  // clearance 2.02: 1.5 m from the block is too close for it
  d["agents"][0]["start"] = {-4.5, 0};
  EXPECT_EQ(error_of(d), "w.json: agents[0].start: 1.5 m from obstacles[0] (polygon block), closer than its obstacle "
                         "clearance r_i + d_c - 2 r = 2.02");
  d = base();
  d["agents"][0]["start"] = {-25, 0};
  EXPECT_EQ(error_of(d), "w.json: agents[0].start: outside the workspace box");
}

TEST(WorldIo, WorkspaceAndFence) {
  json d = base();
  d["workspace"] = json::parse(R"({"box": {"min": [5, -20], "max": [-5, 20]}})");
  EXPECT_EQ(error_of(d), "w.json: workspace.box.min: must be < max in every coordinate, got 5 >= -5 in coordinate 0");
  d = base();
  d["fence"] = true;
  EXPECT_EQ(error_of(d), "w.json: fence: only a disk workspace has a fence (a box's walls are obstacles)");
  d = base();
  d["workspace"] = json::parse(R"({"disk": {}, "none": {}})");
  EXPECT_EQ(error_of(d), "w.json: workspace: expected one of {\"disk\": {}}, {\"box\": {min, max}}, {\"none\": {}}");
  d = base();
  d["routing"] = "visible";
  EXPECT_EQ(error_of(d), "w.json: routing: \"visible\" is not one of \"none\", \"visibility\"");
  // a box workspace has no fence, an unbounded one neither
  const Scenario s = scenario_from_json(base(), "w.json");
  EXPECT_EQ(s.M(), 0u);
  EXPECT_EQ(s.workspace, WorkspaceShape::box);
}

TEST(WorldIo, RoutingThatFindsNoPathNamesTheAgent) {
  // agent 1's goal is inside a closed ring of walls (segments leave no gap)
  json d = base();
  d["obstacles"] = json::parse(R"([{"segment": [[5, 5], [15, 5]]}, {"segment": [[15, 5], [15, 15]]},
                                   {"segment": [[15, 15], [5, 15]]}, {"segment": [[5, 15], [5, 5]]}])");
  d["agents"][1]["goal"] = {10, 10};
  d["routing"] = "visibility";
  EXPECT_EQ(error_of(d), "w.json: routing: no path for agent 1 to its goal that keeps its obstacle clearance of "
                         "1.01 m");
}

TEST(WorldIo, RoutingRoundTooManyObstaclesIsRefusedNotLeftToRun) {
  // 300 circles: 4800 nodes, 1.15e7 node pairs, more than routing takes on
  json d = base();
  d["obstacles"] = json::array();
  for (int x = 0; x < 20; ++x)
    for (int y = 0; y < 15; ++y) d["obstacles"].push_back({{"circle", {{"center", {x * 1.8 - 17.5, y * 1.8 - 13.0}}, {"radius", 0.2}}}});
  d["agents"] = json::parse(R"([{"start": [-18.8, -18.8], "goal": [18.8, 18.8]}, {"start": [18.8, -18.8], "goal": [-18.8, 18.8]}])");
  d["routing"] = "visibility";
  const std::string e = error_of(d);
  EXPECT_EQ(e.rfind("w.json: routing: the visibility graphs would need 1.152e+07 visibility tests (4800 nodes", 0), 0u) << e;
  d["routing"] = "none";
  EXPECT_EQ(error_of(d), "");
}

TEST(WorldIo, ScenarioJsonReadsBackToTheSameWorld) {
  json d = base();
  d["obstacles"].push_back(json::parse(R"({"segment": [[8, 8], [12, 14]]})"));
  d["obstacles"].push_back(json::parse(R"({"circle": {"center": [-10, 10], "radius": 2}})"));
  d["agents"][0]["waypoints"] = json::parse("[[-10, -8]]");
  d["routing"] = "visibility";
  const Scenario a = scenario_from_json(d, "w.json");
  const Scenario b = scenario_from_json(json::parse(to_json(a).dump()), "scenario.json");
  ASSERT_EQ(a.obstacles.size(), b.obstacles.size());
  for (std::size_t k = 0; k < a.obstacles.size(); ++k) {
    EXPECT_EQ(a.obstacles[k].shape, b.obstacles[k].shape);
    EXPECT_EQ(a.obstacles[k].points, b.obstacles[k].points);
    EXPECT_EQ(a.obstacles[k].radius, b.obstacles[k].radius);
    EXPECT_EQ(a.obstacles[k].label, b.obstacles[k].label);
  }
  EXPECT_EQ(a.waypoints, b.waypoints);
  EXPECT_EQ(a.route, b.route);
  EXPECT_EQ(a.route_start, b.route_start);
  EXPECT_EQ(a.box_min, b.box_min);
  EXPECT_EQ(a.box_max, b.box_max);
  EXPECT_FALSE(a.route.empty());  // the block is in the way of both agents
}

TEST(WorldIo, TheCommandLineWritesNothingForABadWorld) {
  test::TempDir dir("world-io");
  json d = base();
  d["obstacles"][0]["polygon"] = json::parse("[[0, 0], [4, 4], [4, 0], [0, 4]]");
  test::write_text(dir.work() / "w.json", d.dump());
  const test::CliResult r = dir.ftnav("run w.json --out out/run --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: w.json: obstacles[0].polygon: not simple: edges 0 and 2 intersect\n");
  EXPECT_FALSE(test::fs::exists(dir.work() / "out"));
}

}  // namespace
}  // namespace ftnav
