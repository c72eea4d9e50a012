// ObstacleMap (src/obstacle_map.cpp, src/obstacle_grid.cpp) against slow obvious references:
//   - signed distances against verify's brute force (src/verify_world.cpp, written apart) and
//     against a dense sampling of each shape's boundary;
//   - the grid's queries against a scan of every part;
//   - the closest approach of a straight-line motion against a dense sampling of the motion.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "ftnav/obstacles.hpp"
#include "ftnav/scenario_io.hpp"
#include "verify_world.hpp"

namespace ftnav {
namespace {

// A 2D world with every shape: a concave polygon (an L, given clockwise), a triangle
// (counter-clockwise), a segment, a circle, a box, and the walls of a box workspace.
Scenario world_2d() {
  return scenario_from_json(nlohmann::json::parse(R"({
    "name": "w", "workspace": {"box": {"min": [-30, -30], "max": [30, 30]}},
    "obstacles": [
      {"polygon": [[0, 0], [0, 10], [4, 10], [4, 4], [10, 4], [10, 0]]},
      {"polygon": [[-20, -20], [-10, -20], [-15, -12]]},
      {"segment": [[-20, 10], [-8, 18]]},
      {"circle": {"center": [15, -15], "radius": 4}},
      {"box": {"min": [-25, 0], "max": [-18, 5]}}],
    "agents": [{"start": [20, 20], "goal": [25, 25]}, {"start": [-5, -5], "goal": [-5, 25]}]
  })"),
                            "test");
}

Scenario world_3d() {
  return scenario_from_json(nlohmann::json::parse(R"({
    "name": "w3", "dimension": 3, "workspace": {"box": {"min": [-20, -20, -20], "max": [20, 20, 20]}},
    "obstacles": [{"box": {"min": [0, 0, 0], "max": [5, 3, 8]}}, {"sphere": {"center": [-8, -8, 4], "radius": 3}}],
    "agents": [{"start": [15, 15, 15], "goal": [-15, 15, 15]}, {"start": [-15, -15, -15], "goal": [15, -15, 15]}]
  })"),
                            "test");
}

std::vector<double> random_point(std::mt19937_64& rng, int dim, double half) {
  std::uniform_real_distribution<double> u(-half, half);
  std::vector<double> p(dim);
  for (double& c : p) c = u(rng);
  return p;
}

// every part's contact, by a scan of all parts: a query of radius 1e9 covers every cell of the
// grid, so its candidates are all parts (the reference for queries of a smaller radius)
std::vector<ObstacleContact> all_contacts(const ObstacleMap& map, const double* x, double radius) {
  std::vector<ObstacleContact> out;
  // the parts a query can report are those whose signed distance is <= radius; contact() of
  // each is the reference value, the grid only chooses which to compute
  for (std::uint32_t p = 0; p < map.parts(); ++p) {
    ObstacleContact c;
    bool found = false;
    map.for_each_near(x, 1e9, [&](const ObstacleContact& q) {
      if (q.part == p) {
        c = q;
        found = true;
      }
    });
    if (found && c.distance <= radius) out.push_back(c);
  }
  return out;
}

TEST(ObstacleMap, NearestAgreesWithVerifysBruteForce) {
  for (const Scenario& s : {world_2d(), world_3d()}) {
    const ObstacleMap map(s);
    std::mt19937_64 rng(7);
    for (int q = 0; q < 20000; ++q) {
      const std::vector<double> x = random_point(rng, s.dimension, 32.0);
      const verify_world::Nearest ref = verify_world::nearest_obstacle(s, x.data());
      const ObstacleContact c = map.nearest(x.data(), 1e9);
      ASSERT_NEAR(c.distance, ref.distance, 1e-12) << "point " << q;
      double gap = 0.0;
      for (int k = 0; k < s.dimension; ++k) gap = std::max(gap, std::abs(c.point[k] - ref.point[k]));
      // the same point unless two parts tie
      if (std::abs(c.distance) > 1e-9) {
        EXPECT_LT(gap, 1e-9 + 2.0 * std::abs(c.distance)) << "point " << q;
      }
    }
  }
}

