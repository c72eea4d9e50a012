// ORCA's half-spaces and linear programs (van den Berg, Guy, Lin, Manocha, "Reciprocal n-body
// collision avoidance", ISRR 2011). Private to the library; used by controllers/orca.cpp and
// tested in tests/orca_test.cpp.
//
// Velocities live in R^D, D = 2 or 3. Every constraint is a half-space of velocities
//
//     H = { v : n . v >= b },   ||n|| = 1   (n [-], b [m/s])
//
// and every program keeps the speed limit ||v|| <= max_speed (a disk in 2D, a ball in 3D).
// The violation of H by v is b - n . v [m/s]: the distance from v to H when v is outside.
//
// The programs, solved incrementally (Seidel; de Berg et al., "Computational Geometry", ch. 4):
// constraints are added one at a time; while the current optimum satisfies the new constraint
// it stays optimal, otherwise the new optimum lies on the new constraint's boundary, which is
// a program of one dimension less over the constraints added before it.
//
//   nearest_velocity:  min ||v - v_pref||  over ||v|| <= max_speed and every H_i
//                      (the paper's new velocity: the velocity in ORCA nearest the preferred)
//   least_violation:   min_v max_{soft i} (b_i - n_i . v)  over ||v|| <= max_speed and every
//                      hard H_i (the paper's "densely packed" case, when the first is
//                      infeasible): a program in D + 1 unknowns (v, d), min d subject to
//                      b_i - n_i . v <= d. Its boundary subproblem is again a D-dimensional
//                      program, over the bisectors of pairs of constraints (see orca_lp.cpp).
//
// In 2D these are RVO2's 2D program with its 3D fallback; in 3D, RVO2-3D's 3D program with its
// 4D fallback. Both functions are deterministic: the same input in the same order gives the
// same output bit for bit.
#pragma once

#include <cstddef>
#include <span>

#include "ftnav/vec.hpp"

namespace ftnav::orca {

/// The half-space { v : n . v >= b } of velocities; n is a unit vector.
template <int D>
struct HalfSpace {
  Vec<D> n;      ///< unit normal, pointing into the allowed side [-]
  double b = 0;  ///< offset [m/s]
};

/// b - n . v: how far v lies outside h [m/s] (negative inside).
template <int D>
inline double violation(const HalfSpace<D>& h, const Vec<D>& v) {
  return h.b - h.n.dot(v);
}

/// The ORCA half-space of agent A induced by B (paper section "Optimal reciprocal collision
/// avoidance"). rel_pos = x_B - x_A [m], rel_vel = v_A - v_B [m/s] (current velocities),
/// combined_radius = the sum of the radii ORCA plans with [m], > 0, time_horizon tau [s] > 0,
/// time_step = the control period used when the disks already overlap [s] > 0,
/// responsibility = the share of the avoidance A takes: 1/2 against a reciprocating agent, 1
/// against an obstacle. v_opt = A's current velocity [m/s].
///
/// VO^tau = { v : exists t in [0, tau] with ||t v - rel_pos|| < combined_radius }: a cone from
/// the origin around rel_pos, truncated by the disk of centre rel_pos / tau and radius
/// combined_radius / tau. u is the smallest change of rel_vel that reaches its boundary and n its
/// outward normal there; then
///     ORCA = { v : n . (v - (v_opt + responsibility u)) >= 0 }.
/// If the disks already overlap (||rel_pos|| < combined_radius), tau is replaced by time_step and
/// only the cut-off disk is used: the half-space asks to separate within one step.
template <int D>
HalfSpace<D> orca_half_space(const Vec<D>& rel_pos, const Vec<D>& rel_vel, double combined_radius,
                             double time_horizon, double time_step, double responsibility,
                             const Vec<D>& v_opt);

/// Solves min ||v - v_pref|| subject to ||v|| <= max_speed and v in h[i] for every i.
/// Returns h.size() on success, with v the optimum. Otherwise returns the index k of the first
/// half-space that made the program infeasible, with v the optimum over h[0, k) (which
/// least_violation takes as its start).
template <int D>
std::size_t nearest_velocity(std::span<const HalfSpace<D>> h, double max_speed,
                             const Vec<D>& v_pref, Vec<D>& v);

/// Solves min_v max_{i >= hard_count} violation(h[i], v) subject to ||v|| <= max_speed and
/// v in h[i] for i < hard_count (the hard constraints come first, like RVO2's obstacle lines).
/// `begin` and `v` are what nearest_velocity returned: v satisfies h[0, begin). The hard
/// constraints must be feasible together (begin >= hard_count); the caller makes them soft
/// when they are not. The result never has a violation below 0 (the program is
/// min max(0, max violation)), and v is kept if rounding makes a subproblem infeasible.
template <int D>
void least_violation(std::span<const HalfSpace<D>> h, std::size_t hard_count, std::size_t begin,
                     double max_speed, Vec<D>& v);

/// How one velocity was found.
enum class Outcome {
  feasible,          ///< nearest_velocity succeeded
  least_violation,   ///< infeasible: the soft constraints were relaxed, the hard ones kept
  all_soft,          ///< even the hard ones were infeasible together: every one relaxed
};

/// ORCA's velocity: nearest_velocity, and least_violation when that is infeasible.
/// h[0, hard_count) are the obstacles' half-spaces.
template <int D>
Outcome orca_velocity(std::span<const HalfSpace<D>> h, std::size_t hard_count, double max_speed,
                      const Vec<D>& v_pref, Vec<D>& v);

}  // namespace ftnav::orca
