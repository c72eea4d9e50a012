// A safety filter for a user's own controller (docs/safety-filter.md): positions and desired
// velocities in, for every agent the velocity closest to its desired one that keeps it clear of
// the others over the coming step, out. Like Robotarium's barrier certificates
// (si_barrier_cert(dxi, x)), built from lbf's clearance rows (docs/controllers.md, "lbf").
//
// Units: positions and radii [m], velocities [m/s], dt [s], kappa [1/s]. Arrays are flat and
// agent-major, (count x dimension), as everywhere in ftnav. Each call is stateless: the result
// depends on its arguments alone, bit for bit the same for any thread count.
//
//   ftnav::SafetyFilter f({.dimension = 2});
//   f.filter(x, v_desired, 0.01, {}, v_safe, fallback);
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ftnav/obstacles.hpp"

namespace ftnav {

struct SafetyFilterOptions {
  int dimension = 2;             ///< 2 or 3
  double d_c = 2.0;              ///< [m] safety distance of two agents of radius r, > 2 r
  double r = 0.99;               ///< [m] the radius of an agent that gives none, > 0
  double kappa = 5.0;            ///< [1/s] clearance gain, > 0; a step uses min(kappa, 1 / dt)
  double clearance_radius = 0.0; ///< [m] crowd rows against agents closer than this; 0: 2 d_c
  int threads = 1;               ///< OpenMP threads; 0: adaptive (one to all cores, measured per call)
};

/// What filter() did for one agent (the `fallback` array).
enum SafetyFlag : std::uint8_t {
  kSafeRows = 0,   ///< the projection of v_desired onto its rows
  kFallback = 1,   ///< no velocity met the rows: the fallback rows (half responsibility, the
                   ///< neighbour's velocity ignored; v = 0 meets them)
  kStopped = 2,    ///< the step check found a pair that would come closer than its safety
                   ///< distance during the step: v = 0
};

class SafetyFilter {
 public:
  /// static_position: (M x dimension) agents that never move [m]; static_radius: (M) their
  /// radii [m] (empty: r each). Obstacles as in a scenario (obstacles.hpp), shapes of the
  /// dimension. Throws InputError on bad options or arrays.
  explicit SafetyFilter(SafetyFilterOptions o, std::vector<double> static_position = {},
                        std::vector<double> static_radius = {}, std::vector<Obstacle> obstacles = {});
  ~SafetyFilter();
  SafetyFilter(SafetyFilter&&) noexcept;
  SafetyFilter& operator=(SafetyFilter&&) noexcept;

  /// x, v_desired, v_safe: (N x dimension) [m], [m/s]; radius: (N) [m] or empty (r each);
  /// dt > 0 [s]; fallback: (N) SafetyFlag per agent. v_safe is, per agent, the velocity nearest
  /// to v_desired that meets its clearance rows; applied for dt as straight-line motion, no
  /// pair (agent-agent, agent-static, agent-obstacle) that starts at or above its safety
  /// distance comes below it during the step. O(N); no allocation when called again with the
  /// same N. Throws InputError naming the argument on bad input.
  void filter(std::span<const double> x, std::span<const double> v_desired, double dt,
              std::span<const double> radius, std::span<double> v_safe, std::span<std::uint8_t> fallback);

  const SafetyFilterOptions& options() const;

  struct Impl;  ///< the grid, the obstacle map and the scratch (src/safety_filter.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

/// Obstacles from a JSON array of the objects a scenario's "obstacles" takes
/// (docs/scenario-format.md), checked as there; `source` names it in messages.
std::vector<Obstacle> obstacles_from_json(const nlohmann::json& obstacles, int dimension, const std::string& source);

}  // namespace ftnav
