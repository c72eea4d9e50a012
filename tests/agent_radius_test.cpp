// Agents of their own size and speed (docs/scenario-format.md, "agents"): each pair keeps its
// own safety distance r_i + r_j + m (m = d_c - 2 r), each agent its own speed limit, and a
// scenario that gives neither runs as before. Checked against distances and speeds recomputed
// in the test from every recorded state, not against the simulation's own counters.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"

namespace ftnav {
namespace {

using nlohmann::json;

// Every recorded state of a run: positions and the velocity applied from them.
struct Keep : Recorder {
  std::vector<std::vector<double>> x, v;
  void record(const Frame& f) override {
    x.emplace_back(f.x.begin(), f.x.end());
    v.emplace_back(f.v.begin(), f.v.end());
  }
};

json base(int dim = 2) {
  return {{"name", "radii"}, {"dimension", dim}, {"R", 60.0}, {"r", 0.5}, {"d_c", 1.2},
          {"k1", 2.0},       {"dt", 1e-3},       {"t_end", 40.0}};
}

Scenario read(const json& doc) { return scenario_from_json(doc, "t.json"); }

// min over recorded states and pairs (kinetic-kinetic, kinetic-static) of distance minus the
// pair's safety distance r_i + r_j + (d_c - 2 r), computed here from the radii given
double least_clearance(const Scenario& s, const Keep& k, const std::vector<double>& radius) {
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  const double m = s.params.d_c - 2.0 * s.params.r;
  double least = std::numeric_limits<double>::infinity();
  for (const auto& x : k.x)
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n + s.M(); ++j) {
        if (j == i) continue;
        double d2 = 0.0;
        for (std::size_t c = 0; c < dim; ++c) {
          const double other = j < n ? x[j * dim + c] : s.static_position[(j - n) * dim + c];
          d2 += (x[i * dim + c] - other) * (x[i * dim + c] - other);
        }
        const double r_j = j < n ? radius[j] : s.static_radius[j - n];
        least = std::min(least, std::sqrt(d2) - (radius[i] + r_j + m));
      }
    }
  return least;
}

TEST(AgentRadius, DefaultRadiiGiveDcExactly) {
  json doc = base();
  doc["agents"] = {{{"start", {-10, 0}}, {"goal", {10, 0}}}, {{"start", {10, 1}}, {"goal", {-10, 1}}}};
  const Scenario s = read(doc);
  EXPECT_TRUE(s.radius.empty()) << "no radius given: none stored";
  for (std::size_t i = 0; i < s.N(); ++i)
    for (std::size_t j = 0; j < s.N() + s.M(); ++j)
      if (i != j) {
        EXPECT_EQ(s.safety_distance(i, j), s.params.d_c);  // bit for bit
      }
  EXPECT_EQ(s.largest_excess(), 0.0);
  // and the document writes back without per-agent fields
  EXPECT_FALSE(to_json(s)["agents"][0].contains("radius"));
  EXPECT_FALSE(to_json(s)["agents"][0].contains("max_speed"));
}

TEST(AgentRadius, ReadWrittenBackAndTopLevelSpeed) {
  json doc = base();
  doc["max_speed"] = 2.5;
  doc["agents"] = {{{"start", {-10, 0}}, {"goal", {10, 0}}, {"radius", 1.5}},
                   {{"start", {10, 5}}, {"goal", {-10, 5}}, {"max_speed", 1.0}}};
  const Scenario s = read(doc);
  ASSERT_EQ(s.radius.size(), 2u);
  EXPECT_EQ(s.radius[0], 1.5);
  EXPECT_EQ(s.radius[1], 0.5);
  EXPECT_EQ(s.max_speed, (std::vector<double>{2.5, 1.0})) << "the top level for the agent that gives none";
  EXPECT_DOUBLE_EQ(s.safety_distance(0, 1), 1.5 + 0.5 + (1.2 - 1.0));
  // the fence (radius r) against agent 0: r_0 + r + m
  EXPECT_DOUBLE_EQ(s.safety_distance(0, 2), 1.5 + 0.5 + 0.2);
  const Scenario back = read(json::parse(to_json(s).dump()));
  EXPECT_EQ(back.radius, s.radius);
  EXPECT_EQ(back.max_speed, s.max_speed);
}

