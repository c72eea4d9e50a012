// Levels of the neighbour order, for solving it in parallel (src/parallel.hpp).
//
// neighbor_order() lists each agent's task after the task that computes its nearest agent's
// velocity. Level 0 holds the roots (alone, mutual pair); a follower's level is one more than
// the level of the task that solves its nearest. Tasks of one level read only velocities of
// lower levels, so a level may be solved in any order, or all at once, with the same bits.
// Within a level the tasks keep their order in `tasks`. O(N).
#pragma once

#include <cstddef>

#include "solvers/neighbor_order.hpp"

namespace ftnav {

/// Groups order.tasks (neighbor_order's, of n agents) by level, stably, without moving them:
/// afterwards order.task(l, q) is the q-th task of level l, for q < order.level_size(l).
void order_by_level(std::size_t n, TaskOrder& order);

}  // namespace ftnav
