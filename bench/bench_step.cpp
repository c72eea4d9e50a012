// One Simulation::step() per iteration, after warm-up steps outside the timing. Items
// processed = agent-steps, so benchmark reports agent-steps per second ("items_per_second").
// Arguments: N, threads (0: all cores). The context records ftnav's version and flags.
//   ftnav_bench --benchmark_filter='lbf/random/100000' --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "ftnav/model.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"

namespace {

void step(benchmark::State& bs, const std::string& controller, const std::string& family, int dim) {
  const long n = bs.range(0);
  const int threads = static_cast<int>(bs.range(1));
  ftnav::Overrides o;
  o.settings = {"dimension=" + std::to_string(dim)};
  o.t_end = 1e6;  // never stops on time during a benchmark
  const ftnav::Scenario scenario = ftnav::resolve_scenario(family + "-" + std::to_string(n), o);
  ftnav::Simulation sim(scenario, controller);
  sim.set_threads(threads);
  for (int k = 0; k < 3; ++k) sim.step();  // warm-up: first touch, thread start-up
  for (auto _ : bs) {
    if (!sim.step()) {
      bs.SkipWithError(("stopped: " + sim.summary().stop_reason).c_str());
      break;
    }
  }
  bs.SetItemsProcessed(bs.iterations() * n);
  bs.counters["threads"] = sim.threads();
  bs.counters["seed"] = static_cast<double>(scenario.seed);
  bs.counters["state_bytes_per_agent"] = static_cast<double>(sim.memory_bytes()) / static_cast<double>(n);
}

void register_all() {
  for (const char* c : {"lbf-paper", "gradient", "lbf", "orca", "cbf-qp", "apf"})
    for (const char* family : {"circle", "random"}) {
      auto* b = benchmark::RegisterBenchmark((std::string(c) + "/" + family).c_str(),
                                             [c = std::string(c), f = std::string(family)](benchmark::State& s) {
                                               step(s, c, f, 2);
                                             });
      for (long n : {1000L, 10000L, 100000L, 1000000L})
        for (long t : {1L, 2L}) b->Args({n, t});
      b->Unit(benchmark::kMillisecond)->UseRealTime();
      auto* b3 = benchmark::RegisterBenchmark((std::string(c) + "/" + family + "/3d").c_str(),
                                              [c = std::string(c), f = std::string(family)](benchmark::State& s) {
                                                step(s, c, f, 3);
                                              });
      b3->Args({100000, 1})->Args({100000, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
    }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::AddCustomContext("ftnav_version", FTNAV_VERSION);
  benchmark::AddCustomContext("ftnav_flags", FTNAV_BUILD_FLAGS);
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
