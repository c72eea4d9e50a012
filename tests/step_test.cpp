// The step as functions of (model, state, workspace) (src/step.cpp, src/integrate.cpp,
// src/simulation.cpp), against hand-computed values:
//  - init: agents within goal_tolerance of their goal have arrived at t = 0 (v = 0), the run
//    with all of them arrived has stopped;
//  - step: the positions of the paper's Euler step x_{k+1} = x_k + dt v_k with v_k the gradient
//    law computed here from the barrier's definition; the applied velocity (dx / dt) is what
//    neighbours sense; the goal cap (an agent never passes its goal, it stops on it) and
//    arrival within a step (closest approach within the tolerance); t = k dt exactly while
//    steps are full, a sum once certification shortened one; t_end, divergence and
//    uncertifiable steps stop the run with their reasons;
//  - stop(state, "interrupted"): step() refuses, summarize() reports it;
//  - the model is constant and the workspace holds no result: Simulation equals init/step by
//    hand bit for bit; one model serves two states stepped alternately (with one workspace or
//    two) as if each ran alone; a workspace paired with another state (a copy, or a state of a
//    certified run whose steps are being rejected) re-indexes and gives the same next step;
//  - summarize: makespan is the latest arrival (not the stop time) when all arrived, NaN otherwise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ftnav/controller_registry.hpp"
#include "ftnav/error.hpp"
#include "ftnav/model.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/step.hpp"

namespace ftnav {
namespace {

using nlohmann::json;

// --- a test controller ---------------------------------------------------------------------

// "test-step-law": every agent's velocity from a function of (agent, its position, t), set by
// the test through options.law (an index into kLaws).
using Law = std::function<void(std::size_t i, const double* x, double t, double* v)>;
std::vector<Law>& laws() {
  static std::vector<Law> all;
  return all;
}

class LawController final : public Controller {
 public:
  explicit LawController(std::size_t law) : law_(law) {}
  std::string_view name() const override { return "test-step-law"; }
  bool uses_barrier() const override { return false; }
  void compute(const ControlInput& in, ControllerWorkspace*, std::span<double> v, ControlStats&) const override {
    const std::size_t dim = static_cast<std::size_t>(in.scenario.dimension);
    for (std::size_t i = 0; i < in.scenario.N(); ++i) laws().at(law_)(i, &in.state.x[i * dim], in.state.t, &v[i * dim]);
  }

