// Visibility routing (src/routing.cpp): every leg of a route keeps the agent's obstacle
// clearance (checked by verify's brute force on a dense sampling of the leg, not by the map the
// router used), a concave wall is gone round, and the path is no longer than needed.
#include <gtest/gtest.h>

#include <cmath>

#include "ftnav/builtin.hpp"
#include "ftnav/scenario_io.hpp"
#include "verify_world.hpp"

namespace ftnav {
namespace {

using nlohmann::json;

// the legs of agent i: start, route points, goal
std::vector<std::vector<double>> legs_of(const Scenario& s, std::size_t i) {
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  std::vector<std::vector<double>> p = {{s.start.begin() + i * dim, s.start.begin() + (i + 1) * dim}};
  for (std::size_t q = 0; q < s.route_length(i); ++q) p.emplace_back(s.route_point(i, q), s.route_point(i, q) + dim);
  p.emplace_back(s.goal.begin() + i * dim, s.goal.begin() + (i + 1) * dim);
  return p;
}

// min over every leg, sampled every 1 mm, of the clearance to the nearest obstacle [m]
double route_clearance(const Scenario& s, std::size_t i, double& length) {
  const auto p = legs_of(s, i);
  double worst = 1e300;
  length = 0.0;
  for (std::size_t q = 0; q + 1 < p.size(); ++q) {
    double l2 = 0.0;
    for (std::size_t k = 0; k < p[q].size(); ++k) l2 += (p[q + 1][k] - p[q][k]) * (p[q + 1][k] - p[q][k]);
    const double len = std::sqrt(l2);
    length += len;
    const int samples = std::max(2, static_cast<int>(len * 1000));
    for (int k = 0; k <= samples; ++k) {
      double x[3] = {0, 0, 0};
      for (std::size_t d = 0; d < p[q].size(); ++d) x[d] = p[q][d] + (p[q + 1][d] - p[q][d]) * k / samples;
      worst = std::min(worst, verify_world::nearest_obstacle(s, x).distance - s.obstacle_clearance(i));
    }
  }
  return worst;
}

TEST(Routing, RoutesRoundAConcaveWallKeepTheClearance) {
  // a U open to the left, the agent inside it going right: it must leave the U by its mouth
  const Scenario s = scenario_from_json(json::parse(R"({
    "name": "u", "workspace": {"box": {"min": [-30, -30], "max": [30, 30]}}, "routing": "visibility",
    "obstacles": [{"polygon": [[-5, 8], [10, 8], [10, -8], [-5, -8], [-5, -6], [8, -6], [8, 6], [-5, 6]]}],
    "agents": [{"start": [4, 0], "goal": [20, 0]}, {"start": [-20, 20], "goal": [20, 20], "radius": 1.5}]
  })"),
                                        "test");
  double length = 0.0;
  EXPECT_GE(route_clearance(s, 0, length), -1e-9);
  EXPECT_GT(s.route_length(0), 2u);
  // out of the mouth (x = -5), round an arm's outside (y = +-9) to its far corner (10, +-8),
  // then to the goal: the shortest such path, its corners cut at the clearance, is
  //   |(4,0)-(-5,-5)| + |(-5,-5)-(-6,-9)| + |(-6,-9)-(11,-9)| + |(11,-9)-(20,0)| = 44.1 m
  const double shortest = std::hypot(9.0, 5.0) + std::hypot(1.0, 4.0) + 17.0 + std::hypot(9.0, 9.0);
  EXPECT_GT(length, 0.97 * shortest);
  EXPECT_LT(length, 1.03 * shortest);
  // the second agent sees its goal: no route point
  EXPECT_EQ(s.route_length(1), 0u);
}

TEST(Routing, EveryRouteOfTheBuiltinsKeepsItsClearance) {
  for (const char* name : {"rvo2-roadmap", "doorway-40", "pillars-30-2"}) {
    std::string source;
    json doc = load_document(name, source);
    doc["routing"] = "visibility";
    const Scenario s = scenario_from_json(doc, source);
    std::size_t routed = 0;
    for (std::size_t i = 0; i < s.N(); ++i) {
      double length = 0.0;
      EXPECT_GE(route_clearance(s, i, length), -1e-9) << name << " agent " << i;
      routed += s.route_length(i) > 0;
    }
    EXPECT_GT(routed, 0u) << name;
  }
}

TEST(Routing, BoxesIn3DAreGoneRound) {
  const Scenario s = scenario_from_json(json::parse(R"({
    "name": "b3", "dimension": 3, "workspace": {"box": {"min": [-20, -20, -20], "max": [20, 20, 20]}},
    "routing": "visibility", "obstacles": [{"box": {"min": [-3, -10, -10], "max": [3, 10, 10]}}],
    "agents": [{"start": [-10, 0, 0], "goal": [10, 0, 0]}, {"start": [-10, 15, 15], "goal": [10, 15, 15]}]
  })"),
                                        "test");
  double length = 0.0;
  EXPECT_GE(route_clearance(s, 0, length), -1e-9);
  EXPECT_GT(s.route_length(0), 0u);
}

TEST(Routing, WaypointsAreVisitedInOrderAndRoutedBetween) {
  const Scenario s = scenario_from_json(json::parse(R"({
    "name": "w", "workspace": {"box": {"min": [-30, -30], "max": [30, 30]}}, "routing": "visibility",
    "obstacles": [{"box": {"min": [-2, -20], "max": [2, 20]}}],
    "agents": [{"start": [-10, 0], "goal": [-10, 5], "waypoints": [[10, 0]]},
               {"start": [-20, -25], "goal": [20, -25]}]
  })"),
                                        "test");
  // round the wall to the waypoint, the waypoint itself, round again back
  const auto p = legs_of(s, 0);
  bool has_waypoint = false;
  for (const auto& q : p) has_waypoint |= q[0] == 10.0 && q[1] == 0.0;
  EXPECT_TRUE(has_waypoint);
  double length = 0.0;
  EXPECT_GE(route_clearance(s, 0, length), -1e-9);
  EXPECT_GT(length, 2.0 * 2.0 * 20.0);  // twice round the wall's end
  EXPECT_EQ(s.waypoints, (std::vector<double>{10.0, 0.0}));  // as given, for scenario.json
}

}  // namespace
}  // namespace ftnav