TEST(ObstacleMap, ContactIsTheNearestOfADenseBoundarySampleAndItsNormalPointsOut) {
  const Scenario s = world_2d();
  const ObstacleMap map(s);
  // the L polygon's boundary, sampled every 1 mm
  const std::vector<double>& v = s.obstacles[0].points;
  std::vector<std::array<double, 2>> boundary;
  for (std::size_t e = 0; e < v.size() / 2; ++e) {
    const double *a = &v[2 * e], *b = &v[2 * ((e + 1) % (v.size() / 2))];
    const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
    for (int k = 0; k <= static_cast<int>(len * 1000); ++k) {
      const double t = k / (len * 1000);
      boundary.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])});
    }
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 13.0);
  for (int q = 0; q < 300; ++q) {
    const double x[2] = {u(rng), u(rng)};
    double best = 1e300;
    for (const auto& p : boundary) best = std::min(best, std::hypot(x[0] - p[0], x[1] - p[1]));
    double mine = 1e300;
    ObstacleContact near;
    map.for_each_near(x, 50.0, [&](const ObstacleContact& c) {
      if (map.part_obstacle(c.part) == 0 && std::abs(c.distance) < mine) {
        mine = std::abs(c.distance);
        near = c;
      }
    });
    EXPECT_NEAR(mine, best, 1e-3);
    // the sign: negative inside the L (x in [0,4]x[0,10] or [0,10]x[0,4])
    const bool inside = (x[0] > 0 && x[0] < 4 && x[1] > 0 && x[1] < 10) || (x[0] > 0 && x[0] < 10 && x[1] > 0 && x[1] < 4);
    if (mine > 1e-6) {
      EXPECT_EQ(near.distance < 0.0, inside) << x[0] << ", " << x[1];
    }
    // moving along the normal increases the signed distance at rate 1
    const double h = 1e-7;
    const double y[2] = {x[0] + h * near.normal[0], x[1] + h * near.normal[1]};
    const ObstacleContact after = map.contact(near.part, y);
    if (mine > 1e-3) {
      EXPECT_NEAR((after.distance - near.distance) / h, 1.0, 1e-5);
    }
  }
}

TEST(ObstacleMap, QueriesReportExactlyThePartsWithinTheRadius) {
  for (const Scenario& s : {world_2d(), world_3d()}) {
    const ObstacleMap map(s);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> radius(0.0, 12.0);
    for (int q = 0; q < 2000; ++q) {
      const std::vector<double> x = random_point(rng, s.dimension, 35.0);
      const double r = radius(rng);
      std::set<std::uint32_t> got, want;
      map.for_each_near(x.data(), r, [&](const ObstacleContact& c) { EXPECT_TRUE(got.insert(c.part).second); });
      for (const ObstacleContact& c : all_contacts(map, x.data(), r)) want.insert(c.part);
      ASSERT_EQ(got, want) << "query " << q << " radius " << r;
    }
  }
}

// min over 20001 samples of the motion of the signed distance to the part (a segment's
// distance unsigned, as closest_on_motion gives it: a polygon's edge is negative inside the
// polygon, also far from that edge)
double sampled_closest(const ObstacleMap& map, std::uint32_t part, const double* a, const double* b, int dim) {
  double best = 1e300;
  for (int k = 0; k <= 20000; ++k) {
    const double t = k / 20000.0;
    double p[3] = {0, 0, 0};
    for (int d = 0; d < dim; ++d) p[d] = a[d] + t * (b[d] - a[d]);
    const double d = map.contact(part, p).distance;
    best = std::min(best, map.part_is_segment(part) ? std::abs(d) : d);
  }
  return best;
}

TEST(ObstacleMap, ClosestApproachOfAMotionIsExact) {
  for (const Scenario& s : {world_2d(), world_3d()}) {
    const ObstacleMap map(s);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> step(-6.0, 6.0);
    int crossings = 0;
    for (int q = 0; q < 400; ++q) {
      const std::vector<double> a = random_point(rng, s.dimension, 28.0);
      std::vector<double> b = a;
      for (double& c : b) c += step(rng);
      for (std::uint32_t part = 0; part < map.parts(); ++part) {
        // the polygon's area is no part a query reports
        bool reported = false;
        map.for_each_part_near_motion(a.data(), b.data(), 1e9, [&](std::uint32_t p) { reported |= p == part; });
        if (!reported) continue;
        const double exact = map.closest_on_motion(part, a.data(), b.data());
        const double sampled = sampled_closest(map, part, a.data(), b.data(), s.dimension);
        double len = 0.0;
        for (int k = 0; k < s.dimension; ++k) len += (b[k] - a[k]) * (b[k] - a[k]);
        const double resolution = std::sqrt(len) / 20000.0;  // the samples miss at most this
        if (sampled <= 0.0) {
          ++crossings;
          EXPECT_LE(exact, 1e-9) << "a motion into part " << part << " must meet it";
        } else {
          EXPECT_LE(exact, sampled + 1e-12) << "part " << part;
          EXPECT_GE(exact, sampled - resolution) << "part " << part;
        }
      }
    }
    EXPECT_GT(crossings, 10);
  }
}

