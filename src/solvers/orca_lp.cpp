// ORCA's half-spaces and linear programs; see orca_lp.hpp for the problems solved.
//
// The recursion, by the dimension of the set the optimum is searched in:
//   solve_in_space  (D-dim):  ball, constraints added one by one; on a violation, the optimum
//                             is on that constraint's boundary:
//   solve_in_plane  (2-dim, 3D only): a plane cut by the ball (a disk); on a violation, the
//                             optimum is on the line where the plane meets the constraint:
//   solve_on_line   (1-dim):  a line cut by the ball (a segment), every earlier constraint
//                             an interval bound on the line parameter.
// In 2D the boundary of a constraint is already a line, so the plane level is skipped.
#include "solvers/orca_lp.hpp"

#include <Eigen/Geometry>  // cross products
#include <algorithm>
#include <cmath>
#include <vector>

namespace ftnav::orca {

namespace {

// A constraint counts as met when violated by at most this [m/s]: rounding of the previous
// subproblem leaves its optimum on a boundary only to about 1e-16 relative.
constexpr double kTolerance = 1e-12;
// Unit vectors whose cross product (or difference) is shorter than this are taken as parallel.
constexpr double kParallel = 1e-12;

// What a program optimises.
template <int D>
struct Objective {
  Vec<D> target;       ///< v_pref [m/s], or a unit direction
  bool direction;      ///< false: min ||v - target||;  true: max target . v
};

// 1-dim: the line { q + t e } (e a unit vector), within the ball ||v|| <= s and every h[k].
// On success writes the optimum to v.
template <int D>
bool solve_on_line(const Vec<D>& q, const Vec<D>& e, std::span<const HalfSpace<D>> h, double s,
                   const Objective<D>& obj, Vec<D>& v) {
  // the ball: ||q + t e||^2 <= s^2  <=>  t^2 + 2 (q . e) t + ||q||^2 - s^2 <= 0
  const double qe = q.dot(e);
  const double disc = qe * qe + s * s - q.squaredNorm();
  if (disc < 0.0) return false;  // the line passes outside the ball
  const double root = std::sqrt(disc);
  double t_lo = -qe - root, t_hi = -qe + root;
  // each half-space: n . (q + t e) >= b  <=>  t (n . e) >= b - n . q
  for (const HalfSpace<D>& c : h) {
    const double ne = c.n.dot(e), rhs = c.b - c.n.dot(q);
    if (std::abs(ne) <= kParallel) {
      if (rhs > kTolerance) return false;  // parallel, and the whole line is outside it
      continue;                            // parallel, and the whole line is inside it
    }
    if (ne > 0.0)
      t_lo = std::max(t_lo, rhs / ne);
    else
      t_hi = std::min(t_hi, rhs / ne);
    if (t_lo > t_hi) return false;
  }
  double t;
  if (obj.direction)
    t = obj.target.dot(e) > 0.0 ? t_hi : t_lo;  // the end of the segment farthest along target
  else
    t = std::clamp(e.dot(obj.target - q), t_lo, t_hi);  // the target's foot, kept in the segment
  v = q + t * e;
  return true;
}

// 2-dim (3D only): the plane { v : n_p . v = b_p } (n_p a unit vector), within the ball and
// every h[k]. On success writes the optimum to v.
bool solve_in_plane(const Vec<3>& n_p, double b_p, std::span<const HalfSpace<3>> h, double s,
                    const Objective<3>& obj, Vec<3>& v) {
  // the plane cuts the ball in the disk of centre c (the plane's point nearest the origin)
  // and radius rho = sqrt(s^2 - b_p^2)
  const Vec<3> c = b_p * n_p;
  const double rho2 = s * s - b_p * b_p;
  if (rho2 < 0.0) return false;  // the plane passes outside the ball
  const double rho = std::sqrt(rho2);

  // the optimum on the disk alone
  Vec<3> x;
  if (obj.direction) {
    // the farthest point of the disk along the target direction projected into the plane;
    // if the direction is normal to the plane, every point is as good: take the centre
    const Vec<3> d = obj.target - obj.target.dot(n_p) * n_p;
    const double dl = d.norm();
    x = dl > kParallel ? Vec<3>(c + (rho / dl) * d) : c;
  } else {
    // the target's foot on the plane, pulled onto the disk's rim if it lies outside it
    const Vec<3> foot = obj.target - (n_p.dot(obj.target) - b_p) * n_p;
    const Vec<3> off = foot - c;
    const double off2 = off.squaredNorm();
    x = off2 > rho2 ? Vec<3>(c + (rho / std::sqrt(off2)) * off) : foot;
  }

  // add the half-spaces one by one
  for (std::size_t j = 0; j < h.size(); ++j) {
    if (violation(h[j], x) <= kTolerance) continue;
    // x leaves h[j]: the optimum is on the line where the plane meets h[j]'s boundary, of
    // direction e = n_p x n_j
    const Vec<3> cross = n_p.cross(h[j].n);
    const double cl = cross.norm();
    if (cl <= kParallel) return false;  // parallel: the whole plane is outside h[j]
    const Vec<3> e = cross / cl;
    // a point of that line: from c, along m = e x n_p (in the plane, across the line), to where
    // n_j . (c + mu m) = b_j; n_j . m = e . (n_p x n_j) = cl
    const Vec<3> m = e.cross(n_p);
    const Vec<3> q = c + ((h[j].b - h[j].n.dot(c)) / cl) * m;
    if (!solve_on_line<3>(q, e, h.first(j), s, obj, x)) return false;
  }
  v = x;
  return true;
}

// D-dim: within the ball and every h[k]. Returns h.size() on success with the optimum in v;
// otherwise the index of the half-space that made it infeasible, with v the optimum before it.
template <int D>
std::size_t solve_in_space(std::span<const HalfSpace<D>> h, double s, const Objective<D>& obj,
                           Vec<D>& v) {
  // the optimum in the ball alone
  if (obj.direction) {
    v = s * obj.target;
  } else {
    const double t2 = obj.target.squaredNorm();
    v = t2 > s * s ? Vec<D>((s / std::sqrt(t2)) * obj.target) : obj.target;
  }

  // add the half-spaces one by one
  for (std::size_t i = 0; i < h.size(); ++i) {
    if (violation(h[i], v) <= kTolerance) continue;
    // v leaves h[i]: the optimum is on h[i]'s boundary { n_i . v = b_i }
    bool found;
    if constexpr (D == 2) {
      // the boundary is the line through b_i n_i along n_i turned by +90 degrees
      const Vec<2> e(-h[i].n.y(), h[i].n.x());
      found = solve_on_line<2>(Vec<2>(h[i].b * h[i].n), e, h.first(i), s, obj, v);
    } else {
      found = solve_in_plane(h[i].n, h[i].b, h.first(i), s, obj, v);
    }
    if (!found) return i;  // v is unchanged: the optimum over h[0, i)
  }
  return h.size();
}

// An odd choice of a unit vector perpendicular to the unit vector a: perpendicular(-a) =
// -perpendicular(a), so two agents that both fall back on it still turn the same way.
template <int D>
Vec<D> perpendicular(const Vec<D>& a) {
  if constexpr (D == 2) {
    return Vec<2>(-a.y(), a.x());
  } else {
    // across the coordinate axis a is least aligned with (ties to the lowest axis); that axis
    // is the same for a and -a
    int k = 0;
    for (int c = 1; c < 3; ++c)
      if (std::abs(a[c]) < std::abs(a[k])) k = c;
    return a.cross(Vec<3>::Unit(k)).normalized();
  }
}

}  // namespace

template <int D>
HalfSpace<D> orca_half_space(const Vec<D>& rel_pos, const Vec<D>& rel_vel, double combined_radius,
                             double time_horizon, double time_step, double responsibility,
                             const Vec<D>& v_opt) {
  const double dist2 = rel_pos.squaredNorm();
  const double R = combined_radius, R2 = R * R;
  Vec<D> n, u;  // outward unit normal of VO at its point nearest rel_vel, and that point - rel_vel
  if (dist2 > R2) {
    const double inv_tau = 1.0 / time_horizon;
    // w: from the centre rel_pos / tau of the cut-off disk (radius R / tau) to rel_vel
    const Vec<D> w = rel_vel - inv_tau * rel_pos;
    const double w2 = w.squaredNorm(), w_dot_p = w.dot(rel_pos);
    // The cut-off disk is nearest where w points back towards the origin by less than the
    // angle between -rel_pos and the disk's tangent points seen from its centre:
    // cos(w, -rel_pos) > R / ||rel_pos||.
    if (w_dot_p < 0.0 && w_dot_p * w_dot_p > R2 * w2) {
      const double wl = std::sqrt(w2);
      n = w / wl;
      u = (R * inv_tau - wl) * n;  // to the disk's rim along w
    } else {
      // The cone's side. In the 2D half-plane spanned by the axis a = rel_pos / ||rel_pos|| and
      // side (the direction of rel_vel across the axis), the side is the ray
      // cos(alpha) a + sin(alpha) side with sin(alpha) = R / ||rel_pos||; its outward normal is
      // n = cos(alpha) side - sin(alpha) a, and u the component of -rel_vel along n.
      const double dist = std::sqrt(dist2);
      const Vec<D> a = rel_pos / dist;
      const Vec<D> across = rel_vel - rel_vel.dot(a) * a;
      const double al = across.norm();
      // rel_vel along the axis: both sides are as near; take the odd choice (consistent for B)
      const Vec<D> side = al > 0.0 ? Vec<D>(across / al) : perpendicular<D>(a);
      const double sin_alpha = R / dist, cos_alpha = std::sqrt(dist2 - R2) / dist;
      n = cos_alpha * side - sin_alpha * a;
      u = -rel_vel.dot(n) * n;
    }
  } else {
    // Overlapping already: ask to separate within one time step, i.e. leave the disk of centre
    // rel_pos / time_step and radius R / time_step.
    const double inv_dt = 1.0 / time_step;
    const Vec<D> w = rel_vel - inv_dt * rel_pos;
    const double wl = w.norm();
    if (wl > 0.0) {
      n = w / wl;
    } else {
      // rel_vel at the disk's centre: move straight apart (any fixed axis if coincident)
      const double dist = std::sqrt(dist2);
      n = dist > 0.0 ? Vec<D>(-rel_pos / dist) : Vec<D>(Vec<D>::Unit(0));
    }
    u = (R * inv_dt - wl) * n;
  }
  return {n, n.dot(v_opt + responsibility * u)};
}

template <int D>
std::size_t nearest_velocity(std::span<const HalfSpace<D>> h, double max_speed,
                             const Vec<D>& v_pref, Vec<D>& v) {
  return solve_in_space<D>(h, max_speed, {v_pref, false}, v);
}

template <int D>
void least_violation(std::span<const HalfSpace<D>> h, std::size_t hard_count, std::size_t begin,
                     double max_speed, Vec<D>& v) {
  // The program in (v, d): min d subject to violation_i(v) <= d for soft i, hard i met,
  // ||v|| <= max_speed, d >= 0. Incrementally: depth is its optimum d over h[0, i).
  double depth = 0.0;  // [m/s]
  std::vector<HalfSpace<D>> sub;
  sub.reserve(h.size());
  for (std::size_t i = begin; i < h.size(); ++i) {
    if (violation(h[i], v) <= depth + kTolerance) continue;
    // h[i] is violated by more than depth: the new optimum has d = violation_i(v). On that face,
    // minimise violation_i (maximise n_i . v) subject to the hard constraints and, for every
    // earlier soft j, violation_j(v) <= violation_i(v), i.e. the half-space bounded by the
    // bisector of the two boundaries:  (n_j - n_i) . v >= b_j - b_i.
    sub.assign(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(hard_count));
    for (std::size_t j = hard_count; j < i; ++j) {
      const Vec<D> m = h[j].n - h[i].n;
      const double ml = m.norm();
      // Equal normals: violation_j - violation_i = b_j - b_i everywhere, and it is < 0 at v
      // (violation_j(v) <= depth < violation_i(v)), so the bisector constrains nothing.
      if (ml <= kParallel) continue;
      sub.push_back({m / ml, (h[j].b - h[i].b) / ml});
    }
    Vec<D> x = v;
    // v itself is feasible for sub in exact arithmetic, so a failure here is rounding: keep v
    if (solve_in_space<D>(std::span<const HalfSpace<D>>(sub), max_speed, {h[i].n, true}, x) ==
        sub.size())
      v = x;
    depth = violation(h[i], v);
  }
}

template <int D>
Outcome orca_velocity(std::span<const HalfSpace<D>> h, std::size_t hard_count, double max_speed,
                      const Vec<D>& v_pref, Vec<D>& v) {
  const std::size_t k = nearest_velocity<D>(h, max_speed, v_pref, v);
  if (k == h.size()) return Outcome::feasible;
  if (k < hard_count) {
    // the obstacles alone leave no velocity within the speed limit (possible only when one
    // already overlaps): relax them all, obstacles included
    least_violation<D>(h, 0, k, max_speed, v);
    return Outcome::all_soft;
  }
  least_violation<D>(h, hard_count, k, max_speed, v);
  return Outcome::least_violation;
}

#define FTNAV_ORCA_INSTANTIATE(D)                                                               \
  template HalfSpace<D> orca_half_space<D>(const Vec<D>&, const Vec<D>&, double, double, double, \
                                           double, const Vec<D>&);                              \
  template std::size_t nearest_velocity<D>(std::span<const HalfSpace<D>>, double, const Vec<D>&, \
                                           Vec<D>&);                                            \
  template void least_violation<D>(std::span<const HalfSpace<D>>, std::size_t, std::size_t,      \
                                   double, Vec<D>&);                                            \
  template Outcome orca_velocity<D>(std::span<const HalfSpace<D>>, std::size_t, double,         \
                                    const Vec<D>&, Vec<D>&);
FTNAV_ORCA_INSTANTIATE(2)
FTNAV_ORCA_INSTANTIATE(3)
#undef FTNAV_ORCA_INSTANTIATE

}  // namespace ftnav::orca
