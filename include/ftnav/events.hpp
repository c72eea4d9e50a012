// Changes between steps (docs/scenario-format.md, "events"; edit.hpp applies them): a new
// goal, a new speed limit, an agent added or removed. Agents are named by their stable id:
// the scenario's agents have ids 0 .. N-1, each added agent the next unused id (ids are never
// reused), whatever slot the arrays keep it in.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

namespace ftnav {

/// A kinetic agent, as a scenario's "agents" entry gives it.
struct AgentSpec {
  std::vector<double> start;      ///< (dimension) [m]
  std::vector<double> goal;       ///< (dimension) [m]
  double radius = 0.0;            ///< r_i [m]; 0: the scenario's r
  double max_speed = 0.0;         ///< [m/s]; 0: none of its own (the controller's)
  std::vector<double> waypoints;  ///< (W x dimension) visited in order before the goal [m]
};

/// One change, applied at the first state whose time is at or after t.
struct Event {
  enum class Kind { set_goal, set_max_speed, add, remove };
  double t = 0.0;            ///< [s], >= 0
  Kind kind = Kind::set_goal;
  std::uint64_t agent = 0;   ///< the id changed or removed (unused by add)
  std::vector<double> goal;  ///< set_goal: (dimension) [m]
  std::vector<double> waypoints;  ///< set_goal: (W x dimension) [m], visited before the goal
  double max_speed = 0.0;    ///< set_max_speed: [m/s], > 0; 0 removes the agent's own limit
  AgentSpec added;           ///< add
};

/// No agent: what an index lookup of an unknown id gives.
constexpr std::size_t kNoAgent = std::numeric_limits<std::size_t>::max();

}  // namespace ftnav
