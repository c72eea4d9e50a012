// The lbf controller (src/controllers/lbf.cpp) from outside:
//  (a) on random states, the velocities it writes meet its constraint rows, checked by central
//      finite differences along those velocities (not with the controller's own gradients):
//      the clearance row against the nearest agent, d/dt ||x_i - x_j|| >= -kappa (d - d_c),
//      always; dB_i/dt <= 0 where the state's counters show no barrier relaxation; and the
//      paper's rate dB_i/dt <= -k1 ||g||^(alpha+1) where they show no rate relaxation;
//  (b)-(m) whole runs through the library: the built-in scenarios arrive with no pair ever
//      closer than d_c, certification against an uncertified large step, rk45, a speed limit,
//      sensed (previous-step) neighbour velocities, the exactly symmetric head-on swap,
//      determinism, and the escapes and rules of the limited lbf (issue 15).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <map>
#include <random>

#include "ftnav/controller_registry.hpp"
#include "ftnav/barrier.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/controller.hpp"
#include "neighbors.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {
namespace {

// A scenario from a built-in name or JSON text, with --set style settings applied.
Scenario load(const std::string& name_or_json, const std::vector<std::string>& settings = {}) {
  std::string source = "test";
  nlohmann::json doc = name_or_json.front() == '{' ? parse_json(name_or_json, source)
                                                    : load_document(name_or_json, source);
  for (const std::string& s : settings) apply_setting(doc, s);
  return scenario_from_json(doc, source);
}

// --- (a) constraint rows on random states ------------------------------------------------

struct RandomState {
  Scenario s;  // goals of arrived agents moved onto their positions
  State state;
};

// N agents in one or two clusters (one possibly against the fence), more than d_c apart, about
// a third of them placed just beyond d_c of another; random sensed velocities; some arrived.
RandomState random_state(const Scenario& base, std::mt19937_64& rng) {
  const int dim = base.dimension;
  const std::size_t n = base.N(), m = base.M();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  RandomState out{base, {}};
  std::vector<double>& x = out.state.x;
  auto unit = [&] {
    std::vector<double> d(dim);
    double nd = 0;
    for (auto& c : d) {
      c = g(rng);
      nd += c * c;
    }
    for (auto& c : d) c /= std::sqrt(nd);
    return d;
  };
  const double d_c = base.params.d_c;
  std::vector<double> centre(dim);
  const double cluster = 3.0 + 10.0 * u(rng);
  const bool at_fence = u(rng) < 0.3;
  {
    const auto dir = unit();
    const double r = at_fence ? base.R - cluster : (base.R - cluster) * u(rng);
    for (int k = 0; k < dim; ++k) centre[k] = r * dir[k];
  }
  auto clear = [&](const double* p) {
    double r2 = 0;
    for (int k = 0; k < dim; ++k) r2 += p[k] * p[k];
    if (std::sqrt(r2) >= base.R - 0.5) return false;
    for (std::size_t j = 0; j * dim < x.size(); ++j) {
      double d2 = 0;
      for (int k = 0; k < dim; ++k) d2 += (p[k] - x[j * dim + k]) * (p[k] - x[j * dim + k]);
      if (d2 <= d_c * d_c * (1 + 1e-4)) return false;
    }
    for (std::size_t j = 0; j < m; ++j) {
      double d2 = 0;
      for (int k = 0; k < dim; ++k) d2 += (p[k] - base.static_position[j * dim + k]) * (p[k] - base.static_position[j * dim + k]);
      if (d2 <= d_c * d_c * (1 + 1e-4)) return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> p(dim);
    for (int tries = 0;; ++tries) {
      if (i > 0 && u(rng) < 0.35) {
        // just beyond d_c of an agent placed before
        const std::size_t j = static_cast<std::size_t>(u(rng) * i);
        const auto dir = unit();
        const double r = d_c * (1.0 + 1e-3 + 0.2 * u(rng) * u(rng));
        for (int k = 0; k < dim; ++k) p[k] = x[j * dim + k] + r * dir[k];
      } else {
        const auto dir = unit();
        const double r = (cluster + tries * 0.05) * std::pow(u(rng), 1.0 / dim);
        for (int k = 0; k < dim; ++k) p[k] = centre[k] + r * dir[k];
      }
      if (clear(p.data())) break;
    }
    x.insert(x.end(), p.begin(), p.end());
  }
  out.state.v.resize(n * dim);
  for (double& c : out.state.v) c = 5.0 * g(rng);
  out.state.arrived.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (u(rng) < 0.1) {
      out.state.arrived[i] = 1;
      for (int k = 0; k < dim; ++k) {
        out.s.goal[i * dim + k] = x[i * dim + k];
        out.state.v[i * dim + k] = 0.0;
      }
    }
  out.state.target = out.s.goal;
  out.state.leg.assign(n, 0);
  return out;
}

struct RowTally {
  int states = 0, clearance_checked = 0, safety_states = 0, rate_states = 0;
  double worst_clearance = -1e300, worst_safety = -1e300, worst_rate = -1e300;  // scaled excess
};

// One random state: the controller's velocities against its rows, by finite differences.
// `sensed`: neighbour velocities as the controller sees them with neighbor_velocity=previous
// (state.v); otherwise the velocities it computes at the same instant.
template <int D>
void check_rows(const RandomState& rs, const nlohmann::json& options, bool sensed, RowTally& tally) {
  Scenario s = rs.s;
  s.options = options;
  const std::size_t n = s.N();
  const Params& p = s.params;
  Neighborhood nb;
  for (std::size_t i = 0; i < n; ++i) {
    const Nearest q = nearest_brute_force(D, rs.state.x, s.static_position, i);
    nb.nearest.push_back(q.index);
    nb.distance.push_back(q.distance);
  }
  UniformGrid grid;
  grid.build(D, rs.state.x, s.static_position);
  const std::unique_ptr<Controller> c = make_controller("lbf", s);
  std::vector<double> v(n * D, std::nan(""));
  ControlStats stats;
  c->compute({s, rs.state, nb, grid}, c->make_workspace(s).get(), v, stats);
  const double kappa = options.value("kappa", 5.0);
  ++tally.states;
  const bool safety_kept = stats.barrier_relaxed == 0, rate_kept = stats.rate_relaxed == 0;
  tally.safety_states += safety_kept;
  tally.rate_states += rate_kept;
  for (std::size_t i = 0; i < n; ++i) {
    SCOPED_TRACE(testing::Message() << "agent " << i << " nearest " << nb.nearest[i]);
    const Vec<D> v_i = row<D>(v.data(), i);
    ASSERT_TRUE(v_i.allFinite());
    if (rs.state.arrived[i]) {
      EXPECT_EQ(v_i.norm(), 0.0) << "an arrived agent moves";
      continue;
    }
    const std::size_t j = nb.nearest[i];
    const Vec<D> x_i = row<D>(rs.state.x.data(), i), tau = row<D>(s.goal.data(), i);
    const Vec<D> x_j = row<D>(agent_position(s, rs.state, j), 0);
    Vec<D> v_j = Vec<D>::Zero();
    if (j < n && !rs.state.arrived[j]) v_j = row<D>((sensed ? rs.state.v : v).data(), j);
    // central differences along the motion, over a time step that moves the pair by 1e-5 d
    const double d = (x_i - x_j).norm(), rel = (v_i - v_j).norm() + v_i.norm() + 1e-300;
    const double h = 1e-5 * d / rel;
    auto dist = [&](double t) { return ((x_i + t * v_i) - (x_j + t * v_j)).norm(); };
    auto barrier = [&](double t) { return barrier_value<D>(x_i + t * v_i, tau, x_j + t * v_j, p.d_c, p.eps); };
    const double ddist = (dist(h) - dist(-h)) / (2 * h);
    const double dB = (barrier(h) - barrier(-h)) / (2 * h);
    // clearance: d/dt d >= -kappa (d - d_c), with 1e-6 relative slack
    const double floor = -kappa * (d - p.d_c);
    const double cl_slack = 1e-6 * (std::abs(floor) + v_i.norm() + v_j.norm());
    const double cl_excess = (floor - ddist) / cl_slack;
    // a state with infeasible_events has agents at lbf's level 3, where the exact row against
    // the nearest could not be met and its velocity is ignored (docs/controllers.md, lbf)
    if (stats.infeasible_events > 0) continue;
    tally.worst_clearance = std::max(tally.worst_clearance, cl_excess);
    ++tally.clearance_checked;
    EXPECT_LE(cl_excess, 1.0) << "clearance row: d/dt d = " << ddist << " < -kappa (d - d_c) = " << floor
                              << " (d = " << d << ", infeasible_events " << stats.infeasible_events << ")";
    const BarrierTerms<D> b = barrier_terms<D>(x_i, tau, x_j, p.d_c, p.eps);
    const double b_slack = 1e-6 * (b.g.norm() * v_i.norm() + b.h.norm() * v_j.norm()) + 1e-12 * b.B;
    if (safety_kept) {
      const double excess = dB / b_slack;
      tally.worst_safety = std::max(tally.worst_safety, excess);
      EXPECT_LE(excess, 1.0) << "safety row: dB/dt = " << dB;
    }
    if (rate_kept) {
      const double rate = p.k1 * std::pow(b.g.norm(), p.alpha + 1.0);
      const double excess = (dB + rate) / (b_slack + 1e-6 * rate);
      tally.worst_rate = std::max(tally.worst_rate, excess);
      EXPECT_LE(excess, 1.0) << "rate row: dB/dt = " << dB << " > -k1 ||g||^(alpha+1) = " << -rate;
    }
  }
}

void check_random_states(const std::string& scenario, int dim, const nlohmann::json& options, bool sensed,
                         int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  RowTally tally;
  for (int rep = 0; rep < count; ++rep) {
    // N from 2 to 20: few agents leave states with no relaxation at all, so the B rows get checked
    const std::size_t n = 2 + static_cast<std::size_t>(rep) % 19;
    static std::map<std::pair<std::string, std::size_t>, Scenario> cache;  // generating is not free
    auto key = std::make_pair(scenario, n);
    if (!cache.count(key)) cache.emplace(key, load(scenario, {"generator.count=" + std::to_string(n)}));
    const Scenario& base = cache.at(key);
    const RandomState rs = random_state(base, rng);
    SCOPED_TRACE(testing::Message() << "state " << rep << ", N = " << n);
    if (dim == 2) check_rows<2>(rs, options, sensed, tally);
    else check_rows<3>(rs, options, sensed, tally);
    if (testing::Test::HasFailure()) break;  // one state's messages are enough
  }
  std::cout << "  " << tally.states << " states, " << tally.clearance_checked << " agents: worst clearance "
            << tally.worst_clearance << ", safety checked in " << tally.safety_states << " states (worst "
            << tally.worst_safety << "), rate in " << tally.rate_states << " (worst " << tally.worst_rate
            << ") [excess / slack; <= 1 passes]\n";
  // not vacuous: the B rows were checked in many states
  EXPECT_GE(tally.safety_states, count / 4);
  EXPECT_GE(tally.rate_states, 1);
}

const char* kDisk2D = R"({"name": "disk", "R": 40, "generator": {"type": "random", "count": 20}})";
const char* kBall3D = R"({"name": "ball", "dimension": 3, "R": 25, "generator": {"type": "random", "count": 20}})";

TEST(LbfRows, RandomStates2D) { check_random_states(kDisk2D, 2, nlohmann::json::object(), false, 60, 1); }

TEST(LbfRows, RandomStates3D) { check_random_states(kBall3D, 3, nlohmann::json::object(), false, 30, 2); }

TEST(LbfRows, RandomStatesBarrierNominal) {
  check_random_states(kDisk2D, 2, {{"nominal", "barrier"}}, false, 40, 3);
}

TEST(LbfRows, RandomStatesOtherKappa) { check_random_states(kDisk2D, 2, {{"kappa", 0.5}}, false, 40, 4); }

// Regression: with neighbor_velocity=previous, lbf once solved only the first agent of a
// mutual nearest pair (the second kept v = 0, dB_1/dt = +8e3 in state 0).
TEST(LbfRows, RandomStatesSensedNeighbourVelocity) {
  check_random_states(kDisk2D, 2, {{"neighbor_velocity", "previous"}}, true, 80, 5);
}

// The same bug, minimal: two agents that are each other's nearest, far from everything.
TEST(LbfRows, PreviousModeSolvesBothAgentsOfAPair) {
  const Scenario s0 = load(R"({"name": "pair", "R": 30, "options": {"neighbor_velocity": "previous"},
    "agents": [{"start": [-3, 0], "goal": [10, 5]}, {"start": [3, 0], "goal": [-10, -5]}]})");
  State st;
  st.x = s0.start;
  st.v.assign(4, 0.0);
  st.arrived.assign(2, 0);
  st.target = s0.goal;
  st.leg.assign(2, 0);
  Neighborhood nb;
  for (std::size_t i = 0; i < 2; ++i) {
    const Nearest q = nearest_brute_force(2, st.x, s0.static_position, i);
    nb.nearest.push_back(q.index);
    nb.distance.push_back(q.distance);
  }
  ASSERT_EQ(nb.nearest[0], 1u);
  ASSERT_EQ(nb.nearest[1], 0u);
  UniformGrid grid;
  grid.build(2, st.x, s0.static_position);
  std::vector<double> v(4, 0.0);
  ControlStats stats;
  {
    const auto c = make_controller("lbf", s0);
    c->compute({s0, st, nb, grid}, c->make_workspace(s0).get(), v, stats);
  }
  EXPECT_GT(std::hypot(v[0], v[1]), 0.0);
  EXPECT_GT(std::hypot(v[2], v[3]), 0.0) << "agent 1 of the pair was not solved";
}

// --- (b)-(h) runs -----------------------------------------------------------------------------

Summary run(const Scenario& s, const std::string& controller = "lbf") {
  Simulation sim(s, controller);
  sim.run();
  return sim.summary();
}

void expect_safe_arrival(const Summary& r) {
  EXPECT_TRUE(r.all_arrived) << r.arrived << "/" << r.agents << " arrived, stop: " << r.stop_reason
                             << " at t = " << r.t_final;
  EXPECT_EQ(r.stop_reason, "all arrived");
  EXPECT_EQ(r.counters.safety_violations, 0);
  EXPECT_EQ(r.counters.collisions, 0);
  EXPECT_GE(r.min_distance, r.d_c);
  EXPECT_TRUE(r.certified);
  EXPECT_FALSE(r.diverged) << r.divergence_reason;
}

void report(const Summary& r) {
  std::cout << "  " << r.scenario << ": " << r.arrived << "/" << r.agents << " arrived, t " << r.t_final
            << " s, steps " << r.steps << ", min distance " << r.min_distance << ", max speed "
            << r.max_speed << ", rejected " << r.counters.rejected_steps << ", dt_min " << r.dt_min
            << ", deadlocks " << r.control.deadlocks_detected << "/" << r.control.deadlocks_resolved
            << ", rate/barrier relaxed " << r.control.rate_relaxed << "/" << r.control.barrier_relaxed
            << ", infeasible " << r.control.infeasible_events << ", wall " << r.wall_seconds << " s\n";
}

class LbfBuiltin : public testing::TestWithParam<std::pair<const char*, std::vector<std::string>>> {};

TEST_P(LbfBuiltin, ArrivesWithoutComingCloserThanDc) {
  const Summary r = run(load(GetParam().first, GetParam().second));
  report(r);
  expect_safe_arrival(r);
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, LbfBuiltin,
    testing::Values(std::pair<const char*, std::vector<std::string>>{"circle-8", {}},
                    std::pair<const char*, std::vector<std::string>>{"circle-32", {}},
                    std::pair<const char*, std::vector<std::string>>{"paper-example-1", {}},
                    std::pair<const char*, std::vector<std::string>>{"paper-example-2", {}},
                    std::pair<const char*, std::vector<std::string>>{"random-20-1", {}},
                    std::pair<const char*, std::vector<std::string>>{"random-20-2", {}},
                    std::pair<const char*, std::vector<std::string>>{"random-20-3", {}},
                    std::pair<const char*, std::vector<std::string>>{"random-20-4", {}},
                    std::pair<const char*, std::vector<std::string>>{"random-20-5", {}},
                    std::pair<const char*, std::vector<std::string>>{"random-200-1", {"R=98"}},
                    std::pair<const char*, std::vector<std::string>>{"random-20-1", {"dimension=3"}}),
    [](const auto& info) {
      std::string name = std::string(info.param.first) + (info.param.second.empty() ? "" : "_set");
      for (char& c : name)
        if (c == '-') c = '_';
      return name + "_" + std::to_string(info.index);
    });

// (c) a large step: uncertified Euler lets pairs jump below d_c; certified steps never do
TEST(LbfRun, CertifiedLargeStepsNeverGoBelowDc) {
  const std::vector<std::string> big = {"R=98", "dt=0.05", "t_end=60"};
  std::vector<std::string> off = big, on = big;
  off.push_back("certified=false");
  on.push_back("certified=true");
  const Summary loose = run(load("random-200-1", off)), strict = run(load("random-200-1", on));
  report(loose);
  report(strict);
  EXPECT_FALSE(loose.certified);
  EXPECT_TRUE(strict.certified);
  EXPECT_GE(strict.min_distance, strict.d_c);
  EXPECT_EQ(strict.counters.safety_violations, 0);
  EXPECT_EQ(strict.counters.collisions, 0);
  EXPECT_GT(strict.counters.rejected_steps, 0) << "the certification had nothing to reject: a weak test";
  EXPECT_LT(strict.dt_min, 0.05);
  EXPECT_EQ(loose.counters.rejected_steps, 0);
  // the comparison is not vacuous: without certification the same step does go below d_c
  EXPECT_LT(loose.min_distance, loose.d_c);
}

// (d) the Dormand-Prince reference integrator
TEST(LbfRun, Rk45Arrives) {
  const Summary r = run(load("paper-example-1", {"integrator=rk45", "t_end=10"}));
  report(r);
  EXPECT_EQ(r.integrator, "rk45");
  expect_safe_arrival(r);
}

// Regression: with rk45 and dt = 0.01, 3 of 4 agents once stalled ~3e-3 m from their goals:
// the Dormand-Prince stages straddled the goal. Where the Euler step reaches the goal, the
// step is now Euler's (src/simulation.cpp propose).
TEST(LbfRun, Rk45LargeStepArrives) {
  const Summary r = run(load("paper-example-1", {"integrator=rk45", "dt=0.01"}));
  report(r);
  expect_safe_arrival(r);
}

// (e) the speed limit holds for every commanded speed
TEST(LbfRun, SpeedLimitHolds) {
  const Summary r = run(load("random-20-1", {"v_max=20"}));
  report(r);
  EXPECT_LE(r.max_speed, 20.0 * (1.0 + 1e-9));
  EXPECT_GT(r.control.speed_limited, 0) << "the limit never bound: a weak test";
  EXPECT_EQ(r.counters.safety_violations, 0);
  EXPECT_EQ(r.counters.collisions, 0);
  EXPECT_TRUE(r.all_arrived) << r.stop_reason;
  // max_speed (the other controllers' name) is the same limit
  const Summary m = run(load("random-20-1", {"max_speed=20"}));
  EXPECT_EQ(m.max_speed, r.max_speed);
  EXPECT_EQ(m.makespan, r.makespan);
  EXPECT_EQ(m.control.speed_limited, r.control.speed_limited);
}

// Two agents 100 m apart, each 60 m from its goal, limited to 2 m/s: nothing near, so each
// step's level 0 asks for the finite-time rate, which needs more speed than the limit allows:
// the level gives way to level 1 (the saturated nominal, within the limit), and every agent-step
// counts as rate_relaxed (once it was not counted); the limit itself then changes nothing
// (speed_limited 0: the nominal is saturated at it). The two are a mutual nearest pair, solved
// together: the pair counts two agent-steps.
TEST(LbfRun, RateGivenUpForTheSpeedLimitIsCounted) {
  const Scenario s = load(R"({"R": 200, "dt": 0.01, "t_end": 5, "max_speed": 2, "fence": false,
    "agents": [{"start": [-50, 0], "goal": [-50, 60]}, {"start": [50, 0], "goal": [50, -60]}]})");
  const Summary r = run(s);
  ASSERT_EQ(r.steps, 500);
  EXPECT_EQ(r.control.rate_relaxed, 2 * (r.steps + 1));  // every evaluation, the first included
  EXPECT_EQ(r.control.speed_limited, 0);
  EXPECT_EQ(r.control.barrier_relaxed, 0);
  EXPECT_NEAR(r.max_speed, 2.0, 1e-9);
}

