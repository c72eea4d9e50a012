// The scenario: everything that stays constant during a run (docs/theory.md, "Model").
//
// A Scenario is made once (from a file, a built-in name or code) and never changes during a
// step; the State (state.hpp) is what changes. Between steps its agents may change (edit.hpp,
// the scenario's events). Units: lengths in m, times in s,
// speeds in m/s. Agents are stored as flat arrays of shape (count x dimension).
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ftnav/events.hpp"
#include "ftnav/obstacles.hpp"

namespace ftnav {

/// The paper's parameters (paper section III and V; docs/theory.md, section 'Model').
struct Params {
  double r = 0.99;               ///< agent radius [m], > 0
  double d_c = 2.0;              ///< safety distance between centres [m], > 2r
  double eps = 1e4;              ///< barrier constant: x0 = d - d_c + 1/eps, > 0
  double alpha = 1.0 / 3.0;      ///< finite-time exponent, in (0, 1)
  double k1 = 10.0;              ///< controller gain [paper eq. 5], > 0 (the paper gives none)
  double goal_tolerance = 1e-3;  ///< an agent this close to its goal has arrived [m], > 0
  double dt = 1e-3;              ///< time step [s], > 0
  double t_end = 100.0;          ///< the run stops at this time if not all arrived [s], > 0
  double waypoint_tolerance = 1.0;  ///< an agent this close to its next waypoint takes the one
                                    ///< after [m], > 0
};

struct Scenario {
  std::string name;         ///< short name, used in output directory names
  std::string note;         ///< free text: where the scenario comes from, what was chosen
  std::string source;       ///< where it was read (a file, "built-in NAME"), for messages only
  int dimension = 2;        ///< n = 2 (disk) or 3 (ball)
  double R = 98.0;          ///< workspace radius [m] (a disk workspace, centred at the origin)
  WorkspaceShape workspace = WorkspaceShape::disk;
  std::vector<double> box_min, box_max;  ///< (dimension) corners of a box workspace [m]
  std::uint64_t seed = 1;   ///< seed of every random choice (generators, perturbations)
  Params params;
  std::string controller = "lbf";  ///< controller used when none is named (lbf-paper: --controller lbf-paper)
  nlohmann::json options = nlohmann::json::object();  ///< controller options, by name
  /// Certify every step: accept it only if no pair comes closer than d_c during it (else
  /// halve it). Unset: the controller's default (lbf yes, the paper's controllers no).
  std::optional<bool> certified;
  std::string integrator = "euler";  ///< "euler" (the paper) or "rk45" (Dormand-Prince)

  // kinetic agents, i in [0, N)
  std::vector<double> start;  ///< (N x dimension) start positions x_i(0) [m]
  std::vector<double> goal;   ///< (N x dimension) goals tau_i [m]
  std::vector<double> radius;     ///< (N) radii r_i [m], > 0; empty: every agent has params.r
  std::vector<double> max_speed;  ///< (N) speed limits [m/s], 0 for none given (the
                                  ///< controller's own then); empty: none given for any
  double default_max_speed = 0.0;  ///< the document's top-level max_speed [m/s], 0: none: the limit
                                   ///< of an agent added without one (not written back: each
                                   ///< agent's own and each event's are)

  // static agents, velocity 0, indexed N + s for s in [0, M) wherever agents are numbered
  std::vector<double> static_position;  ///< (M x dimension) centres [m], fence included
  std::vector<double> static_radius;    ///< (M) radii [m]
  std::vector<std::string> static_label;  ///< (M) "fence" or a user's label, for people only

  std::vector<Obstacle> obstacles;  ///< as given (obstacles.hpp)

  // routes: the points agent i visits in order before its goal
  std::vector<std::uint32_t> waypoint_start;  ///< (N + 1) agent i's given waypoints are
                                              ///< waypoints[start_i, start_{i+1}); empty: none
  std::vector<double> waypoints;  ///< (W x dimension) as given [m]
  std::string routing = "none";   ///< "none" or "visibility" (routing.hpp)
  std::vector<std::uint32_t> route_start;  ///< (N + 1) as waypoint_start, for route; empty: none
  std::vector<double> route;  ///< (P x dimension) what agent i steers through before its goal:
                              ///< its waypoints, with routing the shortest path through them [m]

  /// Fields set from the command line, for messages only: (field path, (source, as given)),
  /// e.g. ("options.max_neighbors", ("--set", "max_neighbors")). Not written back.
  std::vector<std::pair<std::string, std::pair<std::string, std::string>>> overridden;

  /// Changes during the run, as given; they apply in time order (ties in the order given),
  /// edit.hpp.
  std::vector<Event> events;

  std::size_t N() const { return start.size() / static_cast<std::size_t>(dimension); }
  std::size_t M() const { return static_radius.size(); }
  /// The number of route points agent i visits before its goal.
  std::size_t route_length(std::size_t i) const {
    return route_start.empty() ? 0 : route_start[i + 1] - route_start[i];
  }
  /// Route point q of agent i (q < route_length(i)), dimension numbers.
  const double* route_point(std::size_t i, std::size_t q) const {
    return &route[(route_start[i] + q) * static_cast<std::size_t>(dimension)];
  }
  /// x (dimension numbers) is inside the workspace: within R of the origin (disk), in the
  /// box, or anywhere (none).
  bool in_workspace(const double* x) const;
  /// The world has obstacles or walls (a box workspace's faces).
  bool has_obstacles() const { return !obstacles.empty() || workspace == WorkspaceShape::box; }
  /// The safety clearance of agent i to an obstacle [m]: r_i + m, evaluated as
  /// d_c + (r_i - r) - r, the safety distance to a static neighbour of radius 0.
  double obstacle_clearance(std::size_t i) const { return params.d_c + (radius_of(i) - params.r) - params.r; }

  /// The radius of agent j (kinetic j < N, static j - N) [m].
  double radius_of(std::size_t j) const {
    const std::size_t n = N();
    return j < n ? (radius.empty() ? params.r : radius[j]) : static_radius[j - n];
  }
  /// The safety distance of the pair (i, j) [m]: r_i + r_j + m with the margin m = d_c - 2 r,
  /// evaluated as d_c + (r_i - r) + (r_j - r), which is d_c exactly for two agents of radius r.
  double safety_distance(std::size_t i, std::size_t j) const {
    return params.d_c + (radius_of(i) - params.r) + (radius_of(j) - params.r);
  }
  /// The largest r_j - r over every agent, kinetic and static (0 if every radius is r) [m]:
  /// d_c + excess_i + largest_excess() bounds agent i's safety distance to any other. O(N + M).
  double largest_excess() const;
  /// The largest radius less the smallest, over every agent, kinetic and static [m]. O(N + M).
  double radius_spread() const;
  /// Every agent, kinetic and static, has radius r (then each pair's safety distance is d_c).
  bool default_radii() const;
  /// Agent i's own speed limit [m/s], or `fallback` (the controller's) where it gives none.
  double speed_limit(std::size_t i, double fallback) const {
    return max_speed.empty() || max_speed[i] <= 0.0 ? fallback : max_speed[i];
  }
};

}  // namespace ftnav
