// ORCA against obstacles (controllers/orca.cpp): the half-spaces of velocities that an agent
// keeps against the scenario's obstacles and the walls of a box workspace. Private to the
// library; tested in tests/orca_test.cpp against RVO2's algorithm restated there.
//
// Polygons and segments (2D) are RVO2's obstacles (van den Berg et al., the RVO2 library,
// Agent::computeNewVelocity): a closed loop of vertices, counter-clockwise, each with the unit
// direction to the next vertex and whether its interior angle is convex; a segment is a loop of
// two vertices (two edges, one per side). Each edge the agent sees from outside and within
// range gives at most one half-plane (obstacle_half_spaces, orca_obstacles.cpp, says which).
// Circles, spheres, boxes and walls are non-reciprocal static agents (v = 0, responsibility 1)
// of horizon time_horizon_obst: a circle or sphere as a disk or ball of its radius, a box or a
// wall as its point nearest the agent (radius 0).
//
// All of them are hard: the caller puts them first in the program (orca_lp.hpp, hard_count).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "ftnav/obstacles.hpp"
#include "solvers/orca_lp.hpp"

namespace ftnav {
struct Scenario;
}

namespace ftnav::orca {

/// A vertex of a polygon or segment obstacle, as RVO2's obstacle vertex.
struct LoopVertex {
  Vec<2> point = Vec<2>::Zero();     ///< [m]
  Vec<2> unit_dir = Vec<2>::Zero();  ///< unit vector to the next vertex [-]
  std::uint32_t prev = 0, next = 0;  ///< the neighbouring vertices of its loop
  bool convex = true;                ///< interior angle <= 180 degrees (a segment's ends: true)
};

/// The polygons and segments of a scenario as RVO2's vertex loops, counter-clockwise (the order
/// of ObstacleMap::part_edge), built once per scenario.
class ObstacleLoops {
 public:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  ObstacleLoops() = default;
  explicit ObstacleLoops(const std::vector<Obstacle>& obstacles);
  /// The first vertex of obstacle o's loop (vertex e of it is first_vertex(o) + e), kNone if o
  /// is neither a polygon nor a segment.
  std::uint32_t first_vertex(std::uint32_t o) const { return first_[o]; }
  const LoopVertex& vertex(std::uint32_t v) const { return vertices_[v]; }

 private:
  std::vector<LoopVertex> vertices_;
  std::vector<std::uint32_t> first_;  ///< per obstacle
};

/// Per agent, what obstacle_half_spaces needs besides the world.
struct ObstacleAgent {
  double radius;             ///< the radius it plans with against obstacles [m], > 0
  double max_speed;          ///< [m/s]
  double time_horizon_obst;  ///< tau [s], > 0
  double time_step;          ///< dt, the horizon of a static half-space in an overlap [s]
};

/// An obstacle half-space waiting to be ordered (nearest first, ties to the lowest part).
template <int D>
struct PendingHalfSpace {
  double key;          ///< squared distance (an edge) or signed distance (the others) [m^2 or m]
  std::uint32_t part;  ///< ObstacleMap part
  std::uint32_t vertex;  ///< an edge: its first loop vertex (RVO2's obstacle1); otherwise 0
  HalfSpace<D> h;        ///< the others: the half-space itself
  bool operator<(const PendingHalfSpace& o) const {
    return key < o.key || (key == o.key && (part < o.part || (part == o.part && vertex < o.vertex)));
  }
};

/// Scratch of obstacle_half_spaces, reused across agents (one per thread).
template <int D>
struct ObstacleScratch {
  std::vector<PendingHalfSpace<D>> inside, edges, statics;
};

/// Appends to h the half-spaces of every obstacle part within RVO2's range
/// time_horizon_obst max_speed + radius of x [m], in this order: a polygon containing x (one
/// each), RVO2's edge lines (2D; nearest edge first), then circles, spheres, boxes and walls
/// (nearest first). Returns how many were appended. x: the agent's centre [m], v: its current
/// velocity [m/s].
template <int D>
std::size_t obstacle_half_spaces(const Scenario& s, const ObstacleMap& map, const ObstacleLoops& loops,
                                 const Vec<D>& x, const Vec<D>& v, const ObstacleAgent& agent,
                                 ObstacleScratch<D>& scratch, std::vector<HalfSpace<D>>& h);

}  // namespace ftnav::orca