// (f) the neighbour velocity sensed one step late
TEST(LbfRun, PreviousNeighbourVelocityRuns) {
  const Summary r = run(load("random-20-2", {"neighbor_velocity=previous"}));
  report(r);
  EXPECT_FALSE(r.diverged) << r.divergence_reason;
  EXPECT_EQ(r.counters.safety_violations, 0);
  EXPECT_EQ(r.counters.collisions, 0);
  EXPECT_TRUE(r.all_arrived) << r.stop_reason;
}

// (g) the exactly symmetric head-on swap: two agents on a line, each going to the other's start
TEST(LbfRun, SymmetricHeadOnSwap) {
  const Summary r = run(load(R"({
    "name": "head-on", "R": 20, "dt": 0.001, "t_end": 30,
    "agents": [{"start": [-8, 0], "goal": [8, 0]}, {"start": [8, 0], "goal": [-8, 0]}]
  })"));
  report(r);
  EXPECT_EQ(r.counters.collisions, 0);
  EXPECT_EQ(r.counters.safety_violations, 0);
  EXPECT_GE(r.min_distance, r.d_c);
  EXPECT_TRUE(r.all_arrived) << "the symmetric swap did not arrive: " << r.stop_reason << ", deadlocks "
                             << r.control.deadlocks_detected << " detected, " << r.control.deadlocks_resolved
                             << " resolved";
}

