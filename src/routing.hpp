// Private to the library: routes round obstacles (docs/scenario-format.md, "routing").
//
// routing "none": each agent steers through its waypoints, then to its goal. routing
// "visibility": each leg (start -> waypoint -> ... -> goal) becomes the shortest path on the
// visibility graph of the obstacles inflated by the agent's obstacle clearance r_i + m: its
// nodes circumscribe the inflated shapes (each convex corner of a polygon, box or segment end
// by the polygon round its arc of radius (1 + 1e-3) (r_i + m), each circle by 16 points, a
// box in 3D by its 8 corners moved off it along every axis, a sphere by the 8 corners and the
// 6 axis points of the cube round it grown by sqrt 3), and
// two nodes see each other where the straight segment between them keeps the clearance from
// every part (ObstacleMap::closest_on_motion, exact). 2D; a 3D scenario routes round boxes and
// spheres by the same graph of their circumscribing corners. One graph serves every agent
// whose clearance rounds up to the same multiple of 5 cm (the graph keeps that clearance, so
// at least the agent's); an agent's own legs to and from the graph keep its own. The graphs'
// node pairs are O(nodes^2) visibility tests each: beyond 2e6 in all, routing is refused
// (InputError naming "routing") rather than left to run for minutes.
#pragma once

#include "ftnav/scenario.hpp"

namespace ftnav {

/// Sets s.route and s.route_start from the waypoints and s.routing. Throws InputError naming
/// the agent when a leg has no path.
void plan_routes(Scenario& s);

}  // namespace ftnav
