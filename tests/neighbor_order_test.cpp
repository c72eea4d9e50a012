// neighbor_order (src/controllers/neighbor_order.hpp) on random point sets: kinetic and static
// points on a small integer lattice (so that many nearest distances tie exactly), nearest
// agents from the all-pairs reference nearest_brute_force, random arrived flags. Checked
// against the definition: every kinetic agent that has not arrived is in exactly one task,
// a pair is a mutual nearest pair, every follower comes after the task that computes its
// nearest, and an agent is alone only when its nearest is static or has arrived.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "ftnav/controller.hpp"
#include "ftnav/events.hpp"
#include "solvers/neighbor_order.hpp"
#include "solvers/task_levels.hpp"
#include "neighbors.hpp"

namespace ftnav {
namespace {

struct World {
  int dim;
  std::size_t n;                       // kinetic agents
  std::vector<double> kinetic, fixed;  // (n x dim), (m x dim)
  std::vector<std::size_t> nearest;    // (n)
  std::vector<std::uint8_t> arrived;   // (n)
};

// n kinetic and m static points at distinct lattice sites of [0, side)^dim
World random_world(int dim, std::size_t n, std::size_t m, int side, double p_arrived, std::mt19937_64& rng) {
  World w{dim, n, {}, {}, {}, {}};
  std::uniform_int_distribution<int> site(0, side - 1);
  std::bernoulli_distribution arrive(p_arrived);
  std::set<std::vector<int>> used;
  while (used.size() < n + m) {
    std::vector<int> c(dim);
    for (int k = 0; k < dim; ++k) c[k] = site(rng);
    if (!used.insert(c).second) continue;
    auto& dst = used.size() <= n ? w.kinetic : w.fixed;
    for (int k = 0; k < dim; ++k) dst.push_back(c[k]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    w.nearest.push_back(nearest_brute_force(dim, w.kinetic, w.fixed, i).index);
    w.arrived.push_back(arrive(rng));
  }
  return w;
}

// Any functional graph on n kinetic and m static agents (not from geometry, so with longer
// cycles): each kinetic agent's nearest drawn among the others (kNoAgent if there are none),
// each arrived with probability p_arrived.
std::pair<std::vector<std::size_t>, std::vector<std::uint8_t>> random_graph(std::size_t n, std::size_t m, double p_arrived,
                                                                            std::mt19937_64& rng) {
  std::uniform_int_distribution<std::size_t> pick(0, n + m - 1);
  std::bernoulli_distribution arrive(p_arrived);
  std::vector<std::size_t> nearest(n);
  std::vector<std::uint8_t> arrived(n);
  for (std::size_t i = 0; i < n; ++i) {
    do nearest[i] = n + m > 1 ? pick(rng) : kNoAgent;
    while (nearest[i] == i);
    arrived[i] = arrive(rng);
  }
  return {nearest, arrived};
}

// Checks the tasks against the definition; returns how many tasks of each kind there were.
std::array<int, 3> check_tasks(std::size_t n, const std::vector<std::size_t>& nearest,
                               const std::vector<std::uint8_t>& arrived, const std::vector<NeighborTask>& tasks,
                               bool geometric) {
  std::array<int, 3> kinds{0, 0, 0};
  std::vector<int> task_of(n, -1);  // index of the task that computes agent i
  auto claim = [&](std::size_t i, int t) {
    ASSERT_LT(i, n) << "task " << t << " computes a static agent";
    EXPECT_FALSE(arrived[i]) << "task " << t << " computes arrived agent " << i;
    EXPECT_EQ(task_of[i], -1) << "agent " << i << " in tasks " << task_of[i] << " and " << t;
    task_of[i] = t;
  };
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    const NeighborTask& k = tasks[t];
    const int ti = static_cast<int>(t);
    if (k.i() >= n) {
      ADD_FAILURE() << "task " << t << " computes static agent " << k.i();
      continue;
    }
    EXPECT_EQ(k.j(), nearest[k.i()]) << "task " << t << ": j is not i's nearest";
    ++kinds[k.kind];
    switch (k.kind) {
      case NeighborTask::kPair:
        claim(k.i(), ti);
        if (k.j() >= n) {
          ADD_FAILURE() << "pair with a static agent";
          break;
        }
        claim(k.j(), ti);
        EXPECT_LT(k.i(), k.j());
        EXPECT_EQ(nearest[k.j()], k.i()) << "pair " << k.i() << ", " << k.j() << " is not mutual";
        break;
      case NeighborTask::kFollower:
        claim(k.i(), ti);
        if (k.j() >= n) {
          ADD_FAILURE() << "follower of a static agent";
          break;
        }
        EXPECT_FALSE(arrived[k.j()]) << "follower of an arrived agent";
        EXPECT_GE(task_of[k.j()], 0) << "follower " << k.i() << " before the task of its nearest " << k.j();
        EXPECT_LT(task_of[k.j()], ti);
        break;
      case NeighborTask::kAlone:
        claim(k.i(), ti);
        // geometric nearest graphs have no cycle longer than 2: alone means v_j = 0 is known
        if (geometric) { EXPECT_TRUE(k.j() >= n || arrived[k.j()]) << "agent " << k.i() << " alone but its nearest moves"; }
        break;
      default:
        ADD_FAILURE() << "unknown kind";
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!arrived[i]) { EXPECT_GE(task_of[i], 0) << "agent " << i << " in no task"; }
  return kinds;
}

TEST(NeighborOrder, RandomLatticeSetsIn2DAnd3D) {
  std::mt19937_64 rng(42);
  TaskOrder order;
  const std::vector<NeighborTask>& tasks = order.tasks;
  std::array<int, 3> total{0, 0, 0};
  int ties = 0;
  for (int dim = 2; dim <= 3; ++dim)
    for (int rep = 0; rep < 300; ++rep) {
      const std::size_t n = 1 + rep % 40, m = rep % 3 == 0 ? 0 : rep % 7;
      if (n + m < 2) continue;
      const int side = dim == 2 ? 4 + rep % 9 : 3 + rep % 5;
      if (static_cast<double>(n + m) > 0.8 * std::pow(side, dim)) continue;
      const double p_arrived = (rep % 4) * 0.15;
      const World w = random_world(dim, n, m, side, p_arrived, rng);
      // ties exist: some agent has another candidate at the same distance as its nearest
      for (std::size_t i = 0; i < n; ++i) {
        const double d = nearest_brute_force(dim, w.kinetic, w.fixed, i).distance;
        int at_d = 0;
        for (std::size_t j = 0; j < n + m; ++j) {
          if (j == i) continue;
          const double* p = j < n ? &w.kinetic[j * dim] : &w.fixed[(j - n) * dim];
          double d2 = 0;
          for (int k = 0; k < dim; ++k) d2 += (w.kinetic[i * dim + k] - p[k]) * (w.kinetic[i * dim + k] - p[k]);
          at_d += std::sqrt(d2) == d;
        }
        ties += at_d > 1;
      }
      SCOPED_TRACE(testing::Message() << "dim " << dim << " rep " << rep << " n " << n << " m " << m);
      neighbor_order(n, w.nearest, w.arrived, order);
      const auto kinds = check_tasks(n, w.nearest, w.arrived, tasks, true);
      for (int k = 0; k < 3; ++k) total[k] += kinds[k];
    }
  // not vacuous: all three kinds occurred, and many nearest agents were chosen among ties
  EXPECT_GT(total[NeighborTask::kPair], 100);
  EXPECT_GT(total[NeighborTask::kFollower], 100);
  EXPECT_GT(total[NeighborTask::kAlone], 50);
  EXPECT_GT(ties, 500);
}

// The scratch storage carries nothing over: a call after calls of other sizes gives the same
// tasks as a call with fresh storage.
TEST(NeighborOrder, ReusedScratchGivesTheSameTasks) {
  std::mt19937_64 rng(8);
  TaskOrder order;
  const std::vector<NeighborTask>& tasks = order.tasks;
  for (int rep = 0; rep < 50; ++rep) {
    const World w = random_world(2, 2 + (rep * 7) % 30, rep % 3, 12, 0.2, rng);
    neighbor_order(w.n, w.nearest, w.arrived, order);
    TaskOrder fresh;
    neighbor_order(w.n, w.nearest, w.arrived, fresh);
    const std::vector<NeighborTask>& fresh_tasks = fresh.tasks;
    ASSERT_EQ(tasks.size(), fresh_tasks.size());
    for (std::size_t t = 0; t < tasks.size(); ++t) {
      EXPECT_EQ(tasks[t].kind, fresh_tasks[t].kind);
      EXPECT_EQ(tasks[t].i(), fresh_tasks[t].i());
      EXPECT_EQ(tasks[t].j(), fresh_tasks[t].j());
    }
  }
}

// Points on a line at equal spacing: every inner agent has two nearest at the same distance
// and takes the lower index, so the graph is one chain 1 -> 0 <- ... and pairs (0, 1) only.
TEST(NeighborOrder, EqualSpacingChainFollowsLowestIndex) {
  const std::size_t n = 9;
  std::vector<double> kinetic;
  for (std::size_t i = 0; i < n; ++i) kinetic.insert(kinetic.end(), {2.0 * i, 0.0});
  std::vector<std::size_t> nearest;
  for (std::size_t i = 0; i < n; ++i) nearest.push_back(nearest_brute_force(2, kinetic, {}, i).index);
  for (std::size_t i = 1; i < n; ++i) EXPECT_EQ(nearest[i], i - 1);
  EXPECT_EQ(nearest[0], 1u);
  TaskOrder order;
  const std::vector<NeighborTask>& tasks = order.tasks;
  const std::vector<std::uint8_t> arrived(n, 0);
  neighbor_order(n, nearest, arrived, order);
  const auto kinds = check_tasks(n, nearest, arrived, tasks, true);
  EXPECT_EQ(kinds[NeighborTask::kPair], 1);
  EXPECT_EQ(kinds[NeighborTask::kFollower], 7);
  EXPECT_EQ(kinds[NeighborTask::kAlone], 0);
  // agent 4 arrived: 5 is alone (its nearest is at rest), 6.. follow it; 2, 3 follow the pair
  std::vector<std::uint8_t> some(n, 0);
  some[4] = 1;
  neighbor_order(n, nearest, some, order);
  const auto kinds2 = check_tasks(n, nearest, some, tasks, true);
  EXPECT_EQ(kinds2[NeighborTask::kAlone], 1);
  EXPECT_EQ(kinds2[NeighborTask::kPair], 1);
  EXPECT_EQ(kinds2[NeighborTask::kFollower], 5);
}

// Any functional graph (not from geometry, so with longer cycles): the walk still ends, puts
// every agent in one task and orders every follower after its nearest. A longer cycle is
// broken by one alone task (header: "should floating point ever make one").
TEST(NeighborOrder, ArbitraryFunctionalGraphsTerminateAndCoverEveryAgent) {
  std::mt19937_64 rng(99);
  TaskOrder order;
  const std::vector<NeighborTask>& tasks = order.tasks;
  for (int rep = 0; rep < 500; ++rep) {
    const std::size_t n = 2 + rep % 25, m = rep % 4;
    const auto [nearest, arrived] = random_graph(n, m, 0.1 * (rep % 3), rng);
    SCOPED_TRACE(rep);
    neighbor_order(n, nearest, arrived, order);
    check_tasks(n, nearest, arrived, tasks, false);
  }
  // the 3-cycle 0 -> 1 -> 2 -> 0: one alone, two followers
  const std::vector<std::size_t> cycle = {1, 2, 0};
  const std::vector<std::uint8_t> none(3, 0);
  neighbor_order(3, cycle, none, order);
  const auto kinds = check_tasks(3, cycle, none, tasks, false);
  EXPECT_EQ(kinds[NeighborTask::kAlone], 1);
  EXPECT_EQ(kinds[NeighborTask::kFollower], 2);
}


// A task keeps its agents in 32 bits: every index below the grid's limit, and j's two
// sentinels, come back as given.
TEST(NeighborTask, KeepsIndicesAndSentinelsIn32Bits) {
  const std::size_t top = std::numeric_limits<std::uint32_t>::max() - 2;  // the highest index there can be
  for (const std::size_t j : {std::size_t{0}, std::size_t{7}, top - 1, top, kNoAgent, BarrierNeighbor::kObstacle}) {
    const NeighborTask t(NeighborTask::kFollower, top, j);
    EXPECT_EQ(t.i(), top);
    EXPECT_EQ(t.j(), j);
    EXPECT_EQ(t.kind, NeighborTask::kFollower);
  }
}

// order_by_level against the levels computed from their definition (a root 0, a follower one
// more than the task that solves its nearest), on random functional graphs: every task once,
// levels in increasing order, neighbor_order's order kept within a level, and a reused order
// of another size gives the same levels as a fresh one.
TEST(TaskLevels, LevelsFollowTheirDefinitionStably) {
  std::mt19937_64 rng(5);
  TaskOrder order;
  std::size_t most_levels = 0;
  for (int rep = 0; rep < 400; ++rep) {
    const std::size_t n = 1 + rep % 60, m = rep % 3;
    const auto [nearest, arrived] = random_graph(n, m, 0.05 * (rep % 4), rng);
    SCOPED_TRACE(rep);
    neighbor_order(n, nearest, arrived, order);
    const std::vector<NeighborTask> tasks = order.tasks;
    std::vector<std::size_t> task_of(n, kNoAgent), level(tasks.size(), 0);
    for (std::size_t k = 0; k < tasks.size(); ++k) {
      const NeighborTask& t = tasks[k];
      if (t.kind == NeighborTask::kFollower) level[k] = level[task_of[t.j()]] + 1;
      task_of[t.i()] = k;
      if (t.kind == NeighborTask::kPair) task_of[t.j()] = k;
    }
    order_by_level(n, order);
    TaskOrder fresh;
    neighbor_order(n, nearest, arrived, fresh);
    order_by_level(n, fresh);
    ASSERT_EQ(order.levels(), fresh.levels());
    std::vector<int> seen(tasks.size(), 0);
    std::size_t total = 0;
    for (std::size_t l = 0; l < order.levels(); ++l) {
      ASSERT_EQ(order.level_size(l), fresh.level_size(l));
      EXPECT_GT(order.level_size(l), 0u);
      std::size_t last = 0;
      for (std::size_t q = 0; q < order.level_size(l); ++q) {
        const std::size_t k = order.index[order.level_start[l] + q];
        ASSERT_LT(k, tasks.size());
        ++seen[k];
        EXPECT_EQ(level[k], l) << "task " << k;
        if (q > 0) { EXPECT_GT(k, last) << "order within level " << l; }
        last = k;
        // task(l, q) is the task neighbor_order made, unmoved (the copy from before the levels)
        const NeighborTask& t = order.task(l, q);
        EXPECT_TRUE(t.kind == tasks[k].kind && t.i() == tasks[k].i() && t.j() == tasks[k].j()) << "task " << k;
        EXPECT_EQ(fresh.index[fresh.level_start[l] + q], k);
      }
      total += order.level_size(l);
    }
    EXPECT_EQ(total, tasks.size());
    for (std::size_t k = 0; k < tasks.size(); ++k) EXPECT_EQ(seen[k], 1) << "task " << k;
    most_levels = std::max(most_levels, order.levels());
  }
  EXPECT_GE(most_levels, 5u);  // not vacuous: chains of followers several levels deep
}

}  // namespace
}  // namespace ftnav