// (i) issue 15: escapes under a speed limit. A notch: the goal lies behind two static agents
// 3.5 m apart (the agent needs 2 d_c = 4 m to pass between them); pressed into it, the tangent
// round the nearest runs into the other and the projection stopped the agent dead, detour after
// detour. The detour now takes the free tangent, round the other one. A pocket of four static
// agents whose one way out leads away from the goal: the detour lasts until the agent is
// closer to its goal than where it began (a window's push once left it where the barrier rows
// led it back in). Both were stuck for good before (6.97 m from the goal after 40 and 60 s).
TEST(LbfRun, LimitedAgentLeavesANotchAndAPocketOfStaticAgents) {
  const char* notch = R"({"R": 30, "dt": 0.01, "t_end": 40, "max_speed": 2, "fence": false,
    "static_agents": [{"position": [0, 1.75]}, {"position": [0, -1.75]}],
    "agents": [{"start": [-10, 0], "goal": [6, 0]}]})";
  const char* pocket = R"({"R": 30, "dt": 0.01, "t_end": 60, "max_speed": 2, "fence": false,
    "static_agents": [{"position": [0, 1.75]}, {"position": [0, -1.75]}, {"position": [-2.9, 3.4]},
                      {"position": [-2.9, -3.4]}],
    "agents": [{"start": [-4, 0], "goal": [6, 0.2]}]})";
  for (const char* doc : {notch, pocket}) {
    const Summary r = run(load(doc));
    report(r);
    EXPECT_TRUE(r.all_arrived) << r.stop_reason;
    EXPECT_GE(r.control.deadlocks_detected, 1);  // it was stuck once: the detour freed it
    EXPECT_EQ(r.counters.safety_violations, 0);
    EXPECT_GE(r.min_distance, r.d_c);
  }
}

