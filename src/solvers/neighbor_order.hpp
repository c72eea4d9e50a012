// The order in which agents' velocities can be computed exactly at the same instant
// (docs/theory.md, Fact 6). Agent i needs the velocity of its nearest agent j. Static and arrived
// agents have v = 0. The nearest-agent graph is a functional graph whose only cycles are
// mutual nearest pairs (with ties to the lowest index no longer cycle can exist), so: solve
// each mutual pair jointly, then every other agent after the agent it points to. O(N).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "ftnav/state.hpp"

namespace ftnav {

/// One agent's (or one mutual pair's) solve. 12 bytes: i and j are kept in 32 bits (the grid
/// holds fewer than 2^32 - 2 agents, statics included, UniformGrid::update), and j's two
/// sentinels, kNoAgent and BarrierNeighbor::kObstacle (size_t(-1), size_t(-2)), map to the two
/// highest 32-bit values and back.
struct NeighborTask {
  enum Kind : std::uint8_t {
    kAlone,     ///< i's nearest has v = 0 (static or arrived): v_j known
    kPair,      ///< i and j are each other's nearest: solve (v_i, v_j) jointly
    kFollower,  ///< i's nearest j is computed earlier in the order: v_j known
  };
  NeighborTask() = default;
  NeighborTask(Kind k, std::size_t agent, std::size_t nearest)
      : kind(k), i_(static_cast<std::uint32_t>(agent)), j_(static_cast<std::uint32_t>(nearest)) {}
  /// the agent solved (a kinetic agent); for kPair the one of the lower id
  std::size_t i() const { return i_; }
  /// its nearest (any index or sentinel); for kPair the other agent of the pair
  std::size_t j() const { return j_ >= kSentinel ? static_cast<std::size_t>(j_) | kHigh : j_; }
  Kind kind = kAlone;

 private:
  static constexpr std::uint32_t kSentinel = 0xFFFFFFFEu;
  static constexpr std::size_t kHigh = ~static_cast<std::size_t>(0xFFFFFFFFu);
  std::uint32_t i_ = 0, j_ = 0;
};
static_assert(sizeof(NeighborTask) == 12);

/// The tasks of a step and their storage, reused (no allocation once it has seen the largest N).
struct TaskOrder {
  std::vector<NeighborTask> tasks;  ///< (<= N) neighbor_order's order
  /// (N) one buffer for three uses in turn (4 bytes per agent, not 12): neighbor_order's stack
  /// of a walk, then order_by_level's level of the task that solves each agent, then the tasks'
  /// indices level by level (task(l, q))
  std::vector<std::uint32_t> index;
  std::vector<std::uint32_t> task_level;   ///< (tasks) order_by_level: the level of each task
  std::vector<std::uint32_t> level_start;  ///< (levels + 1) order_by_level: first of each level
  std::vector<std::uint8_t> state;         ///< (N) neighbor_order's marks

  /// after order_by_level: the levels, the tasks of level l, and its q-th task
  std::size_t levels() const { return level_start.empty() ? 0 : level_start.size() - 1; }
  std::size_t level_size(std::size_t l) const { return level_start[l + 1] - level_start[l]; }
  const NeighborTask& task(std::size_t l, std::size_t q) const { return tasks[index[level_start[l] + q]]; }
  std::size_t memory_bytes() const {
    return capacity_bytes(tasks) + capacity_bytes(index) + capacity_bytes(task_level) + capacity_bytes(level_start) +
           capacity_bytes(state);
  }
};

/// order.tasks: a task for every kinetic agent that has not arrived, each agent in exactly one
/// task, every follower after the task that computes its nearest. nearest[i] indexes all agents
/// (kinetic < n <= static). A pair is oriented by `id` (State::id, optional): kPair's i is the
/// agent of the lower id, so that the joint solve does not depend on how the agents are
/// numbered; without it, by index.
void neighbor_order(std::size_t n, const std::vector<std::size_t>& nearest,
                    const std::vector<std::uint8_t>& arrived, TaskOrder& order,
                    std::span<const std::uint64_t> id = {});

}  // namespace ftnav
