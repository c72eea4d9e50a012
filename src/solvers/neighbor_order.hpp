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

namespace ftnav {

struct NeighborTask {
  enum Kind : std::uint8_t {
    kAlone,     ///< i's nearest has v = 0 (static or arrived): v_j known
    kPair,      ///< i and j are each other's nearest: solve (v_i, v_j) jointly
    kFollower,  ///< i's nearest j is computed earlier in the order: v_j known
  };
  NeighborTask() = default;
  NeighborTask(Kind k, std::size_t agent, std::size_t nearest)
      : j(nearest), i(static_cast<std::uint32_t>(agent)), kind(k) {}
  // 16 bytes, two of them per agent in lbf's scratch (tasks, and their copy by level): j may be
  // any index, even a sentinel (BarrierNeighbor::kObstacle), i is a kinetic agent (N < 2^32,
  // as edit.cpp's add_agent keeps it)
  std::size_t j = 0;  ///< the nearest agent (any index); for kPair, the higher id
  std::uint32_t i = 0;
  Kind kind = kAlone;
};

/// Tasks for every kinetic agent that has not arrived, each agent in exactly one task, every
/// follower after the task that computes its nearest. nearest[i] indexes all agents (kinetic
/// < n <= static). `scratch` is reused storage (no allocation after the first call). A pair
/// is oriented by `id` (State::id, optional): kPair's i is the agent of the lower id, so that
/// the joint solve does not depend on how the agents are numbered; without it, by index.
void neighbor_order(std::size_t n, const std::vector<std::size_t>& nearest,
                    const std::vector<std::uint8_t>& arrived, std::vector<NeighborTask>& tasks,
                    std::vector<std::uint8_t>& scratch, std::vector<std::uint32_t>& stack,
                    std::span<const std::uint64_t> id = {});

}  // namespace ftnav