// (i2) issue 15: a re-detection beside arrived agents, no closer to the goal than the last one,
// goes round the other way. The four arrived agents round agent 296 of dense-400-5 at 1 m/s (as
// static agents, positions of t = 225 s to 1 cm): it came in from the north, the gaps towards its
// goal (south) are narrower than 2 d_c. The first detour (left) runs its 40 windows out and the
// agent is counted free; detected again where it was, it turns right and is home at 84.9 s.
// Without the turn it shuttled for the rest of the run in dense-400 and here arrives at 175.9 s
// (with the positions to 0.1 mm, never in 300 s).
TEST(LbfRun, LimitedRedetectionInAPocketTurnsTheOtherWay) {
  const Summary r = run(load(R"({"R": 98, "dt": 0.01, "t_end": 100, "max_speed": 1, "fence": false,
    "static_agents": [{"position": [11.67, -52.3]}, {"position": [9.0, -50.03]}, {"position": [14.56, -51.28]},
                      {"position": [12.2, -47.09]}],
    "agents": [{"start": [11.66, -49.65], "goal": [19.66, -78.38]}]})"));
  report(r);
  EXPECT_TRUE(r.all_arrived) << r.stop_reason;
  EXPECT_GE(r.control.deadlocks_detected, 2);  // detected, freed, detected again, turned
  EXPECT_EQ(r.counters.safety_violations, 0);
  EXPECT_GE(r.min_distance, r.d_c);
}

