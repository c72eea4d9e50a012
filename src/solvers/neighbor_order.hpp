// The order in which agents' velocities can be computed exactly at the same instant
// (docs/theory.md, Fact 6). Agent i needs the velocity of its nearest agent j. Static and arrived
// agents have v = 0. The nearest-agent graph is a functional graph whose only cycles are
// mutual nearest pairs (with ties to the lowest index no longer cycle can exist), so: solve
// each mutual pair jointly, then every other agent after the agent it points to. O(N).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ftnav {

struct NeighborTask {
  enum Kind : std::uint8_t {
    kAlone,     ///< i's nearest has v = 0 (static or arrived): v_j known
    kPair,      ///< i and j are each other's nearest: solve (v_i, v_j) jointly
    kFollower,  ///< i's nearest j is computed earlier in the order: v_j known
  };
  Kind kind;
  std::size_t i, j;  ///< j: the nearest agent (any index); for kPair, i < j
};

/// Tasks for every kinetic agent that has not arrived, each agent in exactly one task, every
/// follower after the task that computes its nearest. nearest[i] indexes all agents (kinetic
/// < n <= static). `scratch` is reused storage (no allocation after the first call).
void neighbor_order(std::size_t n, const std::vector<std::size_t>& nearest,
                    const std::vector<std::uint8_t>& arrived, std::vector<NeighborTask>& tasks,
                    std::vector<std::uint8_t>& scratch, std::vector<std::size_t>& stack);

}  // namespace ftnav
