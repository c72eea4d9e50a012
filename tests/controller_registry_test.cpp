// The table of controllers (src/controller_registry.cpp, controller_registry.hpp):
//  (a) a controller written here alone, "test-straight" (every agent straight at its goal at
//      options.speed), is added with register_controller() and then is a controller like the
//      library's: listed by controllers(), made by Model from its name, run by Simulation to
//      the end with the arrival times of straight lines (distance / speed, in whole steps);
//      its option checked against its OptionSpec (range, unknown key with did-you-mean); a
//      name taken twice is refused;
//  (b) every built-in controller's OptionSpecs agree with its factory: defaults listed, keys
//      unique, choices given, and every key accepted by make_controller with a value its spec
//      calls valid (lo for a number, the first choice, true); values outside a spec refused;
//  (c) options per controller (options_for): a controller reads its own block, or all its
//      defaults without one; an option --set gives flat on a document of blocks goes into
//      every controller's block (so the running one reads it, over its block's, as it would
//      flat options) and is named as --set gave it; a block's option --set gives on flat
//      options copies them into every block first (any order of settings, the same options);
//      a mix in the document fails;
//  (d) a controller's workspace lives in the State, and a copied State carries its own copy
//      (WorkspacePtr clones): a test controller whose workspace counts its compute() calls.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ftnav/controller.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/error.hpp"
#include "ftnav/model.hpp"
#include "ftnav/output.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/step.hpp"

namespace ftnav {
namespace {

using nlohmann::json;

// --- test controllers ------------------------------------------------------------------

// Every agent straight at its goal at `speed` [m/s] (0 at the goal).
class Straight final : public Controller {
 public:
  explicit Straight(double speed) : speed_(speed) {}
  std::string_view name() const override { return "test-straight"; }
  bool uses_barrier() const override { return false; }
  void compute(const ControlInput& in, ControllerWorkspace*, std::span<double> v, ControlStats&) const override {
    const std::size_t dim = static_cast<std::size_t>(in.scenario.dimension);
    for (std::size_t i = 0; i < in.scenario.N(); ++i) {
      double e2 = 0.0;
      for (std::size_t k = 0; k < dim; ++k) {
        const double e = in.scenario.goal[i * dim + k] - in.state.x[i * dim + k];
        e2 += e * e;
      }
      const double e = std::sqrt(e2);
      for (std::size_t k = 0; k < dim; ++k)
        v[i * dim + k] = e > 0.0 ? speed_ * (in.scenario.goal[i * dim + k] - in.state.x[i * dim + k]) / e : 0.0;
    }
  }

 private:
  double speed_;
};

ControllerInfo straight_info() {
  return {"test-straight",
          "every agent straight at its goal (tests/controller_registry_test.cpp)",
          {OptionSpec::number("speed", "1", 0.1, 100.0, "[m/s] the speed of every agent")},
          [](const Scenario&, const OptionReader& o) { return std::make_unique<Straight>(o.number("speed", 1.0)); }};
}

// Counts its compute() calls in its workspace and moves every agent along +x at
// 0.01 * calls m/s, so that the count shows in the positions.
struct CountingWorkspace final : ControllerWorkspaceOf<CountingWorkspace> {
  int calls = 0;
};

class Counting final : public Controller {
 public:
  std::string_view name() const override { return "test-counting"; }
  bool uses_barrier() const override { return false; }
  std::unique_ptr<ControllerWorkspace> make_workspace(const Scenario&) const override {
    return std::make_unique<CountingWorkspace>();
  }
  void compute(const ControlInput& in, ControllerWorkspace* ws, std::span<double> v, ControlStats&) const override {
    auto& w = dynamic_cast<CountingWorkspace&>(*ws);
    ++w.calls;
    const std::size_t dim = static_cast<std::size_t>(in.scenario.dimension);
    for (std::size_t i = 0; i < in.scenario.N(); ++i)
      for (std::size_t k = 0; k < dim; ++k) v[i * dim + k] = k == 0 ? 0.01 * w.calls : 0.0;
  }
};

// Each test runs in a process of its own (gtest_discover_tests) or with the others: register once.
void register_test_controllers() {
  static const bool done = [] {
    register_controller(straight_info());
    register_controller({"test-counting", "counts its calls (tests/controller_registry_test.cpp)", {},
                         [](const Scenario&, const OptionReader&) { return std::make_unique<Counting>(); }});
    return true;
  }();
  (void)done;
}

// Three agents in parallel lanes (no two ever closer than 5 m), straight paths of 20, 15 and
// 7 m; no fence needed (three agents are their own neighbours).
json lanes_document(const std::string& options) {
  return json::parse(R"({"name": "lanes", "R": 30, "fence": false, "dt": 0.01, "t_end": 30,
      "controller": "test-straight", "options": )" + options + R"(,
      "agents": [{"start": [-10, -5], "goal": [10, -5]}, {"start": [-10, 0], "goal": [5, 0]},
                 {"start": [0, 5], "goal": [0, 12]}]})");
}

Scenario lanes(const std::string& options = "{}") { return scenario_from_json(lanes_document(options), "t.json"); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
    return "";
  } catch (const InputError& e) {
    return e.what();
  }
}

