// Renumbering the agents' slots changes no result (src/renumber.hpp): a run whose agents are
// moved to random slots at the start and again every few steps gives every agent the bits of
// the run in the scenario's order, for every controller, in 2D and 3D, with and without a
// speed limit, among obstacles and walls, and on a lattice where exact ties of distance abound
// (ties and orientations must follow the agent's id, not its slot). Compared per id: position,
// velocities, barrier, arrival, path length, nearest agent, and the run's counters, extremes
// and stop.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "ftnav/builtin.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/step.hpp"
#include "renumber.hpp"

namespace ftnav {
namespace {

// agents on a square lattice of spacing 3 m, each to its mirror image through the centre:
// many pairs at exactly equal distances
nlohmann::json lattice_document() {
  nlohmann::json doc = *builtin_document("random-100");
  doc["name"] = "lattice-64";
  doc.erase("generator");
  doc["agents"] = nlohmann::json::array();
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) {
      const double x = 3.0 * a - 10.5, y = 3.0 * b - 10.5;
      doc["agents"].push_back({{"start", {x, y}}, {"goal", {-x, -y}}});
    }
  return doc;
}

// `steps` steps of dt (0: the scenario's), with a speed limit (0: none) and an integrator
Scenario scenario_for(const std::string& name, double steps, double dt, double max_speed,
                      const std::string& integrator = "euler") {
  nlohmann::json doc = name == "lattice" ? lattice_document() : *builtin_document(name == "random-3d" ? "random-150" : name);
  if (name == "random-3d") doc["dimension"] = 3;
  if (dt > 0.0) doc["dt"] = dt;
  doc["t_end"] = steps * doc["dt"].get<double>();
  if (max_speed > 0.0) doc["max_speed"] = max_speed;
  doc["integrator"] = integrator;
  return scenario_from_json(doc, "test " + name);
}

struct Runner {
  Model model;
  State st;
  Workspace ws;
  explicit Runner(const Scenario& s, const std::string& controller) : model(s, controller), ws(model) {
    init(model, st, ws);
  }
};

// bits of a double, NaN included
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_per_id(const Runner& plain, const Runner& moved) {
  const State &a = plain.st, &b = moved.st;
  const std::size_t n = plain.model.scenario().N(), dim = static_cast<std::size_t>(plain.model.scenario().dimension);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_TRUE(same(a.t, b.t));
  EXPECT_EQ(a.stop_reason, b.stop_reason);
  EXPECT_EQ(a.stop_detail, b.stop_detail);
  EXPECT_EQ(a.counters, b.counters);
  EXPECT_EQ(a.control, b.control);
  EXPECT_EQ(a.arrived_count, b.arrived_count);
  EXPECT_TRUE(same(a.min_distance, b.min_distance));
  EXPECT_TRUE(same(a.min_clearance, b.min_clearance));
  EXPECT_TRUE(same(a.max_speed, b.max_speed));
  EXPECT_TRUE(same(a.dt_min, b.dt_min));
  std::size_t differ = 0, first = n;
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t i = b.id[s];  // the plain run's slot of this agent
    bool ok = a.arrived[i] == b.arrived[s] && same(a.path_length[i], b.path_length[s]) &&
              same(a.arrival_time[i], b.arrival_time[s]) &&
              same(a.neighborhood.distance[i], b.neighborhood.distance[s]);
    const std::size_t ja = a.neighborhood.nearest[i], jb = b.neighborhood.nearest[s];
    ok = ok && (ja < n ? jb < n && b.id[jb] == ja : ja == jb);
    for (std::size_t k = 0; k < dim; ++k)
      ok = ok && same(a.x[i * dim + k], b.x[s * dim + k]) && same(a.v[i * dim + k], b.v[s * dim + k]) &&
           same(a.velocity[i * dim + k], b.velocity[s * dim + k]);
    if (!a.barrier.empty()) ok = ok && same(a.barrier[i], b.barrier[s]);
    if (!ok && differ++ == 0) first = i;
  }
  EXPECT_EQ(differ, 0u) << "agents whose state differs; the first: id " << first;
}

