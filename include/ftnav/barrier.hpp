// The paper's Lyapunov barrier function B_i and its gradients (paper eq. 4; docs/theory.md, section 'Barrier B_i (eq. 4)').
//
//   e  = x_i - tau_i,   d = ||x_i - x_j||,   u = (x_i - x_j) / d,   x0 = d - d_c + 1/eps
//   B  = ||e||^2 / x0
//   g  = dB/dx_i = 2 e / x0 - (||e||^2 / x0^2) u
//   h  = dB/dx_j =            (||e||^2 / x0^2) u          (g + h = 2 e / x0)
//
// B is finite at d = d_c (B = eps ||e||^2) and blows up at d = d_c - 1/eps (docs/theory.md, Fact 4).
#pragma once

#include <cmath>

#include "ftnav/vec.hpp"

namespace ftnav {

template <int D>
struct BarrierTerms {
  Vec<D> e;        ///< x_i - tau_i [m]
  double e2;       ///< ||e||^2 [m^2]
  double d;        ///< ||x_i - x_j|| [m]
  Vec<D> u;        ///< (x_i - x_j) / d, the unit vector from j to i (0 if d = 0)
  double x0;       ///< d - d_c + 1/eps [m]; > 0 while the pair is farther than d_c - 1/eps
  double B;        ///< ||e||^2 / x0 [m]
  Vec<D> g;        ///< dB/dx_i [1]
  Vec<D> h;        ///< dB/dx_j [1]
};

/// B_i and its gradients for agent i at x_i with goal tau, nearest agent at x_j.
template <int D>
BarrierTerms<D> barrier_terms(const Vec<D>& x_i, const Vec<D>& tau, const Vec<D>& x_j,
                              double d_c, double eps) {
  BarrierTerms<D> b;
  b.e = x_i - tau;
  b.e2 = b.e.squaredNorm();
  const Vec<D> diff = x_i - x_j;
  b.d = diff.norm();
  b.u = b.d > 0.0 ? Vec<D>(diff / b.d) : Vec<D>::Zero();
  b.x0 = b.d - d_c + 1.0 / eps;
  b.B = b.e2 / b.x0;
  const double s = b.e2 / (b.x0 * b.x0);
  b.h = s * b.u;
  b.g = (2.0 / b.x0) * b.e - b.h;
  return b;
}

/// B_i alone (paper eq. 4).
template <int D>
double barrier_value(const Vec<D>& x_i, const Vec<D>& tau, const Vec<D>& x_j, double d_c,
                     double eps) {
  return (x_i - tau).squaredNorm() / ((x_i - x_j).norm() - d_c + 1.0 / eps);
}

/// The critical point of Lemma 4 (docs/theory.md, Fact 2): g = 0 there although x != tau.
/// It lies straight behind the neighbour as seen from the goal.
template <int D>
Vec<D> lemma4_critical_point(const Vec<D>& tau, const Vec<D>& x_j, double d_c, double eps) {
  const Vec<D> w = x_j - tau;
  const double n = w.norm();
  return tau + 2.0 * (n + d_c - 1.0 / eps) * w / n;
}

}  // namespace ftnav
