#include "solvers/task_levels.hpp"

#include <algorithm>

namespace ftnav {

void order_by_level(std::size_t n, std::vector<NeighborTask>& tasks, std::vector<std::size_t>& level_start,
                    TaskLevelScratch& scratch) {
  std::vector<std::uint32_t>& agent_level = scratch.agent_level;
  std::vector<std::uint32_t>& task_level = scratch.task_level;
  agent_level.resize(n);
  if (task_level.capacity() < n) task_level.reserve(n);  // tasks.size() <= n
  task_level.resize(tasks.size());
  // one pass in the given order: a follower's nearest is solved by an earlier task
  std::uint32_t levels = 0;
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const NeighborTask& t = tasks[k];
    const std::uint32_t l = t.kind == NeighborTask::kFollower ? agent_level[t.j] + 1 : 0;
    task_level[k] = l;
    agent_level[t.i] = l;
    if (t.kind == NeighborTask::kPair) agent_level[t.j] = l;
    levels = std::max(levels, l + 1);
  }
  // stable counting sort by level (room for the most levels there can be, so that a step
  // with more levels than before does not allocate)
  if (level_start.capacity() < n + 1) level_start.reserve(n + 1);
  level_start.assign(levels + 1, 0);
  for (const std::uint32_t l : task_level) ++level_start[l + 1];
  for (std::size_t l = 0; l < levels; ++l) level_start[l + 1] += level_start[l];
  // both task buffers hold up to n tasks (one per agent at most), so that neither the swap
  // below nor neighbor_order's next push_backs ever need more room
  if (scratch.sorted.capacity() < n) scratch.sorted.reserve(n);
  if (tasks.capacity() < n) tasks.reserve(n);
  scratch.sorted.resize(tasks.size());
  for (std::size_t k = 0; k < tasks.size(); ++k) scratch.sorted[level_start[task_level[k]]++] = tasks[k];
  // level_start[l] now holds the end of level l: shift back
  for (std::size_t l = levels; l > 0; --l) level_start[l] = level_start[l - 1];
  level_start[0] = 0;
  std::swap(tasks, scratch.sorted);
}

}  // namespace ftnav