class SameForAnyNumbering : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(SameForAnyNumbering, EveryAgentKeepsItsBits) {
  const auto& [controller, layout] = GetParam();
  // long enough with a limit for deadlock windows (1 s), detours and arrivals
  const Scenario scenario = layout == "random"      ? scenario_for("random-300", 40, 0.0, 0.0)
                            : layout == "limited"   ? scenario_for("random-100", 400, 0.05, 2.0)
                            : layout == "random-3d" ? scenario_for("random-3d", 30, 0.0, 0.0)
                            : layout == "rk45"      ? scenario_for("random-100", 30, 0.0, 0.0, "rk45")
                            : layout == "lattice"   ? scenario_for("lattice", 400, 0.02, 2.0)
                            : layout == "pillars"   ? scenario_for("pillars-60", 200, 0.05, 2.0)
                                                    : scenario_for("doorway-40", 300, 0.05, 2.0);
  Runner plain(scenario, controller), moved(scenario, controller);
  std::mt19937_64 rng(7);
  std::vector<std::size_t> order(scenario.N());
  auto shuffle = [&] {
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::shuffle(order.begin(), order.end(), rng);
    permute_agents(moved.model, moved.st, moved.ws, order);
  };
  shuffle();
  for (int k = 0; step(plain.model, plain.st, plain.ws); ++k) {
    ASSERT_TRUE(step(moved.model, moved.st, moved.ws));
    if (k % 7 == 3) shuffle();
  }
  EXPECT_FALSE(step(moved.model, moved.st, moved.ws));
  ASSERT_GT(plain.st.steps, 0);
  ASSERT_NE(plain.st.x, scenario.start) << "the agents did not move: nothing was compared";
  expect_same_per_id(plain, moved);
}

