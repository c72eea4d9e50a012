#include "solvers/task_levels.hpp"

#include <algorithm>

namespace ftnav {

void order_by_level(std::size_t n, TaskOrder& order) {
  const std::vector<NeighborTask>& tasks = order.tasks;
  std::vector<std::uint32_t>& task_level = order.task_level;
  std::vector<std::uint32_t>& level_start = order.level_start;
  // room for one task per agent and for the most levels there can be (a level holds at least one
  // task), so that a step with more tasks or levels than before does not allocate
  if (task_level.capacity() < n) task_level.reserve(n);
  if (level_start.capacity() < n + 1) level_start.reserve(n + 1);
  // one pass in the given order: a follower's nearest is solved by an earlier task;
  // agent_level[i] is the level of the task that solves agent i (order.index's second use)
  std::vector<std::uint32_t>& agent_level = order.index;
  agent_level.resize(n);
  task_level.resize(tasks.size());
  std::uint32_t levels = 0;
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const NeighborTask& t = tasks[k];
    const std::uint32_t l = t.kind == NeighborTask::kFollower ? agent_level[t.j()] + 1 : 0;
    task_level[k] = l;
    agent_level[t.i()] = l;
    if (t.kind == NeighborTask::kPair) agent_level[t.j()] = l;
    levels = std::max(levels, l + 1);
  }
  // stable counting sort of the tasks' indices by level, into the same buffer (agent_level is
  // not read again): index[level_start[l] + q] is the q-th task of level l
  level_start.assign(levels + 1, 0);
  for (const std::uint32_t l : task_level) ++level_start[l + 1];
  for (std::size_t l = 0; l < levels; ++l) level_start[l + 1] += level_start[l];
  std::vector<std::uint32_t>& by_level = order.index;
  by_level.resize(tasks.size());
  for (std::size_t k = 0; k < tasks.size(); ++k) by_level[level_start[task_level[k]]++] = static_cast<std::uint32_t>(k);
  // level_start[l] now holds the end of level l: shift back
  for (std::size_t l = levels; l > 0; --l) level_start[l] = level_start[l - 1];
  level_start[0] = 0;
}

}  // namespace ftnav