// (j) issue 15: a detour under a limit pushes round a neighbour within the clearance radius
// only. Pushed round its nearest agent 15-18 m away, one agent of random-20-51 at 5 m/s was
// carried 15 s from its goal and did not arrive in 60 s.
TEST(LbfRun, LimitedDetourPushesOnlyRoundNearNeighbours) {
  const Summary r = run(load("random-20-51", {"max_speed=5"}));
  report(r);
  EXPECT_TRUE(r.all_arrived) << r.stop_reason << ", " << r.arrived << " of 20 arrived";
  EXPECT_EQ(r.counters.safety_violations, 0);
  EXPECT_LE(r.max_speed, 5.0 * (1.0 + 1e-9));
}

// (k) issue 15: under a limit, B's rows do not delay an agent whose nearest is beyond the
// clearance radius (they may not cost it progress towards its goal). Head-on, 14 m apart, at 5 m/s: holding B let both crawl at 0.3 m/s for a
// deadlock window (two detections), then the detour let them go; now both start at the limit
// and the relaxation is counted.
TEST(LbfRun, LimitedFarPairKeepsItsSpeed) {
  const Scenario s = load(R"({"R": 60, "dt": 0.002, "t_end": 30, "max_speed": 5, "fence": false,
    "agents": [{"start": [-7, 0.3], "goal": [20, 0.3]}, {"start": [7, -0.3], "goal": [-50, -0.3]}]})");
  const Simulation sim(s, "lbf");
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(std::hypot(sim.state().velocity[2 * i], sim.state().velocity[2 * i + 1]), 5.0, 1e-9) << "agent " << i;
  const Summary r = run(s);
  report(r);
  EXPECT_TRUE(r.all_arrived) << r.stop_reason;
  EXPECT_EQ(r.control.deadlocks_detected, 0);
  EXPECT_GT(r.control.barrier_relaxed, 0);
  EXPECT_GE(r.min_distance, r.d_c);
  EXPECT_EQ(r.counters.safety_violations, 0);
}