std::vector<std::string> controller_names() {
  std::vector<std::string> names;
  for (const auto& c : controllers()) names.push_back(c.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(AllControllers, SameForAnyNumbering,
                         ::testing::Combine(::testing::ValuesIn(controller_names()),
                                            ::testing::Values("random", "limited", "random-3d", "rk45", "lattice",
                                                              "pillars", "doorway")),
                         [](const auto& info) {
                           std::string n = std::get<0>(info.param) + "_" + std::get<1>(info.param);
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

TEST(PermuteAgents, RefusesWhatIsNoPermutation) {
  Runner r(scenario_for("random-300", 2, 0.0, 0.0), "lbf");
  std::vector<std::size_t> twice(r.model.scenario().N(), 0);
  EXPECT_THROW(permute_agents(r.model, r.st, r.ws, twice), std::invalid_argument);
  EXPECT_THROW(permute_agents(r.model, r.st, r.ws, std::vector<std::size_t>(3)), std::invalid_argument);
}


// Simulation::set_spatial_order: the same frames (every recorded one, in id order), summary and
// final state as a run without it, through the step loop and through run(), with edits between
// steps; and the slots were in another order while it ran (the test would pass vacuously else)
struct Frames final : Recorder {
  std::vector<std::vector<double>> x, v, B;
  std::vector<std::vector<std::uint64_t>> id;
  void record(const Frame& f) override {
    x.emplace_back(f.x.begin(), f.x.end());
    v.emplace_back(f.v.begin(), f.v.end());
    B.emplace_back(f.B.begin(), f.B.end());
    id.emplace_back(f.id.begin(), f.id.end());
  }
};

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expect_same_runs(Simulation& plain, Simulation& sorted, const Frames& fa, const Frames& fb) {
  ASSERT_EQ(fa.x.size(), fb.x.size());
  for (std::size_t k = 0; k < fa.x.size(); ++k) {
    EXPECT_TRUE(same_bits(fa.x[k], fb.x[k]) && same_bits(fa.v[k], fb.v[k]) && same_bits(fa.B[k], fb.B[k]))
        << "frame " << k;
    EXPECT_EQ(fa.id[k], fb.id[k]) << "frame " << k;
  }
  EXPECT_TRUE(std::is_sorted(fb.id.back().begin(), fb.id.back().end()));
  const State &a = plain.state(), &b = sorted.state();
  EXPECT_EQ(a.id, b.id);  // id order again at the end
  EXPECT_TRUE(same_bits(a.x, b.x) && same_bits(a.velocity, b.velocity) && same_bits(a.path_length, b.path_length));
  EXPECT_EQ(plain.scenario().goal, sorted.scenario().goal);
  const Summary sa = plain.summary(), sb = sorted.summary();
  EXPECT_EQ(sa.counters, sb.counters);
  EXPECT_EQ(sa.control, sb.control);
  EXPECT_EQ(sa.steps, sb.steps);
  EXPECT_EQ(sa.stop_reason, sb.stop_reason);
  ASSERT_EQ(sa.per_agent.size(), sb.per_agent.size());
  for (std::size_t i = 0; i < sa.per_agent.size(); ++i) {
    EXPECT_EQ(sa.per_agent[i].id, sb.per_agent[i].id);
    EXPECT_TRUE(same(sa.per_agent[i].arrival_time, sb.per_agent[i].arrival_time));
    EXPECT_TRUE(same(sa.per_agent[i].path_length, sb.per_agent[i].path_length));
  }
}

TEST(SpatialOrder, StepLoopWithEditsGivesTheSameFrames) {
  for (const std::string controller : {"lbf", "orca", "cbf-qp"}) {
    SCOPED_TRACE(controller);
    const Scenario s = scenario_for("random-300", 300, 0.05, 2.0);
    Simulation plain(s, controller), sorted(s, controller);
    sorted.set_spatial_order(true);
    Frames fa, fb;
    plain.set_recorder(&fa, 7);
    sorted.set_recorder(&fb, 7);
    bool reordered = false;
    // free places for the agent added at step 90: the lattice points farthest from the agents
    // (its start) and from their goals (its goal)
    auto free_place = [&](const std::vector<double>& taken) {
      std::vector<double> best{0.0, 0.0};
      double best_d = 0.0;
      for (double px = -60; px <= 60; px += 3)
        for (double py = -60; py <= 60; py += 3) {
          double d = 1e300;
          for (std::size_t i = 0; i < taken.size() / 2; ++i)
            d = std::min(d, std::hypot(taken[2 * i] - px, taken[2 * i + 1] - py));
          if (d > best_d) best_d = d, best = {px, py};
        }
      return best;
    };
    for (int k = 0; k < 300; ++k) {
      const std::vector<double> place = k == 90 ? free_place(plain.state().x) : std::vector<double>{},
                                goal = k == 90 ? free_place(plain.scenario().goal) : std::vector<double>{};
      for (Simulation* sim : {&plain, &sorted}) {
        if (k == 40) sim->remove_agent(5);
        if (k == 90) sim->add_agent({place, goal, 0.0, 0.0, {}});
        if (k == 150) sim->set_goal(17, std::vector<double>{-20.0, 10.0});
        sim->step();
      }
      reordered = reordered || !std::is_sorted(sorted.state().id.begin(), sorted.state().id.end());
    }
    plain.finish_recording();
    sorted.finish_recording();
    EXPECT_TRUE(reordered) << "the slots never left id order: nothing was compared";
    sorted.set_spatial_order(false);
    expect_same_runs(plain, sorted, fa, fb);
  }
}

TEST(SpatialOrder, RunSortsLargeSwarmsAndGivesTheSameResults) {
  const Scenario s = scenario_for("random-" + std::to_string(Simulation::kSpatialOrderMin), 80, 0.0, 0.0);
  Simulation plain(s, "lbf"), sorted(s, "lbf");
  Frames fa, fb;
  for (std::int64_t k = 0; k < 80; ++k) plain.step();  // step() alone never sorts by default
  plain.set_recorder(&fa, 40);
  plain.finish_recording();
  bool reordered = false;
  sorted.run(&fb, 40, [&](const Simulation& sim) {
    reordered = reordered || !std::is_sorted(sim.state().id.begin(), sim.state().id.end());
  });
  EXPECT_TRUE(reordered);
  EXPECT_FALSE(sorted.spatial_order());
  ASSERT_EQ(fb.x.size(), 3u);  // steps 0, 40, 80 (sorted at 0 and 64)
  EXPECT_TRUE(same_bits(fa.x.back(), fb.x.back()));
  EXPECT_EQ(plain.state().id, sorted.state().id);
  EXPECT_TRUE(same_bits(plain.state().x, sorted.state().x));
  EXPECT_EQ(plain.summary().counters, sorted.summary().counters);
  EXPECT_EQ(plain.summary().control, sorted.summary().control);
  EXPECT_EQ(plain.recorded_scenario().start, s.start);
}


// a progress callback that throws while the slots are sorted leaves run() with them in id order
// and the setting as it was
TEST(SpatialOrder, RunLeftByAnExceptionPutsTheSlotsBack) {
  Simulation sim(scenario_for("random-" + std::to_string(Simulation::kSpatialOrderMin), 20, 0.0, 0.0), "lbf");
  bool reordered = false;
  EXPECT_THROW(sim.run(nullptr, 0,
                       [&](const Simulation& s) {
                         reordered = !std::is_sorted(s.state().id.begin(), s.state().id.end());
                         if (s.state().steps == 3) throw std::runtime_error("stop");
                       }),
               std::runtime_error);
  EXPECT_TRUE(reordered) << "sorted when the callback threw";
  EXPECT_FALSE(sim.spatial_order());
  EXPECT_TRUE(std::is_sorted(sim.state().id.begin(), sim.state().id.end()));
}

}  // namespace
}  // namespace ftnav
