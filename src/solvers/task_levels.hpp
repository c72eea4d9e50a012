// Levels of the neighbour order, for solving it in parallel (src/parallel.hpp).
//
// neighbor_order() lists each agent's task after the task that computes its nearest agent's
// velocity. Level 0 holds the roots (alone, mutual pair); a follower's level is one more than
// the level of the task that solves its nearest. Tasks of one level read only velocities of
// lower levels, so a level may be solved in any order, or all at once, with the same bits.
// Within a level the tasks keep their order in `tasks`. O(N).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ftnav/state.hpp"
#include "solvers/neighbor_order.hpp"

namespace ftnav {

/// Reused storage of order_by_level (no allocation once it has seen the largest N).
struct TaskLevelScratch {
  std::vector<std::uint32_t> agent_level;  ///< (N) level of the task that solves agent i
  std::vector<std::uint32_t> task_level;   ///< (tasks) level of each task
  std::vector<NeighborTask> sorted;        ///< (tasks) the tasks by level
  std::size_t memory_bytes() const {
    return capacity_bytes(agent_level) + capacity_bytes(task_level) + capacity_bytes(sorted);
  }
};

/// Sorts `tasks` (in neighbor_order's order) by level, stably; level_start[l] is the first
/// task of level l and level_start.back() == tasks.size().
void order_by_level(std::size_t n, std::vector<NeighborTask>& tasks, std::vector<std::size_t>& level_start,
                    TaskLevelScratch& scratch);

}  // namespace ftnav