 private:
  std::size_t law_;
};

// A model of `doc` run by the law f.
Model law_model(const std::string& doc, Law f) {
  static const bool registered = [] {
    register_controller({"test-step-law", "velocities set by tests/step_test.cpp",
                         {OptionSpec::number("law", "0", 0, 1e6, "index of the law")},
                         [](const Scenario&, const OptionReader& o) {
                           return std::make_unique<LawController>(static_cast<std::size_t>(o.number("law", 0)));
                         }});
    return true;
  }();
  (void)registered;
  laws().push_back(std::move(f));
  Scenario s = scenario_from_json(json::parse(doc), "t.json");
  s.options = {{"law", laws().size() - 1}};
  return Model(std::move(s), "test-step-law");
}

double norm2(const double* a, int dim) {
  double s = 0.0;
  for (int k = 0; k < dim; ++k) s += a[k] * a[k];
  return std::sqrt(s);
}

// --- init ------------------------------------------------------------------------------------

TEST(Init, AgentsWithinTheToleranceHaveArrivedAtTimeZero) {
  const Model m(scenario_from_json(json::parse(R"({"R": 20, "fence": false, "controller": "gradient",
      "goal_tolerance": 0.001, "agents": [
        {"start": [0, 0], "goal": [0.0005, 0.0005]},
        {"start": [6, 0], "goal": [6, 0.0011]},
        {"start": [-6, 0], "goal": [-6, 0]},
        {"start": [0, 6], "goal": [0, -6]}]})"),
                                  "t.json"));
  Workspace ws(m);
  State st;
  init(m, st, ws);
  EXPECT_EQ(st.t, 0.0);
  EXPECT_EQ(st.steps, 0);
  EXPECT_EQ(st.arrived, (std::vector<std::uint8_t>{1, 0, 1, 0}));  // 0.71 mm and 0 within 1 mm; 1.1 mm not
  EXPECT_EQ(st.arrived_count, 2u);
  EXPECT_EQ(st.arrival_time[0], 0.0);
  EXPECT_EQ(st.arrival_time[2], 0.0);
  EXPECT_TRUE(std::isnan(st.arrival_time[1]));
  EXPECT_TRUE(std::isnan(st.arrival_time[3]));
  // arrived agents hold still; the others have been given a velocity
  for (const std::size_t i : {0u, 2u}) EXPECT_EQ(norm2(&st.velocity[2 * i], 2), 0.0) << i;
  for (const std::size_t i : {1u, 3u}) EXPECT_GT(norm2(&st.velocity[2 * i], 2), 0.0) << i;
  EXPECT_FALSE(st.stopped());
  EXPECT_EQ(st.x, m.scenario().start);
  EXPECT_EQ(st.v, std::vector<double>(8, 0.0));  // nothing applied yet: neighbours sense 0
}

TEST(Init, ARunWithEveryAgentAtItsGoalHasStopped) {
  const Model m(scenario_from_json(json::parse(R"({"R": 20, "fence": false, "controller": "gradient",
      "agents": [{"start": [0, 0], "goal": [0, 0]}, {"start": [5, 0], "goal": [5, 0.0002]}]})"),
                                  "t.json"));
  Workspace ws(m);
  State st;
  init(m, st, ws);
  EXPECT_EQ(st.stop_reason, "all arrived");
  EXPECT_FALSE(step(m, st, ws));
  EXPECT_EQ(st.steps, 0);
  const Summary s = summarize(m, st);
  EXPECT_TRUE(s.all_arrived);
  EXPECT_EQ(s.makespan, 0.0);
}

// --- step against hand-computed Euler ---------------------------------------------------------

// The gradient law of two agents, each one's nearest the other, from the barrier's definition:
// B_i = ||e||^2 / x0, e = x_i - tau_i, x0 = ||x_i - x_j|| - d_c + 1/eps;
// g = dB/dx_i = 2 e / x0 - ||e||^2 / x0^2 (x_i - x_j) / ||x_i - x_j||; v_i = -k1 ||g||^(alpha-1) g.
void gradient_law(const Params& p, const double* xi, const double* tau, const double* xj, double* v, double* B) {
  const double e[2] = {xi[0] - tau[0], xi[1] - tau[1]};
  const double e2 = e[0] * e[0] + e[1] * e[1];
  const double d = std::hypot(xi[0] - xj[0], xi[1] - xj[1]);
  const double x0 = d - p.d_c + 1.0 / p.eps;
  double g[2];
  for (int k = 0; k < 2; ++k) g[k] = 2.0 * e[k] / x0 - e2 / (x0 * x0) * (xi[k] - xj[k]) / d;
  const double gn = std::hypot(g[0], g[1]);
  for (int k = 0; k < 2; ++k) v[k] = -p.k1 * std::pow(gn, p.alpha - 1.0) * g[k];
  *B = e2 / x0;
}

