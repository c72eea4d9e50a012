// Changes between steps (edit.hpp, events.hpp): stable ids, arrival per goal, a scenario's
// events against the same edits made by hand, replays, thread counts, and refused edits that
// change nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "ftnav/ftnav.hpp"

namespace ftnav {
namespace {

// Four agents crossing a disk of radius 20 (lbf, certified), with or without events.
nlohmann::json crossing(nlohmann::json events = nullptr) {
  nlohmann::json doc = {
      {"name", "edits"}, {"R", 20}, {"dt", 0.01}, {"t_end", 40}, {"controller", "lbf"},
      {"agents",
       {{{"start", {-12, 1}}, {"goal", {12, -1}}},
        {{"start", {12, 3}}, {"goal", {-12, 2}}},
        {{"start", {1, -12}}, {"goal", {-2, 12}}},
        {{"start", {-4, 12}}, {"goal", {3, -12}}}}}};
  if (!events.is_null()) doc["events"] = events;
  return doc;
}

// t_last: the time of agent 0's second goal
nlohmann::json some_events(double t_last = 30.0) {
  nlohmann::json e = nlohmann::json::parse(R"([
    {"t": 2.0, "set_goal": {"agent": 1, "goal": [4, -14]}},
    {"t": 1.0, "add": {"start": [0, 15], "goal": [0, -15], "radius": 0.8, "max_speed": 3}},
    {"t": 3.0, "remove": 2},
    {"t": 3.0, "set_max_speed": {"agent": 4, "max_speed": 2}},
    {"t": 30.0, "set_goal": {"agent": 0, "goal": [-12, 1]}}
  ])");
  e[4]["t"] = t_last;
  return e;
}

Scenario scenario_of(const nlohmann::json& doc) { return scenario_from_json(doc, "edit_test"); }

// The bits of a state: positions, velocities, ids, arrivals.
std::string bits(const Simulation& sim) {
  const State& st = sim.state();
  std::string out(reinterpret_cast<const char*>(st.x.data()), st.x.size() * sizeof(double));
  out.append(reinterpret_cast<const char*>(st.velocity.data()), st.velocity.size() * sizeof(double));
  out.append(reinterpret_cast<const char*>(st.id.data()), st.id.size() * sizeof(std::uint64_t));
  out.append(reinterpret_cast<const char*>(st.arrived.data()), st.arrived.size());
  return out + std::to_string(st.t) + st.stop_reason;
}

TEST(Edit, EventsGiveStableIdsArrivalPerGoalAndEveryAgentInTheSummary) {
  Simulation sim(scenario_of(crossing(some_events())));
  sim.run();
  const State& st = sim.state();
  EXPECT_EQ(st.stop_reason, "all arrived");
  // ids 0, 1, 3 and the added 4 remain; 2 was removed; none reused
  EXPECT_EQ(st.id, (std::vector<std::uint64_t>{0, 1, 3, 4}));
  EXPECT_EQ(st.next_id, 5u);
  const Summary s = sim.summary();
  ASSERT_EQ(s.per_agent.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(s.per_agent[k].id, k);
  EXPECT_DOUBLE_EQ(s.per_agent[4].added_at, 1.0);
  EXPECT_DOUBLE_EQ(s.per_agent[4].radius, 0.8);
  EXPECT_DOUBLE_EQ(s.per_agent[2].removed_at, 3.0);
  EXPECT_TRUE(std::isnan(s.per_agent[0].removed_at));
  // agent 0 had arrived before t = 30 and was given a new goal: it arrived again, after 30
  EXPECT_GT(s.per_agent[0].arrival_time, 30.0);
  EXPECT_DOUBLE_EQ(s.per_agent[0].goal_set_at, 30.0);
  EXPECT_LT(s.per_agent[0].final_error, 1e-3);
  EXPECT_EQ(s.counters.safety_violations, 0);
  // the new speed limit holds from t = 3 on
  EXPECT_LE(sim.scenario().speed_limit(3, 0.0), 2.0);
  EXPECT_TRUE(to_json(s)["per_agent"][2]["removed_at"].is_number());
}

TEST(Edit, EditsByHandEqualTheSameEventsAndTheRecordedScenarioRunsToTheSameBits) {
  // by hand: the edits of some_events(5) at the first state at or after their times (a run
  // stepped by hand stops once every agent has arrived; one driven by events waits for them)
  Simulation hand(scenario_of(crossing()));
  const double goal1[] = {4, -14}, goal0[] = {-12, 1};
  bool added = false, goal_set = false, removed = false, final_goal = false;
  while (hand.step()) {
    const double t = hand.state().t;
    if (!added && t >= 1.0) {
      added = true;
      EXPECT_EQ(hand.add_agent({{0, 15}, {0, -15}, 0.8, 3.0, {}}), 4u);
    }
    if (!goal_set && t >= 2.0) {
      goal_set = true;
      hand.set_goal(1, goal1);
    }
    if (!removed && t >= 3.0) {
      removed = true;
      hand.remove_agent(2);
      hand.set_max_speed(4, 2.0);
    }
    if (!final_goal && t >= 5.0) {
      final_goal = true;
      hand.set_goal(0, goal0);
    }
  }
  hand.finish_recording();
  Simulation events(scenario_of(crossing(some_events(5.0))));
  events.run();
  EXPECT_EQ(bits(hand), bits(events));
  // the hand-driven run's own record, read back from its JSON, runs to the same bits
  const Scenario again = scenario_from_json(nlohmann::json::parse(to_json(hand.recorded_scenario()).dump()), "again");
  ASSERT_EQ(again.events.size(), 5u);
  Simulation replay(again);
  replay.run();
  EXPECT_EQ(bits(hand), bits(replay));
}

TEST(Edit, SameBitsForAnyThreadCount) {
  std::string first;
  for (const int threads : {1, 2, 4}) {
    Simulation sim(scenario_of(crossing(some_events())));
    sim.set_threads(threads);
    sim.run();
    if (first.empty()) first = bits(sim);
    EXPECT_EQ(bits(sim), first) << threads << " threads";
  }
}

// An edit that is refused names its argument and changes nothing.
TEST(Edit, RefusedEditsNameTheArgumentAndChangeNothing) {
  Simulation sim(scenario_of(crossing()));
  for (int k = 0; k < 10; ++k) sim.step();
  std::string before = bits(sim);
  const double far[] = {100, 0}, ok[] = {5, 5}, bad_dim[] = {1, 2, 3}, nan_goal[] = {NAN, 0};
  auto refused = [&](auto&& edit, const std::string& field) {
    try {
      edit();
      ADD_FAILURE() << "accepted: " << field;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
    EXPECT_EQ(bits(sim), before) << field;
  };
  refused([&] { sim.set_goal(9, ok); }, "set_goal.agent");
  refused([&] { sim.set_goal(0, far); }, "set_goal.goal");
  refused([&] { sim.set_goal(0, bad_dim); }, "set_goal.goal");
  refused([&] { sim.set_goal(0, nan_goal); }, "set_goal.goal");
  refused([&] { sim.set_goal(0, std::span<const double>(sim.scenario().goal).subspan(2, 2)); }, "set_goal.goal");
  refused([&] { sim.set_max_speed(0, -1.0); }, "set_max_speed.max_speed");
  const std::vector<double> at_agent0(sim.state().x.begin(), sim.state().x.begin() + 2);
  refused([&] { sim.add_agent({at_agent0, {0, 0}, 0.0, 0.0, {}}); }, "add_agent.start");
  refused([&] { sim.add_agent({{0, 0}, {12, -1}, 0.0, 0.0, {}}); }, "add_agent.goal");  // agent 0's goal
  refused([&] { sim.add_agent({{0, 0}, {5, 5}, -1.0, 0.0, {}}); }, "add_agent.radius");
  refused([&] { sim.remove_agent(7); }, "remove_agent.agent");
  sim.remove_agent(3);
  before = bits(sim);
  refused([&] { sim.remove_agent(3); }, "removed");
  EXPECT_TRUE(sim.events().size() == 1);
}

TEST(Edit, ScenarioEventsAreCheckedWhenRead) {
  auto error_of = [](nlohmann::json events) -> std::string {
    try {
      scenario_of(crossing(std::move(events)));
    } catch (const InputError& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_NE(error_of({{{"t", -1}, {"remove", 0}}}).find("events[0].t"), std::string::npos);
  EXPECT_NE(error_of({{{"t", 1}, {"remove", 4}}}).find("events[0].remove"), std::string::npos);
  // ids are replayed in time order: the add at t = 1 makes id 4 before the remove at t = 2
  EXPECT_EQ(error_of({{{"t", 2}, {"remove", 4}}, {{"t", 1}, {"add", {{"start", {0, 15}}, {"goal", {0, -15}}}}}}),
            "accepted");
  EXPECT_NE(error_of({{{"t", 1}, {"remove", 0}}, {{"t", 2}, {"set_goal", {{"agent", 0}, {"goal", {1, 1}}}}}})
                .find("was removed"),
            std::string::npos);
  EXPECT_NE(error_of({{{"t", 1}}}).find("give one of"), std::string::npos);
  EXPECT_NE(error_of({{{"t", 1}, {"remove", 0}, {"add", nlohmann::json::object()}}}).find("not several"),
            std::string::npos);
  EXPECT_NE(error_of({{{"t", 1}, {"set_goal", {{"agent", 0}, {"goal", {1}}}}}}).find("events[0].set_goal.goal"),
            std::string::npos);
}

TEST(Edit, AnAddedAgentOverlappingAnotherAtItsTimeStopsTheRunWithItsEvent) {
  // agent 0 starts at (-12, 1): an agent added there at t = 0 overlaps it
  const nlohmann::json events = {{{"t", 0}, {"add", {{"start", {-12, 1.5}}, {"goal", {0, 15}}}}}};
  try {
    Simulation sim(scenario_of(crossing(events)));
    sim.run();
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("events[0].add.start"), std::string::npos) << e.what();
  }
}

TEST(Edit, RunWriterWritesARunDirectoryKeyedByIds) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "ftnav_edit_test_run";
  fs::remove_all(dir);
  Simulation sim(scenario_of(crossing(some_events())));
  {
    RunWriter out(sim, dir, 50);
    while (sim.step()) {
    }
    out.close();
  }
  // trajectory rows: agent 2 until t = 3, agent 4 from t = 1
  std::ifstream in(dir / "trajectory.csv");
  std::string line;
  std::getline(in, line);
  double last_2 = -1, first_4 = -1;
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string t, agent;
    std::getline(row, t, ',');
    std::getline(row, agent, ',');
    if (agent == "2") last_2 = std::stod(t);
    if (agent == "4" && first_4 < 0) first_4 = std::stod(t);
  }
  EXPECT_LT(last_2, 3.0 + 1e-9);
  EXPECT_GE(last_2, 2.5 - 1e-9);
  EXPECT_NEAR(first_4, 1.0, 1e-9);
  const Scenario written = resolve_scenario((dir / "scenario.json").string());
  EXPECT_EQ(written.events.size(), 5u);
  EXPECT_EQ(written.N(), 4u);
  std::ifstream summary(dir / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(summary);
  EXPECT_EQ(j["per_agent"].size(), 5u);
  EXPECT_EQ(j["per_agent"][4]["added_at"], 1.0);
  // verify replays the events on its own: every frame's agents, no pair too close, B as recorded
  const VerifyReport report = verify_run(dir);
  EXPECT_TRUE(report.passed()) << format_report(report);
  EXPECT_EQ(report.agents, 5u);
  // a trajectory whose agents are not those the events leave is refused
  nlohmann::json doc = nlohmann::json::parse(std::ifstream(dir / "scenario.json"));
  doc["events"].erase(2);  // agent 2 would still be there after t = 3
  std::ofstream(dir / "scenario.json") << doc.dump();
  EXPECT_THROW(verify_run(dir), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ftnav

namespace ftnav {
namespace {

TEST(Edit, ARunThatHasArrivedWaitsOnlyForEventsBeforeTEnd) {
  // a new goal at t = 100 > t_end = 40: the run ends when every agent has arrived
  Simulation sim(scenario_of(crossing({{{"t", 100}, {"set_goal", {{"agent", 0}, {"goal", {-12, -4}}}}}})));
  sim.run();
  EXPECT_EQ(sim.state().stop_reason, "all arrived");
  EXPECT_LT(sim.state().t, 40.0);
}

TEST(Edit, AnAgentAddedWithoutALimitGetsTheDocumentsTopLevelMaxSpeed) {
  nlohmann::json doc = crossing({{{"t", 0.5}, {"add", {{"start", {0, 15}}, {"goal", {0, -15}}}}}});
  doc["max_speed"] = 3.0;
  Simulation sim(scenario_of(doc));
  while (sim.state().t < 1.0) sim.step();
  EXPECT_DOUBLE_EQ(sim.scenario().speed_limit(4, 0.0), 3.0);  // by the event
  const std::uint64_t id = sim.add_agent({{15, 0}, {-15, -6}, 0.0, 0.0, {}});
  EXPECT_DOUBLE_EQ(sim.scenario().speed_limit(slot_of(sim.state(), id), 0.0), 3.0);  // by hand
  sim.set_max_speed(id, 1.0);
  sim.set_max_speed(id, 0.0);  // back to the document's
  EXPECT_DOUBLE_EQ(sim.scenario().speed_limit(slot_of(sim.state(), id), 0.0), 3.0);
  // the log holds the limits as applied: the recorded scenario needs no top-level max_speed
  EXPECT_DOUBLE_EQ(sim.events().back().max_speed, 3.0);
  EXPECT_DOUBLE_EQ(sim.events()[1].added.max_speed, 3.0);
}

}  // namespace
}  // namespace ftnav
