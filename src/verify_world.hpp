// Private to the library: the obstacles' side of `ftnav verify`, written apart from
// ObstacleMap on purpose (an independent check): the nearest obstacle point of a position by
// brute force over every obstacle and the workspace box's walls, each shape in closed form.
#pragma once

#include <cstdint>
#include <limits>

#include "ftnav/scenario.hpp"

namespace ftnav::verify_world {

struct Nearest {
  double distance = std::numeric_limits<double>::infinity();  ///< signed: < 0 inside a solid [m]
  double point[3] = {0, 0, 0};                                ///< the nearest point [m]
  std::uint32_t obstacle = 0;  ///< index into Scenario::obstacles; kWall: a wall of the box
};
constexpr std::uint32_t kWall = std::numeric_limits<std::uint32_t>::max();

/// The obstacle point nearest to x (dimension numbers). O(every vertex).
Nearest nearest_obstacle(const Scenario& s, const double* x);

}  // namespace ftnav::verify_world