TEST(Step, GradientRunIsTheEulerStepOfTheLaw) {
  const Model m(scenario_from_json(json::parse(R"({"R": 10, "fence": false, "controller": "gradient",
      "k1": 1, "dt": 0.001, "agents": [{"start": [-3, 0.5], "goal": [3, -0.2]}, {"start": [2, -2], "goal": [-2.5, 1]}]})"),
                                  "t.json"));
  const Params& p = m.scenario().params;
  Workspace ws(m);
  State st;
  init(m, st, ws);
  std::vector<double> x = m.scenario().start;  // the hand-computed positions
  const double* tau = m.scenario().goal.data();
  double worst_x = 0.0, worst_v = 0.0;
  for (int k = 0; k < 200; ++k) {
    double v[4], B[2];
    gradient_law(p, &x[0], &tau[0], &x[2], &v[0], &B[0]);
    gradient_law(p, &x[2], &tau[2], &x[0], &v[2], &B[1]);
    // the state's velocity v_k and barrier at x_k
    const double speed = std::max(std::hypot(v[0], v[1]), std::hypot(v[2], v[3]));
    for (int c = 0; c < 4; ++c) worst_v = std::max(worst_v, std::abs(st.velocity[c] - v[c]) / speed);
    EXPECT_NEAR(st.barrier[0], B[0], 1e-12 * B[0]);
    EXPECT_NEAR(st.barrier[1], B[1], 1e-12 * B[1]);
    const std::vector<double> before = st.x;
    ASSERT_TRUE(step(m, st, ws));
    for (int c = 0; c < 4; ++c) x[c] += p.dt * v[c];
    for (int c = 0; c < 4; ++c) {
      worst_x = std::max(worst_x, std::abs(st.x[c] - x[c]));
      // the velocity applied over the step, what neighbours sense next
      ASSERT_DOUBLE_EQ(st.v[c], (st.x[c] - before[c]) / p.dt);
    }
  }
  EXPECT_LT(worst_v, 1e-11);
  EXPECT_LT(worst_x, 1e-12);
  // the run moved: 200 steps at about 1 m/s
  EXPECT_GT(std::hypot(st.x[0] - m.scenario().start[0], st.x[1] - m.scenario().start[1]), 0.1);
  EXPECT_EQ(st.steps, 200);
  EXPECT_EQ(st.t, 200 * p.dt);
}

// Constant velocity (1, 0) m/s for everyone, dt = 0.1 s, goal_tolerance 1 mm:
//  agent 0 from (0, 0) to (0.55, 0): five full steps, then a step capped at the goal;
//  agent 1 from (0, 3) to (0.299997, 3.000999999): the step from x = 0.2 to 0.3 is not capped
//    (the goal is farther than 0.1 m), ends 1.0000035 mm from the goal but passes it at
//    0.999999 mm at the fraction 0.99997 of the step: it stops there, at t = 0.2999970 s;
//  agent 2 from (0, -3) to (-5, -3): moving away, never arrives.
const char* kConstant = R"({"R": 10, "fence": false, "dt": 0.1, "t_end": 2, "goal_tolerance": 0.001,
    "agents": [{"start": [0, 0], "goal": [0.55, 0]}, {"start": [0, 3], "goal": [0.299997, 3.000999999]},
               {"start": [0, -3], "goal": [-5, -3]}]})";

TEST(Step, AnAgentStopsOnItsGoalAndNeverPassesIt) {
  const Model m = law_model(kConstant, [](std::size_t, const double*, double, double* v) {
    v[0] = 1.0;
    v[1] = 0.0;
  });
  Workspace ws(m);
  State st;
  init(m, st, ws);
  double last = 0.0;
  for (int k = 1; k <= 10; ++k) {
    ASSERT_TRUE(step(m, st, ws));
    EXPECT_LE(st.x[0], 0.55 + 1e-15) << "past the goal at step " << k;  // never beyond the goal
    EXPECT_GE(st.x[0], last);
    last = st.x[0];
    if (k <= 5) {
      EXPECT_NEAR(st.x[0], 0.1 * k, 1e-15);
      EXPECT_FALSE(st.arrived[0]);
    } else if (k == 6) {
      EXPECT_NEAR(st.x[0], 0.55, 1e-15);          // capped on the goal
      EXPECT_NEAR(st.v[0], 0.05 / 0.1, 1e-13);    // the velocity applied: what was left / dt
      EXPECT_TRUE(st.arrived[0]);
      EXPECT_NEAR(st.arrival_time[0], 0.6, 1e-15);  // at the end of the step
    } else {
      EXPECT_EQ(st.x[0], last);                   // arrived: holds its place
      EXPECT_EQ(st.v[0], 0.0);
    }
  }
  EXPECT_NEAR(st.path_length[0], 0.55, 1e-14);
}

