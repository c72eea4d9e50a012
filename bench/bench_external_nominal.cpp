// One step of lbf with the caller's nominal (option nominal "external"), the loop of a user's
// own controller under lbf's safety rows: a new nominal, then a step. Items processed =
// agent-steps. Arguments: N (random-N, max_speed 2 m/s), evaluation: 0 the velocity alone
// from the new nominal (State::nominal_stale, what Simulation::set_nominal does), 1 the whole
// state evaluated anew (State::stale: what a new nominal cost before). One thread.
//   ftnav_bench_external_nominal --benchmark_filter='external_nominal/20000'
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "ftnav/ftnav.hpp"

namespace {

void external_nominal(benchmark::State& bs) {
  const auto n = static_cast<std::size_t>(bs.range(0));
  const bool full = bs.range(1) != 0;
  ftnav::Overrides o;
  o.settings = {"options.nominal=external", "max_speed=2"};
  const ftnav::Model model(ftnav::resolve_scenario("random-" + std::to_string(n), o), "lbf");
  ftnav::State st;
  ftnav::Workspace ws(model);
  ws.set_threads(1);
  ftnav::init(model, st, ws);
  std::vector<double> nominal(st.x.size());
  for (auto _ : bs) {
    // the user's law: 1 m/s straight to the target
    for (std::size_t i = 0; i < n; ++i) {
      const double ex = st.target[2 * i] - st.x[2 * i], ey = st.target[2 * i + 1] - st.x[2 * i + 1];
      const double e = std::hypot(ex, ey);
      nominal[2 * i] = e > 0 ? ex / e : 0.0;
      nominal[2 * i + 1] = e > 0 ? ey / e : 0.0;
    }
    st.nominal = nominal;
    (full ? st.stale : st.nominal_stale) = true;
    ftnav::step(model, st, ws);
  }
  bs.SetItemsProcessed(static_cast<std::int64_t>(bs.iterations() * n));
}

}  // namespace

BENCHMARK(external_nominal)->Name("external_nominal")->ArgNames({"N", "full"})
    ->Args({20000, 0})->Args({20000, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
