// SafetyFilter::filter() per iteration on a fixed configuration. Items processed =
// agent-filters, so benchmark reports agent-filters per second ("items_per_second").
// Arguments: N, threads (0: all cores), dimension. Positions: a jittered lattice of spacing
// 2.4 m (d_c = 2: every agent has neighbours within the clearance radius 2 d_c, none below
// d_c), desired velocities uniform in [-1, 1] m/s per axis, dt = 0.05 s; seed 1.
//   ftnav_bench_safety_filter --benchmark_filter='safety_filter/10000/1/2'
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "ftnav/safety_filter.hpp"

namespace {

void filter(benchmark::State& bs) {
  const auto n = static_cast<std::size_t>(bs.range(0));
  const int threads = static_cast<int>(bs.range(1)), dim = static_cast<int>(bs.range(2));
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), u(-1.0, 1.0);
  const auto side = static_cast<std::size_t>(std::ceil(std::pow(static_cast<double>(n), 1.0 / dim)));
  std::vector<double> x, v;
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t rest = i;
    for (int k = 0; k < dim; ++k, rest /= side) x.push_back(2.4 * static_cast<double>(rest % side) + jitter(rng));
    for (int k = 0; k < dim; ++k) v.push_back(u(rng));
  }
  ftnav::SafetyFilter f({.dimension = dim, .threads = threads});
  std::vector<double> out(v.size());
  std::vector<std::uint8_t> flags(n);
  f.filter(x, v, 0.05, {}, out, flags);  // warm-up: first touch, thread start-up
  for (auto _ : bs) {
    f.filter(x, v, 0.05, {}, out, flags);
    benchmark::DoNotOptimize(out.data());
  }
  bs.SetItemsProcessed(static_cast<std::int64_t>(bs.iterations() * n));
  std::size_t changed = 0, stopped = 0;
  for (std::size_t k = 0; k < v.size(); ++k) changed += out[k] != v[k];
  for (const std::uint8_t fl : flags) stopped += fl == ftnav::kStopped;
  bs.counters["changed_coordinates"] = static_cast<double>(changed);
  bs.counters["stopped"] = static_cast<double>(stopped);
}

}  // namespace

BENCHMARK(filter)->Name("safety_filter")->ArgNames({"N", "threads", "dim"})
    ->Args({10000, 1, 2})->Args({10000, 1, 3})->Args({100000, 1, 2})->Args({10000, 2, 2})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