TEST(Step, ArrivalWithinAStepAtTheClosestApproach) {
  const Model m = law_model(kConstant, [](std::size_t, const double*, double, double* v) {
    v[0] = 1.0;
    v[1] = 0.0;
  });
  Workspace ws(m);
  State st;
  init(m, st, ws);
  for (int k = 1; k <= 3; ++k) ASSERT_TRUE(step(m, st, ws));
  EXPECT_TRUE(st.arrived[1]);
  EXPECT_NEAR(st.arrival_time[1], 0.2 + 0.99997 * 0.1, 1e-12);  // within the step, not at its end
  EXPECT_NEAR(st.x[2], 0.299997, 1e-12);                        // it stopped where it came closest
  EXPECT_EQ(st.x[3], 3.0);
  EXPECT_NEAR(st.path_length[1], 0.299997, 1e-12);
  EXPECT_NEAR(st.v[2], 0.99997, 1e-10);  // the velocity applied: the shortened step / dt
  EXPECT_FALSE(st.arrived[0]);
  // agent 2 runs away from its goal, at 1 m/s
  EXPECT_FALSE(st.arrived[2]);
  EXPECT_NEAR(st.x[4], 0.3, 1e-15);
  EXPECT_EQ(st.arrived_count, 1u);
}

// t = k dt by multiplication while every step is full: at k = 6, 0.1 + ... + 0.1 is
// 0.6 but 6 * 0.1 is 0.6000000000000001, so a running sum would be caught.
TEST(Step, TimeIsStepsTimesDtWhileStepsAreFull) {
  const Model m = law_model(kConstant, [](std::size_t, const double*, double, double* v) {
    v[0] = 1.0;
    v[1] = 0.0;
  });
  Workspace ws(m);
  State st;
  init(m, st, ws);
  double sum = 0.0;
  bool sum_differs = false;
  for (int k = 1; k <= 19; ++k) {
    ASSERT_TRUE(step(m, st, ws));
    sum += 0.1;
    EXPECT_EQ(st.t, static_cast<double>(k) * 0.1) << k;
    sum_differs = sum_differs || st.t != sum;
    EXPECT_TRUE(st.full_steps_only);
    EXPECT_EQ(st.dt_min, 0.1);
  }
  EXPECT_TRUE(sum_differs);
  // t_end = 2 s: ceil(2 / 0.1) = 20 steps, then the run stops
  EXPECT_EQ(m.max_steps(), 20);
  ASSERT_TRUE(step(m, st, ws));
  EXPECT_EQ(st.stop_reason, "t_end");
  EXPECT_EQ(st.t, 2.0);
  EXPECT_FALSE(step(m, st, ws));
  EXPECT_EQ(st.steps, 20);
}

TEST(Step, StepBudgetIsTheCeilingOfTEndOverDt) {
  Params p;
  p.t_end = 1.0;
  p.dt = 0.1;
  EXPECT_EQ(step_budget(p), 10);  // 1 / 0.1 is 10 in floating point too, not 10.000000000000002
  p.t_end = 0.25;
  EXPECT_EQ(step_budget(p), 3);
  p.t_end = 60.0;
  p.dt = 1e-3;
  EXPECT_EQ(step_budget(p), 60000);
  p.t_end = 0.7;
  p.dt = 0.1;  // 0.7 / 0.1 = 6.999999999999999: 7 steps
  EXPECT_EQ(step_budget(p), 7);
}

