// No heap allocation inside a step once the run is warm (issue 5): every operator new of this
// test binary (the library is linked in statically) is counted while steps are taken after a
// few warm-up steps, for 1 and 2 threads.
#include <gtest/gtest.h>

#include <execinfo.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "ftnav/builtin.hpp"
#include "ftnav/controller.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};

// FTNAV_ALLOC_TRACE=1 prints the call stack of every counted allocation (to find one)
void trace() {
  static const bool on = std::getenv("FTNAV_ALLOC_TRACE") != nullptr;
  if (!on) return;
  void* frames[32];
  backtrace_symbols_fd(frames, backtrace(frames, 32), 2);
}

void* counted_alloc(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) {
    allocations.fetch_add(1, std::memory_order_relaxed);
    trace();
  }
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace ftnav {
namespace {

// (controller, threads): allocations in 20 steps of circle-400 after 5 warm-up steps (a run
// that stops, e.g. on divergence, allocates its message: the scenario is one that runs on)
class NoAllocation : public ::testing::TestWithParam<std::tuple<std::string, int>> {};

TEST_P(NoAllocation, InStepsAfterWarmUp) {
  const auto& [controller, threads] = GetParam();
  nlohmann::json doc = *builtin_document("circle-400");
  doc["t_end"] = 1.0;
  const Scenario scenario = scenario_from_json(doc, "test");
  Simulation sim(scenario, controller);
  sim.set_threads(threads);
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(sim.step());
  allocations = 0;
  counting = true;
  int taken = 0;
  for (int k = 0; k < 20; ++k) taken += sim.step() ? 1 : 0;
  counting = false;
  EXPECT_EQ(taken, 20);
  EXPECT_EQ(allocations.load(), 0) << controller << ", " << threads << " threads";
}

// the counter works: a vector that grows allocates
TEST(NoAllocation, CounterSeesAnAllocation) {
  allocations = 0;
  counting = true;
  std::vector<double>* v = new std::vector<double>(100);
  counting = false;
  delete v;
  EXPECT_GE(allocations.load(), 2);
}

// the run loop and every controller keep all their scratch (cbf-qp: a SmallQp per thread)
INSTANTIATE_TEST_SUITE_P(Controllers, NoAllocation,
                         ::testing::Combine(::testing::Values("lbf-paper", "gradient", "lbf", "orca", "cbf-qp", "apf"),
                                            ::testing::Values(1, 2)),
                         [](const auto& info) {
                           std::string n = std::get<0>(info.param) + "_" + std::to_string(std::get<1>(info.param));
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

}  // namespace
}  // namespace ftnav