TEST(AgentRadius, BadRadiusOrSpeedIsOneLineNamingTheField) {
  auto error_of = [](const json& doc) -> std::string {
    try {
      read(doc);
    } catch (const InputError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  json doc = base();
  doc["agents"] = {{{"start", {-10, 0}}, {"goal", {10, 0}}, {"radius", -1}}, {{"start", {10, 5}}, {"goal", {-10, 5}}}};
  EXPECT_EQ(error_of(doc), "t.json: agents[0].radius: must be > 0, got -1");
  doc["agents"][0]["radius"] = 1.0;
  doc["agents"][1]["max_speed"] = 0;
  EXPECT_EQ(error_of(doc), "t.json: agents[1].max_speed: must be > 0, got 0");
  doc["agents"][1].erase("max_speed");
  doc["max_speed"] = -3;
  EXPECT_EQ(error_of(doc), "t.json: max_speed: must be > 0, got -3");
  // two agents that overlap by their own radii (3 m apart, radii 2 and 1.5: safety 3.7 m)
  json overlap = base();
  overlap["agents"] = {{{"start", {0, 0}}, {"goal", {10, 0}}, {"radius", 2.0}},
                       {{"start", {3, 0}}, {"goal", {-10, 0}}, {"radius", 1.5}}};
  EXPECT_EQ(error_of(overlap), "t.json: agents[0].start: 3 m from agents[1].start, not more than their safety distance 3.7");
  json gen = base();
  gen["generator"] = {{"type", "random"}, {"count", 10}, {"radius", {2.0, 1.0}}};
  EXPECT_EQ(error_of(gen), "t.json: generator.radius: expected 0 < lo <= hi, got [2, 1]");
}

TEST(AgentRadius, RandomGeneratorDrawsRadiiAndPlacesPerPair) {
  for (const int dim : {2, 3}) {
    json doc = base(dim);
    doc["R"] = 40.0;
    doc["generator"] = {{"type", "random"}, {"count", 60}, {"radius", {0.3, 1.5}}};
    const Scenario s = read(doc);
    ASSERT_EQ(s.radius.size(), 60u);
    double lo = 1e9, hi = 0;
    for (double r_i : s.radius) {
      EXPECT_GE(r_i, 0.3);
      EXPECT_LT(r_i, 1.5);
      lo = std::min(lo, r_i);
      hi = std::max(hi, r_i);
    }
    EXPECT_LT(lo, 0.5) << "spread over the range";
    EXPECT_GT(hi, 1.2);
    // every pair of starts (and of goals) farther apart than its safety distance, by brute force
    const std::size_t d = static_cast<std::size_t>(dim);
    for (const auto* pts : {&s.start, &s.goal})
      for (std::size_t i = 0; i < 60; ++i)
        for (std::size_t j = i + 1; j < 60 + s.M(); ++j) {
          double d2 = 0;
          for (std::size_t c = 0; c < d; ++c) {
            const double o = j < 60 ? (*pts)[j * d + c] : s.static_position[(j - 60) * d + c];
            d2 += ((*pts)[i * d + c] - o) * ((*pts)[i * d + c] - o);
          }
          const double r_j = j < 60 ? s.radius[j] : s.static_radius[j - 60];
          ASSERT_GT(std::sqrt(d2), s.radius[i] + r_j + 0.2) << dim << "D " << i << " " << j;
        }
    // the same seed, the same radii; without a radius range no radius is stored
    EXPECT_EQ(read(doc).radius, s.radius);
    doc["generator"].erase("radius");
    EXPECT_TRUE(read(doc).radius.empty());
  }
}

// The issue's pillar: a static agent of radius 4 on an agent's straight path. Before, the
// controllers kept d_c from its centre (cbf-qp passed 2.02 m from it) and the summary said 0
// collisions; now every controller keeps r_i + r_s + m from it.
TEST(AgentRadius, EveryControllerKeepsItsDistanceFromALargePillar) {
  json doc = base();
  doc["static_agents"] = {{{"position", {0, 0.3}}, {"radius", 4.0}, {"label", "pillar"}}};
  doc["agents"] = {{{"start", {-15, 0}}, {"goal", {15, 0}}}, {{"start", {15, -0.4}}, {"goal", {-15, -0.4}}}};
  doc["t_end"] = 120.0;
  for (const std::string controller : {"lbf", "cbf-qp", "orca", "apf"}) {
    Simulation sim(read(doc), controller);
    Keep keep;
    sim.run(&keep, 1);
    const Summary s = sim.summary();
    const double least = least_clearance(sim.scenario(), keep, {0.5, 0.5});
    EXPECT_EQ(s.counters.collisions, 0) << controller;
    EXPECT_GT(least, -(0.2 + 1e-9)) << controller << ": a collision with the pillar (clearance " << least << ")";
    if (controller == "lbf" || controller == "cbf-qp") {
      EXPECT_EQ(s.counters.safety_violations, 0) << controller;
      EXPECT_GE(least, -1e-6) << controller;
      EXPECT_TRUE(s.all_arrived) << controller;
    }
    EXPECT_NEAR(s.min_clearance, least, 1e-9) << controller << ": summary's min_clearance against the recomputed one";
  }
}

TEST(AgentRadius, LbfKeepsEachPairsOwnDistanceAmongAgentsOfManySizes) {
  json doc = base();
  doc["R"] = 30.0;
  doc["seed"] = 5;
  doc["generator"] = {{"type", "random"}, {"count", 24}, {"radius", {0.3, 1.5}}};
  doc["t_end"] = 60.0;
  const Scenario sc = read(doc);
  Simulation sim(sc, "lbf");
  Keep keep;
  sim.run(&keep, 1);
  const Summary s = sim.summary();
  EXPECT_TRUE(s.all_arrived) << s.arrived << "/" << s.agents << " " << s.stop_reason;
  EXPECT_EQ(s.counters.safety_violations, 0);
  const double least = least_clearance(sc, keep, sc.radius);
  EXPECT_GE(least, -1e-6);
  EXPECT_NEAR(s.min_clearance, least, 1e-9);
}

TEST(AgentRadius, EachAgentKeepsItsOwnSpeedLimit) {
  json doc = base();
  doc["agents"] = {{{"start", {-20, 0}}, {"goal", {20, 0}}, {"max_speed", 1.0}},
                   {{"start", {20, 3}}, {"goal", {-20, 3}}, {"max_speed", 3.0}},
                   {{"start", {0, -20}}, {"goal", {0, 20}}}};
  doc["max_speed"] = 2.0;  // the third agent's
  doc["t_end"] = 5.0;
  const double limit[3] = {1.0, 3.0, 2.0};
  for (const std::string controller : {"lbf", "orca", "cbf-qp", "apf"}) {
    Simulation sim(read(doc), controller);
    Keep keep;
    sim.run(&keep, 1);
    double fastest[3] = {0, 0, 0};
    for (const auto& v : keep.v)
      for (int i = 0; i < 3; ++i) fastest[i] = std::max(fastest[i], std::hypot(v[2 * i], v[2 * i + 1]));
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(fastest[i], limit[i] * (1.0 + 1e-9)) << controller << " agent " << i;
      EXPECT_GE(fastest[i], 0.9 * limit[i]) << controller << " agent " << i << ": the limit, not less, in free space";
    }
  }
}

TEST(AgentRadius, UniformRadiiGiveClearanceFromTheMinimumDistance) {
  Simulation sim(resolve_scenario("circle-8"), "lbf");
  sim.run(nullptr, 0);
  const Summary s = sim.summary();
  EXPECT_EQ(s.min_clearance, s.min_distance - s.d_c);
}

}  // namespace
}  // namespace ftnav