// Two agents head-on at 1 m/s each, certified: the steps are halved when they would bring the
// pair closer than d_c, until no step keeps them apart; t is then the sum of the steps taken.
TEST(Step, CertificationHalvesStepsThenStopsTheRun) {
  const Model m = law_model(R"({"R": 10, "fence": false, "dt": 0.1, "t_end": 10, "certified": true,
      "agents": [{"start": [-3, 0], "goal": [3, 0]}, {"start": [3.05, 0], "goal": [-3, 0]}]})",
                            [](std::size_t i, const double*, double, double* v) {
                              v[0] = i == 0 ? 1.0 : -1.0;
                              v[1] = 0.0;
                            });
  ASSERT_TRUE(m.certified());
  Workspace ws(m);
  State st;
  init(m, st, ws);
  double sum = 0.0;
  while (step(m, st, ws)) sum = st.t;
  EXPECT_EQ(st.stop_reason, "uncertifiable step");
  EXPECT_NE(st.stop_detail.find("agents 0 and 1"), std::string::npos) << st.stop_detail;
  EXPECT_GT(st.counters.rejected_steps, 30);  // halved down to dt / 2^30
  EXPECT_FALSE(st.full_steps_only);
  EXPECT_LT(st.dt_min, 0.1);
  // never closer than d_c, and only just short of it
  EXPECT_GE(st.min_distance, 2.0 * (1.0 - 1e-12));
  EXPECT_LT(st.x[2] - st.x[0] - 2.0, 1e-6);
  // the pair met d_c at t = (6.05 - 2) / 2 = 2.025 s; t is the sum of the (shortened) steps
  EXPECT_NEAR(sum, 2.025, 1e-6);
  EXPECT_NE(sum, static_cast<double>(st.steps) * 0.1);
  const Summary s = summarize(m, st);
  EXPECT_EQ(s.stop_reason, "uncertifiable step");
  EXPECT_EQ(s.uncertifiable_reason, st.stop_detail);
  EXPECT_EQ(s.counters.rejected_steps, st.counters.rejected_steps);
}

TEST(Step, ANonFiniteVelocityStopsTheRunAsDiverged) {
  const Model m = law_model(kConstant, [](std::size_t i, const double*, double t, double* v) {
    v[0] = (i == 2 && t > 0.25) ? std::nan("") : 1.0;
    v[1] = 0.0;
  });
  Workspace ws(m);
  State st;
  init(m, st, ws);
  int steps = 0;
  while (step(m, st, ws)) ++steps;
  EXPECT_EQ(steps, 3);  // v is NaN at t = 0.3, the state after the third step
  EXPECT_EQ(st.stop_reason, "diverged");
  EXPECT_EQ(st.stop_detail, "non-finite velocity of agent 2 at t = 0.3 s");
  const Summary s = summarize(m, st);
  EXPECT_TRUE(s.diverged);
  EXPECT_EQ(s.divergence_reason, st.stop_detail);
}

// Agent 2 is sent away from its goal at 10^4 m/s (1000 m a step): the goal cap shortens each
// step to the distance left, direction kept, so the distance doubles: x = 5, 15, 35, 75, then
// 155 > 10 R = 100, and that fifth step is refused.
TEST(Step, AStepBeyondTenTimesRStopsTheRunAsDiverged) {
  const Model m = law_model(kConstant, [](std::size_t i, const double*, double, double* v) {
    v[0] = i == 2 ? 1e4 : 1.0;
    v[1] = 0.0;
  });
  Workspace ws(m);
  State st;
  init(m, st, ws);
  const double expected[] = {5.0, 15.0, 35.0, 75.0};
  for (const double x : expected) {
    ASSERT_TRUE(step(m, st, ws));
    EXPECT_NEAR(st.x[4], x, 1e-12);
    EXPECT_NEAR(st.v[4], (x + 5.0) / 2.0 / 0.1, 1e-9);  // applied: the capped step (5, 10, 20, 40 m) / dt
  }
  EXPECT_EQ(st.counters.left_workspace, 1);  // beyond R = 10 from x = 15 on, counted once
  const std::vector<double> before = st.x;
  EXPECT_FALSE(step(m, st, ws));
  EXPECT_EQ(st.stop_reason, "diverged");
  EXPECT_EQ(st.stop_detail, "farther than 10 R from the centre: agent 2 at t = 0.5 s");
  EXPECT_EQ(st.x, before);  // the state is left as it was
  EXPECT_EQ(st.steps, 4);
  EXPECT_EQ(summarize(m, st).max_speed, 1e4);  // counted before the cap
}

