// Private to the library: reading the world of a scenario document (workspace, obstacles,
// waypoints, routing) and checking agents' points against it (docs/scenario-format.md).
#pragma once

#include <functional>
#include <string>

#include "ftnav/scenario.hpp"
#include "json_reader.hpp"

namespace ftnav {

/// Reads "workspace" and "obstacles" of the top-level object into s (its dimension and
/// parameters already read). Every shape is checked: finite, non-degenerate, a polygon simple.
void read_world(const json_reader::ObjectReader& top, Scenario& s);

/// Appends agent i's "waypoints" (an array of points; absent: none) to s.waypoints; the
/// caller sets waypoint_start from the counts.
std::size_t read_waypoints(const json_reader::ObjectReader& agent, Scenario& s);

/// Checks that every point of `x` ((count x dimension): starts, goals or waypoints) keeps at
/// least its agent's obstacle clearance from every obstacle and wall; agent_of(p) is the agent
/// of point p, name(p) names it for messages.
void check_obstacle_clearance(const Scenario& s, const std::vector<double>& x,
                              const std::function<std::size_t(std::size_t)>& agent_of,
                              const std::function<std::string(std::size_t)>& name);

/// "obstacles[3] (polygon)" or "a wall of the workspace box", for messages.
std::string obstacle_name(const Scenario& s, std::uint32_t obstacle);

}  // namespace ftnav