// (l) issue 15: an agent that makes no progress while its nearest agent moves on is yielding,
// not deadlocked. In random-20-52 at 5 m/s agent 9 backs away while agent 7 passes 3-4 m from it
// at full speed: counted as two deadlocks before (with the rest of lbf as now), none now.
TEST(LbfRun, YieldingIsNoDeadlock) {
  const Summary r = run(load("random-20-52", {"max_speed=5"}));
  report(r);
  EXPECT_TRUE(r.all_arrived) << r.stop_reason;
  EXPECT_EQ(r.control.deadlocks_detected, 0);
  EXPECT_EQ(r.counters.safety_violations, 0);
}

// (m) issue 15: a pocket of three agents 2.3-2.4 m from the agent's start, whose gaps are too narrow to pass, left
// by dense-400-4 at 2 m/s (the arrived agents round the one that never arrived, as static
// agents). With only agents within 0.1 d_c of their floors pressing, it bounced between the
// left tangents of whichever was nearest in a 22 s cycle, 20.4 m from its goal after 120 s.
TEST(LbfRun, LimitedAgentLeavesAPocketOfThree) {
  const Summary r = run(load(R"({"R": 40, "dt": 0.005, "t_end": 120, "max_speed": 2, "fence": false,
    "static_agents": [{"position": [1.83, -1.37]}, {"position": [-1.89, 1.38]}, {"position": [-1.13, -2.1]},
      {"position": [1.1, 4.38]}, {"position": [-3.19, -4.0]}, {"position": [5.81, -4.95]},
      {"position": [4.36, 9.35]}, {"position": [-3.3, 10.2]}],
    "agents": [{"start": [0, 0], "goal": [3.8, -20.19]}]})"));
  report(r);
  EXPECT_TRUE(r.all_arrived) << r.stop_reason << ", " << r.per_agent[0].final_error << " m from its goal";
  EXPECT_EQ(r.counters.safety_violations, 0);
  EXPECT_GE(r.min_distance, r.d_c);
}