// Leaving the workspace is counted once per agent.
TEST(Step, LeavingTheWorkspaceIsCountedOncePerAgent) {
  const Model m = law_model(R"({"R": 10, "fence": false, "dt": 0.5, "t_end": 20,
      "agents": [{"start": [8, 0], "goal": [-5, 0]}, {"start": [0, 8], "goal": [0, 5]}]})",
                            [](std::size_t, const double*, double, double* v) {
                              v[0] = 1.0;
                              v[1] = 0.0;
                            });
  Workspace ws(m);
  State st;
  init(m, st, ws);
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(step(m, st, ws));
  // agent 0 beyond R = 10 after step 5 (x = 10.5); agent 1 after step 13 would be: not yet
  // (hypot(5, 8) = 9.43 after 10 steps)
  EXPECT_EQ(st.counters.left_workspace, 1);
  EXPECT_EQ(st.left, (std::vector<std::uint8_t>{1, 0}));
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(step(m, st, ws));
  EXPECT_EQ(st.counters.left_workspace, 2);
}

// --- stop ------------------------------------------------------------------------------------

TEST(Stop, AnInterruptedRunTakesNoMoreSteps) {
  const Model m(resolve_scenario("circle-4"), "lbf");
  Workspace ws(m);
  State st;
  init(m, st, ws);
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(step(m, st, ws));
  stop(st, "interrupted");
  const State at_stop = st;
  EXPECT_FALSE(step(m, st, ws));
  EXPECT_EQ(st.steps, 10);
  EXPECT_EQ(st.x, at_stop.x);
  EXPECT_EQ(st.t, at_stop.t);
  const Summary s = summarize(m, st);
  EXPECT_EQ(s.stop_reason, "interrupted");
  EXPECT_TRUE(s.interrupted);
  EXPECT_FALSE(s.diverged);
  EXPECT_FALSE(s.all_arrived);
  EXPECT_EQ(s.steps, 10);
  EXPECT_EQ(summarize(m, State(at_stop)).stop_reason, "interrupted");
}

// --- the model is constant, the workspace holds no result -------------------------------

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  // memcmp of an empty vector's null data() is undefined even for 0 bytes (UBSan)
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// Everything of a state that a result is made of, compared bit for bit.
void expect_same_state(const State& a, const State& b) {
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.t, b.t);
  EXPECT_TRUE(same_bits(a.x, b.x)) << "positions differ";
  EXPECT_TRUE(same_bits(a.v, b.v)) << "applied velocities differ";
  EXPECT_TRUE(same_bits(a.velocity, b.velocity)) << "next velocities differ";
  EXPECT_TRUE(same_bits(a.barrier, b.barrier));
  EXPECT_EQ(a.arrived, b.arrived);
  EXPECT_EQ(a.counters, b.counters);
  EXPECT_EQ(a.control, b.control);
  EXPECT_EQ(a.min_distance, b.min_distance);
  EXPECT_EQ(a.stop_reason, b.stop_reason);
}

// circle-8 under lbf (certified, with a controller workspace): all arrive after 3334 steps,
// giving up the finite-time rate on the way (rate_relaxed > 0).
Model circle8() { return Model(resolve_scenario("circle-8"), "lbf"); }

TEST(Simulation, IsInitAndStepByHandBitForBit) {
  Simulation sim(circle8());
  const Model m = circle8();
  Workspace ws(m);
  State st;
  init(m, st, ws);
  for (int k = 0; k < 500; ++k) {
    ASSERT_TRUE(sim.step());
    ASSERT_TRUE(step(m, st, ws));
  }
  EXPECT_TRUE(same_bits(sim.state().x, st.x));
  expect_same_state(sim.state(), st);
  // and to the end of the run (the crossing at the centre included)
  while (sim.step()) ASSERT_TRUE(step(m, st, ws));
  EXPECT_FALSE(step(m, st, ws));
  EXPECT_EQ(st.stop_reason, "all arrived");
  expect_same_state(sim.state(), st);
  EXPECT_GT(st.control.rate_relaxed, 0);  // the run was not a trivial one: lbf had to give way
  EXPECT_EQ(to_json(sim.summary()).dump(), to_json(summarize(m, st)).dump());
}

