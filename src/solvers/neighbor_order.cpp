#include "solvers/neighbor_order.hpp"

#include "agent_key.hpp"

namespace ftnav {

void neighbor_order(std::size_t n, const std::vector<std::size_t>& nearest,
                    const std::vector<std::uint8_t>& arrived, TaskOrder& order, std::span<const std::uint64_t> id) {
  enum : std::uint8_t { kTodo = 0, kOnStack = 1, kDone = 2 };
  std::vector<NeighborTask>& tasks = order.tasks;
  std::vector<std::uint8_t>& state = order.state;
  std::vector<std::uint32_t>& stack = order.index;
  tasks.clear();
  if (tasks.capacity() < n) tasks.reserve(n);  // at most one task per agent: no growth past n
  if (stack.capacity() < n) stack.reserve(n);  // a chain is at most n long: no allocation later
  state.assign(n, kTodo);
  for (std::size_t i = 0; i < n; ++i)
    if (arrived[i]) state[i] = kDone;  // v = 0, no task

  auto emit_root = [&](std::size_t i) {
    const std::size_t j = nearest[i];
    if (j >= n || arrived[j]) {
      tasks.push_back({NeighborTask::kAlone, i, j});
      state[i] = kDone;
    } else if (nearest[j] == i) {
      const bool i_first = agent_before(id, i, j);
      const std::size_t a = i_first ? i : j, b = i_first ? j : i;
      tasks.push_back({NeighborTask::kPair, a, b});
      state[a] = state[b] = kDone;
    }
  };

  for (std::size_t start = 0; start < n; ++start) {
    if (state[start] == kDone) continue;
    // walk i -> nearest[i] until an agent whose velocity is known or a root
    stack.clear();
    std::size_t i = start;
    for (;;) {
      if (state[i] == kDone) break;
      const std::size_t j = nearest[i];
      const bool root = j >= n || arrived[j] || nearest[j] == i;
      if (root) {
        emit_root(i);
        break;
      }
      if (state[i] == kOnStack) {
        // a longer cycle: impossible with exact lowest-index ties (see header); should floating
        // point ever make one, break it here by treating i as alone
        tasks.push_back({NeighborTask::kAlone, i, j});
        state[i] = kDone;
        break;
      }
      state[i] = kOnStack;
      stack.push_back(static_cast<std::uint32_t>(i));
      i = j;
    }
    // everything on the stack follows the agent after it
    while (!stack.empty()) {
      const std::size_t k = stack.back();
      stack.pop_back();
      if (state[k] == kDone) continue;
      tasks.push_back({NeighborTask::kFollower, k, nearest[k]});
      state[k] = kDone;
    }
  }
}

}  // namespace ftnav