// --- (a) a registered controller -------------------------------------------------------

TEST(RegisterController, ATestControllerIsListed) {
  register_test_controllers();
  bool found = false;
  for (const ControllerInfo& c : controllers())
    if (c.name == "test-straight") {
      found = true;
      ASSERT_EQ(c.options.size(), 1u);
      EXPECT_EQ(c.options[0].key, "speed");
      EXPECT_EQ(c.options[0].lo, 0.1);
      EXPECT_EQ(c.options[0].hi, 100.0);
    }
  EXPECT_TRUE(found);
}

TEST(RegisterController, ATestControllerRunsToTheEndWithStraightLineArrivals) {
  register_test_controllers();
  for (const double speed : {1.0, 2.5, 7.0}) {
    SCOPED_TRACE(speed);
    const Scenario s = lanes(R"({"speed": )" + format_number(speed) + "}");
    Simulation sim(Model(s, "test-straight"));
    EXPECT_EQ(sim.controller().name(), "test-straight");
    sim.run();
    const Summary sum = sim.summary();
    ASSERT_EQ(sum.stop_reason, "all arrived");
    ASSERT_TRUE(sum.all_arrived);
    const double dt = s.params.dt, tol = s.params.goal_tolerance;
    const double length[3] = {20.0, 15.0, 7.0};
    for (std::size_t i = 0; i < 3; ++i) {
      SCOPED_TRACE(i);
      const double t = sim.state().arrival_time[i];
      // distance / speed, rounded up to whole steps of dt (arrival within goal_tolerance
      // may save the last step): within one dt
      const double expected = std::ceil(length[i] / (speed * dt) - 1e-9) * dt;
      EXPECT_LE(std::abs(t - expected), dt * (1.0 + 1e-9)) << "arrived at " << t << ", expected about " << expected;
      // exactly: the first whole step after which the distance left is within the tolerance
      EXPECT_NEAR(t, std::ceil((length[i] - tol) / (speed * dt) - 1e-9) * dt, 1e-9);
      EXPECT_NEAR(sum.per_agent[i].path_length, length[i], 1e-9);
      EXPECT_LE(sum.per_agent[i].final_error, tol);
    }
    EXPECT_NEAR(sum.makespan, sim.state().arrival_time[0], 0.0);
    EXPECT_NEAR(sum.max_speed, speed, 1e-12);
  }
}

// The scenario may name the controller: Model with no name runs the scenario's own.
TEST(RegisterController, AScenarioCanNameATestController) {
  register_test_controllers();
  const Model m(lanes());
  EXPECT_EQ(m.controller().name(), "test-straight");
  EXPECT_FALSE(m.certified());  // its default: not certified
}