// One model, two states: a is 300 steps ahead of b; stepped alternately (with a workspace each,
// or with one for both) each ends as it would alone.
TEST(Model, ServesTwoStatesSteppedAlternately) {
  const Model m = circle8();
  // each alone: a to 1300 steps, b to 1000
  State alone_a, alone_b;
  {
    Workspace w(m);
    init(m, alone_a, w);
    for (int k = 0; k < 1300; ++k) ASSERT_TRUE(step(m, alone_a, w));
    init(m, alone_b, w);
    for (int k = 0; k < 1000; ++k) ASSERT_TRUE(step(m, alone_b, w));
  }
  for (const bool shared : {false, true}) {
    SCOPED_TRACE(shared ? "one workspace for both" : "a workspace each");
    Workspace wa(m), wb(m);
    Workspace& for_b = shared ? wa : wb;
    State a, b;
    init(m, a, wa);
    for (int k = 0; k < 300; ++k) ASSERT_TRUE(step(m, a, wa));
    init(m, b, for_b);
    for (int k = 0; k < 1000; ++k) {
      ASSERT_TRUE(step(m, a, wa));
      ASSERT_TRUE(step(m, b, for_b));
    }
    expect_same_state(a, alone_a);
    expect_same_state(b, alone_b);
  }
}

// A workspace that last served state a, given a copy of a (another object, so the grid must be
// rebuilt for it), gives the copy the same step as a fresh workspace would; and a, stepped
// after the copy, too.
TEST(Workspace, PairedWithAnotherStateReindexes) {
  const Model m = circle8();
  Workspace ws(m);
  State a;
  init(m, a, ws);
  for (int k = 0; k < 1500; ++k) ASSERT_TRUE(step(m, a, ws));  // mid-run
  State reference = a;
  {
    Workspace fresh(m);
    ASSERT_TRUE(step(m, reference, fresh));
    ASSERT_TRUE(step(m, reference, fresh));
  }
  State copy = a;
  ASSERT_TRUE(step(m, copy, ws));  // ws indexes a: it must index the copy
  ASSERT_TRUE(step(m, a, ws));     // and now a again
  ASSERT_TRUE(step(m, copy, ws));
  ASSERT_TRUE(step(m, a, ws));
  expect_same_state(copy, reference);
  expect_same_state(a, reference);
}

// The same with certification at work: the head-on pair of CertificationHalvesSteps, two
// states 3 steps apart sharing one workspace. A step certified against the grid of the other
// state would accept or reject the wrong steps.
TEST(Workspace, SharedByTwoStatesOfACertifiedRunReindexes) {
  const Model m = law_model(R"({"R": 10, "fence": false, "dt": 0.1, "t_end": 10, "certified": true,
      "agents": [{"start": [-3, 0], "goal": [3, 0]}, {"start": [3.05, 0], "goal": [-3, 0]}]})",
                            [](std::size_t i, const double*, double, double* v) {
                              v[0] = i == 0 ? 1.0 : -1.0;
                              v[1] = 0.0;
                            });
  auto alone = [&](int steps) {
    Workspace w(m);
    State st;
    init(m, st, w);
    for (int k = 0; k < steps && step(m, st, w); ++k) {
    }
    return st;
  };
  const State a_alone = alone(1000), b_alone = alone(1000);  // each to its end
  Workspace ws(m);
  State a, b;
  init(m, a, ws);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(step(m, a, ws));
  init(m, b, ws);
  for (int k = 0; k < 1000; ++k) {
    const bool more_a = step(m, a, ws), more_b = step(m, b, ws);
    if (!more_a && !more_b) break;
  }
  ASSERT_EQ(a_alone.stop_reason, "uncertifiable step");
  ASSERT_GT(a_alone.counters.rejected_steps, 0);
  expect_same_state(a, a_alone);
  expect_same_state(b, b_alone);
  EXPECT_EQ(a.stop_detail, a_alone.stop_detail);
}

// --- summarize -------------------------------------------------------------------------------

