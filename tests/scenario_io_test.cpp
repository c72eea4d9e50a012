// Scenario documents in process (src/scenario_io.cpp):
//  (a) a table of bad documents, each with the one line the user reads: every check of
//      scenario_from_json (missing and wrong-typed fields, values out of range, points of the
//      wrong size or in the wrong place, unknown fields with their did-you-mean, generator and
//      fence problems) names its field path and says what is wrong, exactly;
//  (b) to_json of a resolved scenario is a document that reads back to the same scenario
//      (scenario.json of every run directory), for 2D and 3D, explicit and generated agents;
//  (c) resolve_scenario's overrides: --dt, --t-end, --seed land in the parameters, --set
//      settings apply in order (the later wins), and a bad overridden value is blamed on the
//      override, not on the document; apply_setting returns the field path it set.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ftnav/builtin.hpp"
#include "ftnav/error.hpp"
#include "ftnav/model.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {
namespace {

using nlohmann::json;

// --- (a) bad documents --------------------------------------------------------------------

struct BadDocument {
  const char* text;      // the whole document
  const char* expected;  // InputError::what() when it is read as "t.json"
};

// Two agents in a disk of R = 12 (its fence is 19 agents of radius 0.99 on the circle).
#define OK_AGENTS R"("agents": [{"start": [-6, 0], "goal": [6, 0]}, {"start": [0, -6], "goal": [0, 6]}])"

const BadDocument kBadDocuments[] = {
    // the document itself
    {R"([])", "t.json: expected an object, got an array"},
    {R"("scenario")", "t.json: expected an object, got a string \"scenario\""},
    // unknown fields, with and without a plausible typo
    {R"({"dtt": 0.1, )" OK_AGENTS "}", "t.json: dtt: unknown field (did you mean \"dt\"?)"},
    {R"({"zzzzzzzz": 1, )" OK_AGENTS "}", "t.json: zzzzzzzz: unknown field"},
    // name, dimension, R, seed
    {R"({"name": "", )" OK_AGENTS "}", "t.json: name: must be a non-empty name without '/'"},
    {R"({"name": "a/b", )" OK_AGENTS "}", "t.json: name: must be a non-empty name without '/'"},
    {R"({"name": 7, )" OK_AGENTS "}", "t.json: name: expected a string, got a number"},
    {R"({"dimension": 4, )" OK_AGENTS "}", "t.json: dimension: must be 2 or 3"},
    {R"({"dimension": 1, )" OK_AGENTS "}", "t.json: dimension: must be 2 or 3"},
    {R"({"dimension": 2.5, )" OK_AGENTS "}", "t.json: dimension: expected an integer, got 2.5"},
    {R"({"dimension": "2", )" OK_AGENTS "}", "t.json: dimension: expected a number, got a string \"2\""},
    {R"({"R": 0, )" OK_AGENTS "}", "t.json: R: must be > 0"},
    {R"({"R": -5, )" OK_AGENTS "}", "t.json: R: must be > 0"},
    {R"({"R": true, )" OK_AGENTS "}", "t.json: R: expected a number, got a boolean"},
    {R"({"seed": -1, )" OK_AGENTS "}", "t.json: seed: must be >= 0"},
    {R"({"seed": 1.5, )" OK_AGENTS "}", "t.json: seed: expected an integer, got 1.5"},
    // the paper's parameters
    {R"({"r": 0, )" OK_AGENTS "}", "t.json: r: must be > 0"},
    {R"({"d_c": 1.98, )" OK_AGENTS "}", "t.json: d_c: must be > 2 r = 1.98, got 1.98"},
    {R"({"r": 1, "d_c": 1.5, )" OK_AGENTS "}", "t.json: d_c: must be > 2 r = 2, got 1.5"},
    {R"({"eps": 0, )" OK_AGENTS "}", "t.json: eps: must be >= 1e-300 (1/eps must be finite), got 0"},
    {R"({"eps": 1e-320, )" OK_AGENTS "}", "t.json: eps: must be >= 1e-300 (1/eps must be finite), got 9.99989e-321"},
    {R"({"alpha": 1, )" OK_AGENTS "}", "t.json: alpha: must be in (0, 1), got 1"},
    {R"({"alpha": 0, )" OK_AGENTS "}", "t.json: alpha: must be in (0, 1), got 0"},
    {R"({"alpha": -0.5, )" OK_AGENTS "}", "t.json: alpha: must be in (0, 1), got -0.5"},
    {R"({"k1": -1, )" OK_AGENTS "}", "t.json: k1: must be > 0, got -1"},
    {R"({"goal_tolerance": 0, )" OK_AGENTS "}", "t.json: goal_tolerance: must be > 0"},
    {R"({"dt": 0, )" OK_AGENTS "}", "t.json: dt: must be > 0, got 0"},
    {R"({"dt": -0.001, )" OK_AGENTS "}", "t.json: dt: must be > 0, got -0.001"},
    {R"({"dt": "nan", )" OK_AGENTS "}", "t.json: dt: expected a number, got a string \"nan\""},
    {R"({"dt": null, "t_end": 0, )" OK_AGENTS "}", "t.json: t_end: must be > 0, got 0"},  // null: the default
    {R"({"t_end": 1e10, )" OK_AGENTS "}", "t.json: t_end: more than 10^12 steps of dt"},
    // controller, certified, integrator, options
    {R"({"controller": 5, )" OK_AGENTS "}", "t.json: controller: expected a string, got a number"},
    {R"({"certified": "yes", )" OK_AGENTS "}", "t.json: certified: expected true or false, got a string \"yes\""},
    {R"({"integrator": "rk4", )" OK_AGENTS "}", "t.json: integrator: \"rk4\" is not one of \"euler\", \"rk45\""},
    {R"({"options": 5, )" OK_AGENTS "}", "t.json: options: expected an object, got a number"},
    // agents
    {R"({"R": 12})", "t.json: agents: missing: give agents, or a generator"},
    {R"({"R": 12, "generator": {"type": "random", "count": 2}, )" OK_AGENTS "}",
     "t.json: generator: give either agents or generator, not both"},
    {R"({"R": 12, "agents": []})", "t.json: agents: needs at least one agent"},
    {R"({"R": 12, "agents": 5})", "t.json: agents: expected an array, got a number"},
    {R"({"R": 12, "agents": [[-6, 0]]})", "t.json: agents[0]: expected an object, got an array"},
    {R"({"R": 12, "agents": [{"start": [1, 2, 3], "goal": [6, 0]}]})",
     "t.json: agents[0].start: expected 2 numbers, got 3"},
    {R"({"dimension": 3, "R": 12, "agents": [{"start": [-6, 0], "goal": [6, 0, 0]}]})",
     "t.json: agents[0].start: expected 3 numbers, got 2"},
    {R"({"R": 12, "agents": [{"start": [-6, 0], "goal": [6, 0]}, {"start": [0, -6], "goal": "x"}]})",
     "t.json: agents[1].goal: expected 2 numbers, got a string \"x\""},
    {R"({"R": 12, "agents": [{"start": [1, "a"], "goal": [6, 0]}]})",
     "t.json: agents[0].start[1]: expected a number, got a string \"a\""},
    {R"({"R": 12, "agents": [{"start": [-6, 0]}]})", "t.json: agents[0].goal: missing"},
    {R"({"R": 12, "agents": [{"goal": [-6, 0]}]})", "t.json: agents[0].start: missing"},
    {R"({"R": 12, "agents": [{"stat": [-6, 0], "goal": [6, 0]}]})",
     "t.json: agents[0].stat: unknown field (did you mean \"start\"?)"},
    // where the agents are
    {R"({"R": 12, "agents": [{"start": [13, 0], "goal": [6, 0]}]})",
     "t.json: agents[0].start: outside the workspace (distance 13 from the centre, R = 12)"},
    {R"({"R": 12, "agents": [{"start": [0, 0], "goal": [0, -12]}]})",
     "t.json: agents[0].goal: outside the workspace (distance 12 from the centre, R = 12)"},
    {R"({"R": 12, "agents": [{"start": [-6, 0], "goal": [6, 0]}, {"start": [-5, 0], "goal": [0, 6]}]})",
     "t.json: agents[0].start: 1 m from agents[1].start, not more than d_c = 2"},
    {R"({"R": 12, "agents": [{"start": [-6, 0], "goal": [6, 0]}, {"start": [0, -6], "goal": [6, 1.5]}]})",
     "t.json: agents[0].goal: 1.5 m from agents[1].goal, not more than d_c = 2"},
    {R"({"R": 12, "agents": [{"start": [11, 0], "goal": [-6, 0]}]})",
     "t.json: agents[0].start: 1 m from static_agents[0] (fence), not more than d_c = 2"},
    // static agents and the fence
    {R"({"R": 12, "static_agents": {"position": [0, 0]}, )" OK_AGENTS "}",
     "t.json: static_agents: expected an array, got an object"},
    {R"({"R": 12, "static_agents": [{"radius": 1}], )" OK_AGENTS "}", "t.json: static_agents[0].position: missing"},
    {R"({"R": 12, "static_agents": [{"position": [3, 3], "radius": 0}], )" OK_AGENTS "}",
     "t.json: static_agents[0].radius: must be > 0"},
    {R"({"R": 12, "static_agents": [{"position": [3, 3], "lable": "x"}], )" OK_AGENTS "}",
     "t.json: static_agents[0].lable: unknown field (did you mean \"label\"?)"},
    {R"({"R": 12, "fence": false, "static_agents": [{"position": [-5, 0], "label": "rock"}], )" OK_AGENTS "}",
     "t.json: agents[0].start: 1 m from static_agents[0] (rock), not more than d_c = 2"},
    {R"({"R": 12, "fence": {"count": -1}, )" OK_AGENTS "}", "t.json: fence.count: must be >= 0"},
    {R"({"R": 12, "fence": {"count": 1e9}, )" OK_AGENTS "}", "t.json: fence.count: at most 10^8 fence agents"},
    {R"({"R": 12, "fence": {"radius": -1}, )" OK_AGENTS "}", "t.json: fence.radius: must be > 0"},
    {R"({"R": 12, "fence": "yes", )" OK_AGENTS "}", "t.json: fence: expected an object, got a string \"yes\""},
    {R"({"R": 12, "fence": {"cnt": 3}, )" OK_AGENTS "}", "t.json: fence.cnt: unknown field (did you mean \"count\"?)"},
    {R"({"R": 12, "fence": false, "agents": [{"start": [-6, 0], "goal": [6, 0]}]})",
     "t.json: agents: one agent and no static agent: the barrier needs a nearest agent (keep the fence, or add a "
     "static agent)"},
    // 2 pi 1e9 / (d_c + 2 r) = 6.28319e9 / 3.98 fence agents
    {R"({"R": 1e9, )" OK_AGENTS "}",
     "t.json: R: the fence would need about 1.57869e+09 agents, more than 10^8: give fence.count, or fence: false"},
    // generators
    {R"({"R": 12, "generator": {"type": "random", "count": 0}})", "t.json: generator.count: must be >= 1"},
    {R"({"R": 12, "generator": {"type": "random"}})", "t.json: generator.count: must be >= 1"},
    {R"({"R": 12, "generator": {"type": "random", "count": 2.5}})",
     "t.json: generator.count: expected an integer, got 2.5"},
    {R"({"R": 12, "generator": {"type": "circle", "count": 1e9}})", "t.json: generator.count: at most 10^8 agents"},
    {R"({"R": 12, "generator": {"type": "rand", "count": 2}})",
     "t.json: generator.type: unknown generator \"rand\" (expected \"circle\" or \"random\"), did you mean "
     "\"random\"?"},
    {R"({"R": 12, "generator": {"type": "spiral", "count": 2}})",
     "t.json: generator.type: unknown generator \"spiral\" (expected \"circle\" or \"random\")"},
    {R"({"R": 12, "generator": {"type": "random", "count": 2, "kount": 3}})",
     "t.json: generator.kount: unknown field (did you mean \"count\"?)"},
    {R"({"R": 12, "generator": {"type": "random", "count": 2, "radius": 3}})",
     "t.json: generator.radius: expected [lo, hi], the range of the agents' radii [m]"},
    {R"({"R": 12, "generator": {"type": "circle", "count": 2, "radius": 12}})",
     "t.json: generator.radius: must be in (0, R)"},
    {R"({"R": 12, "generator": {"type": "random", "count": 500}})",
     "t.json: generator.count: cannot place 500 starts and goals farther apart than their safety distances in the workspace"},
    // two agents on a circle of radius 0.9: 1.8 m apart; generated agents are named by number
    {R"({"R": 12, "generator": {"type": "circle", "count": 2, "radius": 0.9}})",
     "t.json: generator: agent 0 start: 1.8 m from generator: agent 1 start, not more than d_c = 2"},
};
#undef OK_AGENTS

TEST(ScenarioFromJson, EveryBadDocumentGivesItsOneLine) {
  ASSERT_GE(std::size(kBadDocuments), 25u);
  for (const BadDocument& row : kBadDocuments) {
    SCOPED_TRACE(row.text);
    const json doc = json::parse(row.text);
    try {
      (void)scenario_from_json(doc, "t.json");
      ADD_FAILURE() << "read without an error; expected: " << row.expected;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), row.expected);
      EXPECT_EQ(e.source(), "t.json");
    }
  }
}