TEST(RegisterController, ItsOptionsAreCheckedAgainstItsSpecs) {
  register_test_controllers();
  EXPECT_EQ(error_of([] { Model(lanes(R"({"speed": 1000})"), "test-straight"); }),
            "t.json: options.speed: must be in [0.1, 100]");
  EXPECT_EQ(error_of([] { Model(lanes(R"({"speed": 0.01})"), "test-straight"); }),
            "t.json: options.speed: must be in [0.1, 100]");
  EXPECT_EQ(error_of([] { Model(lanes(R"({"speed": "fast"})"), "test-straight"); }),
            "t.json: options.speed: expected a number");
  EXPECT_EQ(error_of([] { Model(lanes(R"({"sped": 2})"), "test-straight"); }),
            "t.json: options.sped: not an option of controller test-straight (did you mean \"speed\"?)");
  EXPECT_EQ(error_of([] { Model(lanes(R"({"xyzzy": 2})"), "test-straight"); }),
            "t.json: options.xyzzy: not an option of controller test-straight (options: \"speed\")");
  // the bounds themselves are valid
  EXPECT_EQ(error_of([] { Model(lanes(R"({"speed": 0.1})"), "test-straight"); }), "");
  EXPECT_EQ(error_of([] { Model(lanes(R"({"speed": 100})"), "test-straight"); }), "");
  // a controller that takes no option says so
  EXPECT_EQ(error_of([] { Model(lanes(R"({"speed": 1})"), "test-counting"); }),
            "t.json: options.speed: not an option of controller test-counting (it takes none)");
  // and a typo in its name is caught with the nearest name
  EXPECT_EQ(error_of([] { Model(lanes(), "test-straigth"); }),
            "t.json: controller: unknown controller \"test-straigth\" (did you mean \"test-straight\"?)");
}

TEST(RegisterController, ANameTakenTwiceIsRefused) {
  register_test_controllers();
  const std::size_t before = controllers().size();
  EXPECT_THROW(register_controller(straight_info()), std::invalid_argument);
  ControllerInfo lbf = straight_info();
  lbf.name = "lbf";  // a built-in's name
  EXPECT_THROW(register_controller(lbf), std::invalid_argument);
  EXPECT_EQ(controllers().size(), before);
}

// --- (b) the built-in controllers' specs -------------------------------------------------

// A small valid scenario with these options for controller `name`.
Scenario with_options(const std::string& name, const json& options) {
  Scenario s = scenario_from_json(json::parse(R"({"R": 12, "agents": [{"start": [-6, 0], "goal": [6, 0]},
                                                 {"start": [0, -6], "goal": [0, 6]}]})"),
                                  "t.json");
  s.controller = name;
  s.options = options;
  return s;
}

const char* const kBuiltins[] = {"apf", "cbf-qp", "gradient", "lbf", "lbf-paper", "orca"};

const ControllerInfo* find(const std::string& name) {
  for (const ControllerInfo& c : controllers())
    if (c.name == name) return &c;
  return nullptr;
}

// The library's controllers by name, then those registered since, in the order registered.
TEST(BuiltinControllers, AreListedByNameThenTheRegisteredOnes) {
  register_test_controllers();
  std::vector<std::string> names, expected(std::begin(kBuiltins), std::end(kBuiltins));
  for (const ControllerInfo& c : controllers()) names.push_back(c.name);
  expected.push_back("test-straight");
  expected.push_back("test-counting");
  EXPECT_EQ(names, expected);
  for (const ControllerInfo& c : controllers()) {
    EXPECT_FALSE(c.summary.empty()) << c.name;
    EXPECT_TRUE(static_cast<bool>(c.make)) << c.name;
  }
}