// The makespan is the latest arrival time, not the time the run stopped: agent 1 arrives within
// the last step (at 0.299997 s, as in ArrivalWithinAStepAtTheClosestApproach), the run stops at
// t = 0.3 s.
TEST(Summarize, MakespanIsTheLatestArrivalNotTheStopTime) {
  const Model m = law_model(R"({"R": 10, "fence": false, "dt": 0.1, "t_end": 2, "goal_tolerance": 0.001,
      "agents": [{"start": [0, 0], "goal": [0.15, 0]}, {"start": [0, 3], "goal": [0.299997, 3.000999999]}]})",
                            [](std::size_t, const double*, double, double* v) {
                              v[0] = 1.0;
                              v[1] = 0.0;
                            });
  Workspace ws(m);
  State st;
  init(m, st, ws);
  while (step(m, st, ws)) {
  }
  ASSERT_EQ(st.stop_reason, "all arrived");
  const Summary s = summarize(m, st);
  EXPECT_EQ(s.steps, 3);
  EXPECT_EQ(s.t_final, 3 * 0.1);
  EXPECT_NEAR(s.per_agent[0].arrival_time, 0.2, 1e-15);  // capped on its goal in the second step
  EXPECT_NEAR(s.makespan, 0.299997, 1e-12);
  EXPECT_LT(s.makespan, s.t_final);
}

TEST(Summarize, MakespanIsTheLatestArrivalWhenAllArrived) {
  const Model m(resolve_scenario("circle-4"), "lbf");
  Workspace ws(m);
  State st;
  init(m, st, ws);
  while (step(m, st, ws)) {
  }
  ASSERT_EQ(st.stop_reason, "all arrived");
  const Summary s = summarize(m, st);
  ASSERT_TRUE(s.all_arrived);
  double latest = 0.0;
  for (double t : st.arrival_time) latest = std::max(latest, t);
  EXPECT_EQ(s.makespan, latest);
  EXPECT_GT(s.makespan, 0.0);
  EXPECT_EQ(s.t_final, st.t);
  EXPECT_EQ(s.steps, st.steps);
  EXPECT_EQ(s.arrived, 4u);
  EXPECT_EQ(s.agents, 4u);
  EXPECT_EQ(s.static_agents, m.scenario().M());
  EXPECT_EQ(s.controller, "lbf");
  EXPECT_EQ(s.scenario, "circle-4");
  EXPECT_TRUE(s.certified);
  ASSERT_EQ(s.per_agent.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(s.per_agent[i].arrival_time, st.arrival_time[i]);
    EXPECT_EQ(s.per_agent[i].path_length, st.path_length[i]);
    EXPECT_NEAR(s.per_agent[i].final_error,
                std::hypot(st.x[2 * i] - m.scenario().goal[2 * i], st.x[2 * i + 1] - m.scenario().goal[2 * i + 1]),
                1e-15);
    EXPECT_LE(s.per_agent[i].final_error, m.scenario().params.goal_tolerance);
    // each agent went at least the straight line from its start to its goal (98 m), less the tolerance
    EXPECT_GE(s.per_agent[i].path_length, 98.0 - 1e-3);
  }
}

TEST(Summarize, MakespanIsNaNUnlessAllArrived) {
  Overrides o;
  o.t_end = 1.0;
  const Model m(resolve_scenario("circle-4", o), "lbf");
  Workspace ws(m);
  State st;
  init(m, st, ws);
  while (step(m, st, ws)) {
  }
  EXPECT_EQ(st.stop_reason, "t_end");
  const Summary s = summarize(m, st);
  EXPECT_FALSE(s.all_arrived);
  EXPECT_TRUE(std::isnan(s.makespan));
  EXPECT_EQ(s.steps, 1000);
  EXPECT_EQ(s.t_final, 1.0);
  EXPECT_EQ(s.stop_reason, "t_end");
  // while it runs: "running"
  State fresh;
  init(m, fresh, ws);
  EXPECT_EQ(summarize(m, fresh).stop_reason, "running");
  EXPECT_TRUE(std::isnan(summarize(m, fresh).makespan));
  EXPECT_EQ(summarize(m, fresh).dt_min, m.scenario().params.dt);  // no step yet: dt
}

}  // namespace
}  // namespace ftnav