// The table's documents are bad for one reason only: each with its faulty field taken out or
// made right reads. Checked for the base document, which all the top-level rows extend.
TEST(ScenarioFromJson, TheTablesBaseDocumentIsGood) {
  const Scenario s = scenario_from_json(
      json::parse(R"({"R": 12, "agents": [{"start": [-6, 0], "goal": [6, 0]}, {"start": [0, -6], "goal": [0, 6]}]})"),
      "t.json");
  EXPECT_EQ(s.N(), 2u);
  // the automatic fence: the smallest M with 2 R sin(pi / M) < d_c + 2 r = 3.98, i.e. M = 19
  EXPECT_EQ(s.M(), 19u);
  EXPECT_EQ(s.source, "t.json");
}

// A syntax error in JSON text is an InputError naming the line and column.
TEST(ParseJson, MalformedTextNamesLineAndColumn) {
  try {
    (void)parse_json("{\n  \"R\": 12,\n  oops\n}", "t.json");
    FAIL() << "malformed JSON was read";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("t.json: malformed JSON: ", 0), 0u) << what;
    EXPECT_NE(what.find("line 3"), std::string::npos) << what;
  }
}

// --- (b) round trip -------------------------------------------------------------------------

// to_json(s) read back gives a scenario whose to_json is identical, and whose arrays are the
// same bits (the JSON form of a double reads back to the same double).
void expect_round_trip(const Scenario& s) {
  const nlohmann::ordered_json first = to_json(s);
  const Scenario back = scenario_from_json(json::parse(first.dump()), "scenario.json");
  EXPECT_EQ(to_json(back).dump(), first.dump());
  EXPECT_EQ(back.dimension, s.dimension);
  ASSERT_EQ(back.start.size(), s.start.size());
  ASSERT_EQ(back.goal.size(), s.goal.size());
  ASSERT_EQ(back.static_position.size(), s.static_position.size());
  EXPECT_EQ(std::memcmp(back.start.data(), s.start.data(), s.start.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(back.goal.data(), s.goal.data(), s.goal.size() * sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(back.static_position.data(), s.static_position.data(),
                        s.static_position.size() * sizeof(double)),
            0);
  EXPECT_EQ(back.static_radius, s.static_radius);
  EXPECT_EQ(back.static_label, s.static_label);
  EXPECT_EQ(back.params.dt, s.params.dt);
  EXPECT_EQ(back.params.alpha, s.params.alpha);
  EXPECT_EQ(back.R, s.R);
  EXPECT_EQ(back.seed, s.seed);
  EXPECT_EQ(back.controller, s.controller);
  EXPECT_EQ(back.certified, s.certified);
  EXPECT_EQ(back.integrator, s.integrator);
  EXPECT_EQ(back.options, s.options);
  // the document written is resolved: no generator, the fence as explicit static agents
  EXPECT_FALSE(first.contains("generator"));
  EXPECT_EQ(first["fence"], false);
  EXPECT_EQ(first["static_agents"].size(), s.M());
  EXPECT_EQ(first["agents"].size(), s.N());
}

TEST(ScenarioToJson, BuiltinsReadBackIdentical) {
  for (const char* name : {"paper-example-1", "circle-8", "random-20-3"}) {
    SCOPED_TRACE(name);
    const Scenario s = resolve_scenario(name);
    ASSERT_GT(s.M(), 0u);  // the fence is there, and must come back as static agents
    expect_round_trip(s);
  }
}

TEST(ScenarioToJson, ThreeDimensionalRandomReadsBackIdentical) {
  Overrides o;
  o.settings = {"dimension=3"};
  const Scenario s = resolve_scenario("random-20-3", o);
  ASSERT_EQ(s.dimension, 3);
  ASSERT_EQ(s.N(), 20u);
  expect_round_trip(s);
}

// What the user gave besides agents (certified, integrator, options, labelled static agents)
// survives the trip too.
TEST(ScenarioToJson, EveryFieldSurvives) {
  const Scenario s = scenario_from_json(json::parse(R"({
    "name": "all-fields", "note": "every field given", "R": 15, "seed": 42, "r": 0.4, "d_c": 1.1,
    "eps": 1000, "alpha": 0.25, "k1": 3.5, "goal_tolerance": 0.002, "dt": 0.0025, "t_end": 7,
    "controller": "lbf", "options": {"kappa": 2.5, "neighbor_velocity": "previous"},
    "certified": false, "integrator": "rk45", "fence": {"count": 40, "radius": 0.3},
    "static_agents": [{"position": [3, 3], "radius": 0.7, "label": "rock"}],
    "agents": [{"start": [-6, 0.1], "goal": [6, -0.1]}, {"start": [0.1, -6], "goal": [-0.1, 6]}]})"),
                                        "t.json");
  EXPECT_EQ(s.M(), 41u);
  EXPECT_EQ(s.static_label[0], "rock");
  EXPECT_EQ(s.static_label[1], "fence");
  expect_round_trip(s);
}

// --- (c) overrides ---------------------------------------------------------------------------

// The expected InputError::what() of resolve_scenario(name, o), or "" if it resolves.
std::string resolve_error(const std::string& name, const Overrides& o) {
  try {
    (void)resolve_scenario(name, o);
    return "";
  } catch (const InputError& e) {
    return e.what();
  }
}

TEST(ResolveScenario, TypedOverridesLandInTheParameters) {
  Overrides o;
  o.dt = 0.004;
  o.t_end = 1.5;
  o.seed = 7;
  const Scenario s = resolve_scenario("random-20", o);
  EXPECT_EQ(s.params.dt, 0.004);
  EXPECT_EQ(s.params.t_end, 1.5);
  EXPECT_EQ(s.seed, 7u);
  // the seed reaches the generator: the agents are those of random-20-7 (seed 7 in the document)
  const Scenario seven = resolve_scenario("random-20-7");
  EXPECT_EQ(s.start, seven.start);
  EXPECT_EQ(s.goal, seven.goal);
  EXPECT_NE(s.start, resolve_scenario("random-20").start);
}

TEST(ResolveScenario, SettingsApplyInOrderAfterTheTypedOverrides) {
  Overrides o;
  o.dt = 0.004;
  o.settings = {"k1=3", "dt=0.002", "k1=4", "generator.count=5", "kappa=2"};
  const Scenario s = resolve_scenario("circle-8", o);
  EXPECT_EQ(s.params.k1, 4.0);      // the later setting wins
  EXPECT_EQ(s.params.dt, 0.002);    // --set comes after --dt
  EXPECT_EQ(s.N(), 5u);             // a dotted path into the generator
  EXPECT_EQ(s.options, json({{"kappa", 2}}));  // not a field: a controller option
}

TEST(ResolveScenario, AnErrorInAnOverriddenValueNamesTheOverride) {
  Overrides dt0;
  dt0.dt = 0.0;
  EXPECT_EQ(resolve_error("circle-8", dt0), "command line: --dt: must be > 0, got 0");
  Overrides t_end;
  t_end.t_end = -2.0;
  EXPECT_EQ(resolve_error("circle-8", t_end), "command line: --t-end: must be > 0, got -2");
  Overrides seed;
  seed.seed = -3;
  EXPECT_EQ(resolve_error("circle-8", seed), "command line: --seed: must be >= 0");

  Overrides alpha;
  alpha.settings = {"alpha=2"};
  const std::string a = resolve_error("circle-8", alpha);
  EXPECT_EQ(a.rfind("--set: alpha:", 0), 0u) << a;
  EXPECT_EQ(a, "--set: alpha: must be in (0, 1), got 2");

  // the latest override of a field is the one blamed
  Overrides both;
  both.dt = 0.001;
  both.settings = {"dt=0"};
  EXPECT_EQ(resolve_error("circle-8", both), "--set: dt: must be > 0, got 0");

  // a field inside an overridden object: the override's name and the rest of the path
  Overrides gen;
  gen.settings = {R"(generator={"type": "random", "count": 0})"};
  EXPECT_EQ(resolve_error("random-20", gen), "--set: generator.count: must be >= 1");
  Overrides count;
  count.settings = {"generator.count=0"};
  EXPECT_EQ(resolve_error("random-20", count), "--set: generator.count: must be >= 1");
}

// A problem in a value the overrides did not touch is still the document's.
TEST(ResolveScenario, AnErrorInTheDocumentNamesTheDocument) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("ftnav-scenario-io-" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << R"({"R": 12, "alpha": 1.5, "agents": [{"start": [-6, 0], "goal": [6, 0]}]})";
  Overrides o;
  o.dt = 0.01;
  o.settings = {"k1=2"};
  EXPECT_EQ(resolve_error(path.string(), o), path.string() + ": alpha: must be in (0, 1), got 1.5");
  std::filesystem::remove(path);
  // and an unknown name: no such file, no such built-in, with the nearest built-in
  EXPECT_EQ(resolve_error("paper-example-l", {}),
            "paper-example-l: no such file or built-in scenario (did you mean \"paper-example-1\"?)");
}

TEST(ApplySetting, ReturnsThePathItSet) {
  json doc = *builtin_document("random-20");
  EXPECT_EQ(apply_setting(doc, "k1=5"), "k1");
  EXPECT_EQ(doc["k1"], 5);
  EXPECT_EQ(apply_setting(doc, "kappa=2.5"), "options.kappa");
  EXPECT_EQ(doc["options"]["kappa"], 2.5);
  EXPECT_EQ(apply_setting(doc, "generator.count=3"), "generator.count");
  EXPECT_EQ(doc["generator"]["count"], 3);
  // values are JSON where they parse, else strings
  EXPECT_EQ(apply_setting(doc, "neighbor_velocity=previous"), "options.neighbor_velocity");
  EXPECT_EQ(doc["options"]["neighbor_velocity"], "previous");
  EXPECT_EQ(apply_setting(doc, "certified=true"), "certified");
  EXPECT_EQ(doc["certified"], true);
  EXPECT_EQ(apply_setting(doc, "note=[1,2]"), "note");
  EXPECT_EQ(doc["note"], json::array({1, 2}));
  // a new dotted path makes its objects
  EXPECT_EQ(apply_setting(doc, "fence.count=12"), "fence.count");
  EXPECT_EQ(doc["fence"], json({{"count", 12}}));
}

TEST(ApplySetting, MalformedSettingsAreInputErrors) {
  json doc = *builtin_document("random-20");
  auto error_of = [&](const std::string& setting) {
    try {
      apply_setting(doc, setting);
      return std::string();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
  };
  EXPECT_EQ(error_of("k1"), "--set: expected KEY=VALUE, got \"k1\"");
  EXPECT_EQ(error_of(""), "--set: expected KEY=VALUE, got \"\"");
  EXPECT_EQ(error_of("=5"), "--set: expected KEY=VALUE, got \"=5\"");
  EXPECT_EQ(error_of("k1=1e999"), "--set: k1: 1e999 is not a finite number");
  EXPECT_EQ(error_of("R.x=1"), "--set: R.x: \"R\" is not an object in the scenario");
  // an array's elements: said so, not "give either agents or generator" (issue 16, item 9)
  EXPECT_EQ(error_of("agents.0.start=[1,2]"),
            "--set: agents.0.start: \"agents\" is an array: --set cannot address its elements (give them in a "
            "scenario file)");
}

TEST(Overrides, AControllerOptionFromSetIsNamedAsSetGaveItWithTheFieldItMayMean) {
  auto error_of = [](const std::string& setting, const std::string& controller) {
    try {
      const Model model(resolve_scenario("circle-4", {.dt = {}, .t_end = {}, .seed = {}, .settings = {setting}}), controller,
                        controller.empty() ? "" : "command line");
      return std::string();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
  };
  // the option is --set's, whichever source named the controller
  EXPECT_EQ(error_of("max_neighbors=2.5", "orca"), "--set: options.max_neighbors: must be a whole number");
  // a word that is not an option may be a misspelt scenario field
  EXPECT_EQ(error_of("kk1=20", ""),
            "--set: options.kk1: not an option of controller lbf (did you mean the scenario field \"k1\"?)");
}

}  // namespace
}  // namespace ftnav
