// The adaptive thread count (src/thread_tuner.hpp) against a machine simulated by a cost
// model: seconds per agent-step as a function of the thread count, changed over time. It must
// settle on the fastest count, lose little to it while probing (the target: the default
// within 10 % of the best fixed count), and follow a change of load within its longest span.
#include "thread_tuner.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <map>

namespace ftnav {
namespace {

struct Outcome {
  double wall = 0.0;               // [s] simulated wall time of the run
  std::map<int, double> time_on;   // [s] per thread count
  int chosen_at_end = 0;
};

// `steps` steps of `agents` agents; cost(threads, t) is the seconds per agent-step at wall time t
Outcome simulate(int most, long steps, double agents, const std::function<double(int, double)>& cost) {
  ThreadTuner tuner(most);
  Outcome o;
  for (long k = 0; k < steps; ++k) {
    const int t = tuner.threads();
    const double seconds = cost(t, o.wall) * agents;
    o.wall += seconds;
    o.time_on[t] += seconds;
    tuner.record(seconds, agents);
  }
  o.chosen_at_end = tuner.chosen();
  return o;
}

// the wall time of the same work on one fixed count
double fixed(int threads, long steps, double agents, const std::function<double(int, double)>& cost) {
  double wall = 0.0;
  for (long k = 0; k < steps; ++k) wall += cost(threads, wall) * agents;
  return wall;
}

TEST(ThreadTuner, QuietMachineKeepsAllCores) {
  // two threads 1.8 times one: 2000 agents, 400 ns per agent-step on one
  const auto cost = [](int t, double) { return t == 2 ? 400e-9 / 1.8 : 400e-9; };
  const Outcome o = simulate(2, 200000, 2000, cost);
  EXPECT_EQ(o.chosen_at_end, 2);
  EXPECT_LT(o.wall, 1.02 * fixed(2, 200000, 2000, cost));  // probes of one thread: < 2 %
}

TEST(ThreadTuner, BusyMachineTakesOneThreadAtOnce) {
  // another process on one core: two threads 7 times slower than one (measured, random-2000)
  const auto cost = [](int t, double) { return t == 2 ? 7 * 450e-9 : 450e-9; };
  const Outcome o = simulate(2, 100000, 2000, cost);
  EXPECT_EQ(o.chosen_at_end, 1);
  EXPECT_LT(o.time_on.at(2), 0.01 * o.wall);  // the first span, then probes of one window
  EXPECT_LT(o.wall, 1.10 * fixed(1, 100000, 2000, cost));  // the target
}

TEST(ThreadTuner, FollowsAChangeOfLoad) {
  // busy for the first 30 s of wall time, quiet after: back on two threads within one span
  const auto cost = [](int t, double wall) {
    const bool busy = wall < 30.0;
    return t == 2 ? (busy ? 7 * 450e-9 : 450e-9 / 1.8) : 450e-9;
  };
  ThreadTuner tuner(2);
  double wall = 0.0, back_at = -1.0;
  bool was_one = false;
  while (wall < 60.0) {
    const double seconds = cost(tuner.threads(), wall) * 2000;
    wall += seconds;
    tuner.record(seconds, 2000);
    if (wall < 30.0 && wall > 1.0) {
      EXPECT_EQ(tuner.chosen(), 1) << wall;
    }
    was_one = was_one || tuner.chosen() == 1;
    if (wall > 30.0 && back_at < 0 && tuner.chosen() == 2) back_at = wall;
  }
  EXPECT_TRUE(was_one);
  ASSERT_GT(back_at, 30.0);
  EXPECT_LT(back_at, 30.0 + ThreadTuner::kMaxSpan + 1.0);
}

TEST(ThreadTuner, ClimbsTheLadderToTheBestCount) {
  // eight cores, four busy: 4 threads best; the ladder 1, 2, 4, 8
  const auto cost = [](int t, double) {
    switch (t) {
      case 1: return 1000e-9;
      case 2: return 520e-9;
      case 4: return 280e-9;
      default: return 900e-9;
    }
  };
  const Outcome o = simulate(8, 100000, 5000, cost);
  EXPECT_EQ(o.chosen_at_end, 4);
  EXPECT_LT(o.wall, 1.10 * fixed(4, 100000, 5000, cost));
}

TEST(ThreadTuner, LongStepsAreMeasuredOverTwoStepsAndProbedRarely) {
  // 1e6 agents, 0.7 s per step on two threads: a window is two steps, probes at most one in 50
  const auto cost = [](int t, double) { return t == 2 ? 700e-9 : 1300e-9; };
  const Outcome o = simulate(2, 2000, 1e6, cost);
  EXPECT_EQ(o.chosen_at_end, 2);
  EXPECT_LT(o.wall, 1.05 * fixed(2, 2000, 1e6, cost));
}

TEST(ThreadTuner, OneCoreIsOneThread) {
  ThreadTuner tuner(1);
  for (int k = 0; k < 1000; ++k) {
    EXPECT_EQ(tuner.threads(), 1);
    tuner.record(0.01, 100);
  }
}

}  // namespace
}  // namespace ftnav