// (n) issue 15: the sidestep. Eight agents on a ring bound for its antipodes at 5 m/s ran
// into the centre together, jammed 2.6 m from it (0.03 m/s) and waited a deadlock window for
// their detours; turning left of the way to the goal as each nearest closes in, they go round
// the centre without stopping.
TEST(LbfRun, SidestepTurnsARingIntoARoundabout) {
  const Summary with = run(load("circle-8", {"max_speed=5", "dt=0.005"}));  // sidestep 35 m, the default
  const Summary without = run(load("circle-8", {"max_speed=5", "dt=0.005", "sidestep=0"}));
  report(with);
  report(without);
  ASSERT_TRUE(with.all_arrived && without.all_arrived) << with.stop_reason << ", " << without.stop_reason;
  EXPECT_EQ(with.control.deadlocks_detected, 0);
  EXPECT_EQ(without.control.deadlocks_detected, 8);
  EXPECT_LT(with.makespan, without.makespan - 3.0);
  EXPECT_EQ(with.counters.safety_violations, 0);
  EXPECT_GE(with.min_distance, with.d_c);
}

// (o) issue 15: the sidestep turns only on a collision course. Two agents head-on in one lane
// at 5 m/s pass without a deadlock window; two in lanes 10 m apart, which pass anyway, go
// straight (before the collision course was asked for they turned and went 83.3 m for 80).
// Beside a wall 3 m from the lane, within the clearance radius, nothing turns: the second
// agent's left is the wall (doorway-40 at 2 m/s lost 3 of 40 agents to such turns).
TEST(LbfRun, SidestepTurnsOnlyOnACollisionCourse) {
  auto pair = [](double lane, const char* sidestep, const char* obstacles = "[]") {
    const std::string doc = R"({"R": 60, "dt": 0.005, "t_end": 60, "max_speed": 5, "fence": false, "obstacles": )" +
                            std::string(obstacles) + R"(, "agents": [
      {"start": [-40, 0], "goal": [40, 0]}, {"start": [40, )" + std::to_string(lane) + R"(], "goal": [-40, )" +
                            std::to_string(lane) + "]}]}";
    return run(load(doc, {std::string("sidestep=") + sidestep}));
  };
  const char* wall = R"([{"segment": [[-50, -3], [50, -3]]}])";
  const Summary walled = pair(0.0, "35", wall), walled_without = pair(0.0, "0", wall);
  ASSERT_TRUE(walled.all_arrived && walled_without.all_arrived) << walled.stop_reason << ", " << walled_without.stop_reason;
  EXPECT_EQ(walled.makespan, walled_without.makespan);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_EQ(walled.per_agent[i].path_length, walled_without.per_agent[i].path_length);
  const Summary head_on = pair(0.0, "35"), head_on_without = pair(0.0, "0");
  report(head_on);
  report(head_on_without);
  ASSERT_TRUE(head_on.all_arrived && head_on_without.all_arrived);
  EXPECT_EQ(head_on.control.deadlocks_detected, 0);
  EXPECT_GT(head_on_without.control.deadlocks_detected, 0);
  EXPECT_LT(head_on.makespan, head_on_without.makespan - 1.0);
  EXPECT_GE(head_on.min_distance, head_on.d_c);
  const Summary lanes = pair(10.0, "35"), lanes_without = pair(10.0, "0");
  ASSERT_TRUE(lanes.all_arrived && lanes_without.all_arrived);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(lanes.per_agent[i].path_length, lanes_without.per_agent[i].path_length) << "agent " << i;
    EXPECT_LT(lanes.per_agent[i].path_length, 80.001) << "agent " << i;
  }
}