TEST(BuiltinControllers, SpecsAreWellFormed) {
  for (const char* name : kBuiltins) {
    const ControllerInfo* c = find(name);
    ASSERT_NE(c, nullptr) << name;
    std::set<std::string> keys;
    for (const OptionSpec& o : c->options) {
      SCOPED_TRACE(std::string(name) + " options." + o.key);
      EXPECT_TRUE(keys.insert(o.key).second) << "key listed twice";
      EXPECT_FALSE(o.key.empty());
      EXPECT_FALSE(o.default_text.empty()) << "no default listed";
      EXPECT_FALSE(o.doc.empty());
      switch (o.type) {
        case OptionSpec::Type::number:
          EXPECT_LE(o.lo, o.hi);
          EXPECT_TRUE(std::isfinite(o.lo) && std::isfinite(o.hi));
          break;
        case OptionSpec::Type::choice:
          ASSERT_GE(o.choices.size(), 2u);
          EXPECT_EQ(o.default_text, o.choices.front());  // the default is the first choice
          EXPECT_EQ(std::set<std::string>(o.choices.begin(), o.choices.end()).size(), o.choices.size());
          break;
        case OptionSpec::Type::boolean:
          EXPECT_TRUE(o.default_text == "true" || o.default_text == "false");
          break;
      }
    }
  }
}

