// ftnav in your own loop (docs/cpp-api.md): a scenario built in code, stepped by hand, a goal
// changed, an agent added and one removed, the run recorded as `ftnav run` records it, and the
// recorded scenario (every change an event) run again to the same bits.
//
//   step_loop [OUT_DIR]        (default: step_loop-run in the current directory)
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "ftnav/ftnav.hpp"

int main(int argc, char** argv) try {
  const std::filesystem::path out = argc > 1 ? argv[1] : "step_loop-run";

  // six agents on a circle of radius 10 m, each to the opposite point, lbf at 2 m/s
  ftnav::Scenario s;
  s.name = "step-loop";
  s.R = 20.0;
  s.params.dt = 0.01;
  s.params.t_end = 60.0;
  s.controller = "lbf";
  const int n = 6;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n;
    s.start.insert(s.start.end(), {10.0 * std::cos(a), 10.0 * std::sin(a)});
    s.goal.insert(s.goal.end(), {-10.0 * std::cos(a), -10.0 * std::sin(a)});
  }
  s.max_speed.assign(n, 2.0);
  s.static_position = ftnav::fence_positions(2, s.R, s.params.r, s.params.d_c, -1);
  s.static_radius.assign(s.static_position.size() / 2, s.params.r);
  s.static_label.assign(s.static_radius.size(), "fence");

  ftnav::Simulation sim(s);
  ftnav::RunWriter writer(sim, out, 10);
  bool added = false, changed = false, removed = false;
  while (sim.step()) {
    const double t = sim.state().t;
    if (!added && t >= 2.0) {
      added = true;
      const std::uint64_t id = sim.add_agent({{0.0, 0.0}, {0.0, 15.0}, 0.8, 1.5, {}});
      std::printf("t = %5.2f s: agent %llu added\n", t, static_cast<unsigned long long>(id));
    }
    if (!changed && t >= 4.0) {
      changed = true;
      const double goal[] = {12.0, 4.0};
      sim.set_goal(0, goal);
      std::printf("t = %5.2f s: agent 0 sent to (12, 4)\n", t);
    }
    if (!removed && t >= 6.0) {
      removed = true;
      sim.remove_agent(3);
      std::printf("t = %5.2f s: agent 3 removed\n", t);
    }
  }
  writer.close();
  const ftnav::Summary summary = sim.summary();
  std::printf("%zu/%zu arrived, makespan %.2f s, %zu agents in all, %lld safety violations -> %s/\n", summary.arrived,
              summary.agents, summary.makespan, summary.per_agent.size(),
              static_cast<long long>(summary.counters.safety_violations), out.string().c_str());

  // the recorded scenario runs again to the same final state
  ftnav::Simulation again(ftnav::resolve_scenario((out / "scenario.json").string()));
  again.run();
  const bool same = again.state().x == sim.state().x && again.state().id == sim.state().id;
  std::printf("replayed from scenario.json: %s\n", same ? "the same final state" : "a DIFFERENT final state");
  const ftnav::VerifyReport report = ftnav::verify_run(out);
  std::printf("ftnav verify: %s\n", report.passed() ? "PASS" : "FAIL");
  return same && report.passed() && summary.all_arrived && summary.counters.safety_violations == 0 ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 2;
}