// A converging front: agents on an arc of radius 100 m, 3 m apart, bound for their antipodes
// close on their neighbours at most at 0.15 m/s (less as B's rows spread them), so the pair's
// reach H c / v_max (at most 1.05 m) is short of their gap (1 m, as the two show: they go
// exactly as without a sidestep). Three are a front (the middle one has a second neighbour
// closing on a collision course): the reach is 4 H and the middle one turns left of the way to
// the centre from the first steps, as a ring must (circle-256 at 5 m/s: 139 s without the
// front, 82.9 s with it).
TEST(LbfRun, SidestepTurnsAConvergingFront) {
  // the agents' positions after 2 s, by id
  auto arc = [](int count, const char* sidestep) {
    nlohmann::json agents = nlohmann::json::array();
    for (int k = 0; k < count; ++k) {
      const double a = 0.03 * (k - 0.5 * (count - 1));  // 3 m apart on the arc
      agents.push_back({{"start", {100 * std::cos(a), 100 * std::sin(a)}}, {"goal", {-100 * std::cos(a), -100 * std::sin(a)}}});
    }
    const nlohmann::json doc = {{"R", 150}, {"dt", 0.005}, {"t_end", 2}, {"max_speed", 5}, {"fence", false}, {"agents", agents}};
    Simulation sim(load(doc.dump(), {std::string("sidestep=") + sidestep}), "lbf");
    while (sim.step()) {
    }
    std::vector<std::array<double, 2>> x(count);
    const State& st = sim.state();
    for (std::size_t i = 0; i < st.id.size(); ++i) x[st.id[i]] = {st.x[2 * i], st.x[2 * i + 1]};
    return x;
  };
  const auto pair = arc(2, "35"), pair_without = arc(2, "0");
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(pair[k][0], pair_without[k][0]) << "agent " << k;
    EXPECT_EQ(pair[k][1], pair_without[k][1]) << "agent " << k;
  }
  const auto front = arc(3, "35"), front_without = arc(3, "0");
  EXPECT_LT(front[1][0], 91.0);  // 2 s towards the centre at about 5 m/s
  EXPECT_LT(front[1][1], front_without[1][1] - 0.5);  // left of the way to the centre, (-1, 0), is -y
}

// (h) determinism: two identical runs give identical summaries (without the wall clock)
TEST(LbfRun, TwoIdenticalRunsGiveIdenticalSummaries) {
  for (const char* name : {"paper-example-2", "circle-8"}) {
    SCOPED_TRACE(name);
    const Scenario s = load(name);
    nlohmann::ordered_json a = to_json(run(s)), b = to_json(run(s));
    for (auto* j : {&a, &b}) {
      j->erase("wall_seconds");
      j->erase("agent_steps_per_second");
    }
    EXPECT_EQ(a.dump(), b.dump());
    EXPECT_GT(a["steps"].get<long>(), 0);
  }
}

}  // namespace
}  // namespace ftnav