// The factory takes what the spec allows: each key alone, at a value the spec calls valid, on
// the paper's parameters (d_c = 2). Also the spec's upper bound, and the defaults (no option).
TEST(BuiltinControllers, EveryKeyIsAcceptedAtAValueItsSpecAllows) {
  for (const char* name : kBuiltins) {
    const ControllerInfo* c = find(name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(error_of([&] { make_controller(name, with_options(name, json::object()), "t.json"); }), "") << name;
    for (const OptionSpec& o : c->options) {
      std::vector<json> valid;
      switch (o.type) {
        case OptionSpec::Type::number: {
          const Scenario sc = with_options(name, json::object());
          valid = {o.low(sc), o.high(sc)};
          break;
        }
        case OptionSpec::Type::choice: valid = {o.choices.front(), o.choices.back()}; break;
        case OptionSpec::Type::boolean: valid = {true, false}; break;
      }
      for (const json& value : valid) {
        SCOPED_TRACE(std::string(name) + " options." + o.key + " = " + value.dump());
        const std::string e = error_of([&] { make_controller(name, with_options(name, {{o.key, value}}), "t.json"); });
        EXPECT_EQ(e, "") << "the spec allows this value but the factory refuses it";
      }
    }
  }
}

// Values outside a spec are refused by the registry with the spec's range or choices.
TEST(BuiltinControllers, ValuesOutsideTheSpecsAreRefused) {
  for (const char* name : kBuiltins) {
    const ControllerInfo* c = find(name);
    for (const OptionSpec& o : c->options) {
      SCOPED_TRACE(std::string(name) + " options." + o.key);
      const std::string prefix = "t.json: options." + o.key + ": ";
      auto error_with = [&](const json& value) {
        return error_of([&] { make_controller(name, with_options(name, {{o.key, value}}), "t.json"); });
      };
      switch (o.type) {
        case OptionSpec::Type::number: {
          // a bound from the scenario (lbf's clearance_radius >= d_c) is named with its value
          const Scenario sc = with_options(name, json::object());
          const double lo = o.low(sc), hi = o.high(sc);
          const std::string range = "must be in [" + (o.lo_of ? o.lo_text + " = " : "") + format_number(lo) + ", " +
                                    (o.hi_of ? o.hi_text + " = " : "") + format_number(hi) + "]";
          EXPECT_EQ(error_with(lo - std::max(1.0, std::abs(lo))), prefix + range);
          EXPECT_EQ(error_with(hi * 2.0 + 1.0), prefix + range);
          EXPECT_EQ(error_with("1"), prefix + "expected a number");
          break;
        }
        case OptionSpec::Type::choice: {
          std::string list;
          for (const std::string& ch : o.choices) list += (list.empty() ? "\"" : ", \"") + ch + "\"";
          EXPECT_EQ(error_with("nonsense"), prefix + "\"nonsense\" is not one of " + list);
          EXPECT_EQ(error_with(1), prefix + "expected a string");
          break;
        }
        case OptionSpec::Type::boolean:
          EXPECT_EQ(error_with(1), prefix + "expected true or false");
          break;
      }
    }
  }
}

// --- (c) the controller's workspace travels with the State ---------------------------------

TEST(ControllerWorkspace, ACopiedStateCarriesItsOwnCopy) {
  register_test_controllers();
  const Model m(lanes(), "test-counting");
  Workspace ws(m);
  State a;
  init(m, a, ws);
  ASSERT_NE(a.controller.get(), nullptr);
  auto calls = [](const State& s) { return dynamic_cast<const CountingWorkspace&>(*s.controller.get()).calls; };
  EXPECT_EQ(calls(a), 1);  // init evaluates v_0
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(step(m, a, ws));
  EXPECT_EQ(calls(a), 4);

  State b = a;  // a copy: its own workspace, at the same count
  ASSERT_NE(b.controller.get(), a.controller.get());
  EXPECT_EQ(calls(b), 4);
  ASSERT_TRUE(step(m, b, ws));
  ASSERT_TRUE(step(m, b, ws));
  EXPECT_EQ(calls(b), 6);
  EXPECT_EQ(calls(a), 4);  // stepping the copy left the original's count alone
  ASSERT_TRUE(step(m, a, ws));
  ASSERT_TRUE(step(m, a, ws));
  EXPECT_EQ(calls(a), 6);
  // the count drives the motion: the two went through the same steps, so the same positions
  EXPECT_EQ(a.x, b.x);
  // x advanced by dt * 0.01 * (1 + 2 + ... + 5) along x after five steps (v_k = 0.01 (k + 1))
  EXPECT_NEAR(a.x[0] - m.scenario().start[0], 0.01 * 0.01 * 15.0, 1e-15);

  // assignment copies too, and a moved-from state's workspace is the one moved
  State c;
  c = a;
  ASSERT_NE(c.controller.get(), a.controller.get());
  EXPECT_EQ(calls(c), 6);
  const ControllerWorkspace* before = c.controller.get();
  State d = std::move(c);
  EXPECT_EQ(d.controller.get(), before);
}

// (c) options per controller: {"test-straight": {...}, "orca": {...}}; lanes() with --set settings
Scenario lanes_set(const std::string& options, const std::vector<std::string>& settings) {
  Overrides o;
  o.settings = settings;
  return resolve_document(lanes_document(options), "t.json", o);
}

TEST(OptionsPerController, EachControllerReadsItsOwnBlockOrItsDefaults) {
  register_test_controllers();
  const Scenario s = lanes_set(R"({"test-straight": {"speed": 2}, "orca": {"time_horizon": 3}})", {});
  std::string path;
  EXPECT_EQ(options_for(s, "test-straight", path), json::parse(R"({"speed": 2})"));
  EXPECT_EQ(path, "options.test-straight");
  EXPECT_EQ(options_for(s, "orca", path), json::parse(R"({"time_horizon": 3})"));
  EXPECT_EQ(options_for(s, "lbf", path), json::object());  // no block: every default
  EXPECT_EQ(path, "options");
  // flat: the same object for every controller
  const Scenario flat = lanes_set(R"({"speed": 2})", {});
  EXPECT_EQ(options_for(flat, "orca", path), json::parse(R"({"speed": 2})"));
  EXPECT_EQ(path, "options");
  EXPECT_EQ(error_of([] { Model(lanes_set(R"({"test-straight": {"speed": 1000}})", {}), "test-straight"); }),
            "t.json: options.test-straight.speed: must be in [0.1, 100]");
}

TEST(OptionsPerController, AFlatSetOnBlocksIsTheRunningControllers) {
  register_test_controllers();
  const std::string blocks = R"({"test-straight": {"speed": 2}, "orca": {"time_horizon": 3}})";
  const Scenario s = lanes_set(blocks, {"speed=4"});
  std::string path;
  EXPECT_EQ(options_for(s, "test-straight", path), json::parse(R"({"speed": 4})"));  // over the block's 2
  EXPECT_EQ(options_for(s, "lbf", path), json::parse(R"({"speed": 4})"));
  EXPECT_EQ(options_for(s, "orca", path), json::parse(R"({"time_horizon": 3, "speed": 4})"));
  EXPECT_EQ(path, "options.orca");
  EXPECT_TRUE(options_are_blocks(s.options));  // the document stays blocks: scenario.json reads back
  const Scenario back = scenario_from_json(json::parse(to_json(s).dump()), "scenario.json");
  EXPECT_EQ(options_for(back, "test-straight", path), json::parse(R"({"speed": 4})"));
  // it runs: agent 0's 20 m at 4 m/s in 5 s
  Simulation sim{Model(s, "test-straight")};
  sim.run();
  EXPECT_NEAR(sim.summary().max_speed, 4.0, 1e-12);
  EXPECT_NEAR(sim.state().arrival_time[0], 5.0, 0.011);
  // a problem with it names --set, under any controller
  EXPECT_EQ(error_of([&] { Model(lanes_set(blocks, {"speed=1000"}), "test-straight"); }),
            "--set: options.speed: must be in [0.1, 100]");
  EXPECT_EQ(error_of([&] { Model(lanes_set(blocks, {"speed=4"}), "orca"); }).rfind(
                "--set: options.speed: not an option of controller orca (", 0),
            0u);
  // the block form --set test-straight.speed=4 says the same as the flat one for the runner
  EXPECT_EQ(options_for(lanes_set(blocks, {"test-straight.speed=4"}), "test-straight", path),
            json::parse(R"({"speed": 4})"));
  // a block given whole by --set is a block, not a flat option
  EXPECT_EQ(options_for(lanes_set(blocks, {R"(test-straight={"speed": 3})"}), "test-straight", path),
            json::parse(R"({"speed": 3})"));
  // a block's option on flat options copies them into every block first, so the order of the
  // settings does not matter and the controller that runs reads what it would have read
  for (const auto& settings : {std::vector<std::string>{"speed=4", "orca.time_horizon=3"},
                               std::vector<std::string>{"orca.time_horizon=3", "speed=4"}}) {
    SCOPED_TRACE(settings[0]);
    const Scenario both = lanes_set("{}", settings);
    EXPECT_TRUE(options_are_blocks(both.options));
    EXPECT_EQ(options_for(both, "test-straight", path), json::parse(R"({"speed": 4})"));
    EXPECT_EQ(options_for(both, "orca", path), json::parse(R"({"time_horizon": 3, "speed": 4})"));
  }
  const Scenario flat_doc = lanes_set(R"({"speed": 2})", {"orca.time_horizon=3"});
  EXPECT_EQ(options_for(flat_doc, "test-straight", path), json::parse(R"({"speed": 2})"));
  EXPECT_EQ(options_for(flat_doc, "orca", path), json::parse(R"({"time_horizon": 3, "speed": 2})"));
  // a mix written in the document is refused as before (flat, with a block as an unknown key)
  EXPECT_EQ(error_of([] { Model(lanes_set(R"({"test-straight": {"speed": 2}, "speed": 3})", {}), "test-straight"); }),
            "t.json: options.test-straight: not an option of controller test-straight (options: \"speed\")");
}

// A controller without a workspace: the state holds none, and copies hold none.
TEST(ControllerWorkspace, NoneWhenTheControllerNeedsNone) {
  register_test_controllers();
  const Model m(lanes(), "test-straight");
  Workspace ws(m);
  State a;
  init(m, a, ws);
  EXPECT_EQ(a.controller.get(), nullptr);
  const State b = a;
  EXPECT_EQ(b.controller.get(), nullptr);
}

}  // namespace
}  // namespace ftnav