TEST(ObstacleMap, EitherOrientationGivesTheSameDistances) {
  auto doc = [](bool clockwise) {
    nlohmann::json poly = nlohmann::json::parse("[[0, 0], [6, 0], [6, 2], [2, 2], [2, 6], [0, 6]]");
    if (clockwise) std::reverse(poly.begin(), poly.end());
    return scenario_from_json({{"name", "o"}, {"R", 40}, {"fence", false}, {"obstacles", {{{"polygon", poly}}}},
                               {"agents", nlohmann::json::parse(R"([{"start": [20, 0], "goal": [-20, 0]},
                                                                   {"start": [0, 20], "goal": [0, -20]}])")}},
                              "test");
  };
  const ObstacleMap ccw(doc(false)), cw(doc(true));
  std::mt19937_64 rng(9);
  for (int q = 0; q < 5000; ++q) {
    const std::vector<double> x = random_point(rng, 2, 10.0);
    EXPECT_DOUBLE_EQ(ccw.nearest(x.data(), 1e9).distance, cw.nearest(x.data(), 1e9).distance);
  }
}

TEST(ObstacleMap, ThousandsOfEdgesCostAFarAgentNothing) {
  // a polygon of 4000 edges (a fine circle of radius 50): a query far inside its empty middle
  // or far outside reads no part; one near it reads only the edges close by
  nlohmann::json poly = nlohmann::json::array();
  for (int k = 0; k < 4000; ++k) {
    const double a = 2.0 * M_PI * k / 4000.0;
    poly.push_back({50.0 * std::cos(a), 50.0 * std::sin(a)});
  }
  nlohmann::json ring_doc = {{"name", "ring"}, {"R", 200}, {"fence", false},
                             {"obstacles", {{{"segment", {{-100, 100}, {-90, 100}}}}}},
                             {"agents", nlohmann::json::parse(R"([{"start": [150, 0], "goal": [-150, 0]},
                                                                 {"start": [0, 150], "goal": [0, -150]}])")}};
  for (int k = 0; k + 1 < 4000; k += 2)  // 2000 separate segments on the ring
    ring_doc["obstacles"].push_back({{"segment", {poly[k], poly[k + 1]}}});
  const Scenario s = scenario_from_json(ring_doc, "test");
  const ObstacleMap map(s);
  int reported = 0;
  const double far[2] = {120.0, 0.0}, near[2] = {50.5, 0.0};
  map.for_each_near(far, 10.0, [&](const ObstacleContact&) { ++reported; });
  EXPECT_EQ(reported, 0);
  map.for_each_near(near, 2.0, [&](const ObstacleContact&) { ++reported; });
  EXPECT_GT(reported, 0);
  EXPECT_LT(reported, 40);
}

TEST(ObstacleMap, AWallAlongAnAxisIsListedInFewCells) {
  // one straight wall along the x axis: its parts' bounding box is flat (100 m by 0). Sized by
  // that box's area alone, the cells came out 0.3 mm wide and the wall was listed in 300,000
  // of them (3.5 ms a step for two agents beside it); each side counts as at least a cell's
  // widest, so the map stays small and its queries as exact
  const Scenario s = scenario_from_json(nlohmann::json::parse(R"({
    "name": "wall", "R": 200, "fence": false, "obstacles": [{"segment": [[-50, 0], [50, 0]]}],
    "agents": [{"start": [-40, 3], "goal": [40, 3]}, {"start": [40, -3], "goal": [-40, -3]}]
  })"),
                                        "test");
  const ObstacleMap map(s);
  EXPECT_LT(map.memory_bytes(), std::size_t{64} << 10);
  for (double x : {-49.0, -10.0, 0.0, 33.3, 49.0}) {
    const double beside[2] = {x, 1.5}, far[2] = {x, 6.0};
    int reported = 0;
    map.for_each_near(beside, 2.0, [&](const ObstacleContact& c) {
      ++reported;
      EXPECT_NEAR(c.distance, 1.5, 1e-12);
    });
    EXPECT_EQ(reported, 1) << "x = " << x;
    map.for_each_near(far, 2.0, [&](const ObstacleContact&) { ++reported; });
    EXPECT_EQ(reported, 1) << "x = " << x;
  }
}

}  // namespace
}  // namespace ftnav
