#include "solvers/projection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ftnav {

namespace {

// The next larger mask with as many bits set (the masks of one size in increasing order)
std::uint32_t next_of_same_size(std::uint32_t mask) {
  const std::uint32_t low = mask & (~mask + 1u), up = mask + low;
  return up | (((up ^ mask) >> 2) / low);
}

// Screening of an active set of R = 3 to 6 rows before the exact test below: its multipliers
// lambda = G^-1 r from the rows' Gram matrix G (gram, m x m, row-major, of unit normals) and
// residuals r_k = a_k . w0 - b_k, then the rows' values at the point they give. True only where
// that test must fail too: a multiplier or a row is wrong by more than the margin M. M bounds
// the difference of two solutions of the same system in floating point, about kappa eps (the
// condition number times the machine epsilon), with a factor 1e4 to spare and at least 1e-6.
// kappa is bounded by R trace(G^-1) (|G| <= R for unit rows), the trace from the Cholesky
// factor: Cholesky is backward stable for any positive definite G (the factor is exact for a
// G + dG with |dG| about R^2 eps), so the bound holds while trace(G^-1) stays below 1e10. (An
// estimate from a closed-form inverse is no bound: for three nearly equal rows it gave 1e8
// where the solve was wrong by 1e-2.) Where M passes 0.1 (kappa past about 4.5e10, where the
// error bound, about R^2 kappa eps <= 4e-4, is still under M / 100) the exact test alone
// decides; a cap of 1e-2 left 72 % of rvo2-circle-1e5's sets to it. So the
// first set that passes, and the bits of the answer, are the unscreened enumeration's
// (tests/projection_test.cpp compares them).
template <int R>
bool screened_out(const int* rows, int m, const double* gram, const double* res, double tol, double w0n,
                  const SmallRhs& bn) {
  using Mat = Eigen::Matrix<double, R, R>;
  using Col = Eigen::Matrix<double, R, 1>;
  Mat G;
  Col r;
  double scale = 1.0 + w0n;  // of the data: the residuals' rounding is eps times it
  for (int p = 0; p < R; ++p) {
    r(p) = res[rows[p]];
    scale = std::max(scale, 1.0 + w0n + std::abs(bn(rows[p])));
    for (int q = 0; q < R; ++q) G(p, q) = gram[rows[p] * m + rows[q]];
  }
  const Eigen::LLT<Mat> llt(G);
  if (llt.info() != Eigen::Success) return false;
  // trace(G^-1) = |L^-1|_F^2 bounds |G^-1|, so kappa <= |G| trace(G^-1) <= R trace(G^-1); the
  // columns y of L^-1 by forward substitution (Eigen's triangular matrix solve packs its
  // operands for a GEMM: 40 % of the screen's cost at these sizes)
  const Mat& L = llt.matrixLLT();  // lower triangle
  double trace_inv = 0.0;
  for (int c = 0; c < R; ++c) {
    double y[R];
    for (int i = c; i < R; ++i) {
      double t = i == c ? 1.0 : 0.0;
      for (int k = c; k < i; ++k) t -= L(i, k) * y[k];
      y[i] = t / L(i, i);
      trace_inv += y[i] * y[i];
    }
  }
  if (!(trace_inv < 1e10)) return false;
  const Col lambda = llt.solve(r);
  const double kappa = R * trace_inv;
  const double margin = std::max(1e-6, 1e4 * std::numeric_limits<double>::epsilon() * kappa);
  if (!(margin <= 1e-1) || !lambda.allFinite()) return false;
  const double big = lambda.cwiseAbs().maxCoeff();
  scale += big;
  if (lambda.minCoeff() < -tol * (1.0 + big) - margin * scale) return true;
  for (int k = 0; k < m; ++k) {  // a_k . x - b_k with x = w0 - sum_p lambda_p a_rows[p]
    double value = res[k];
    for (int p = 0; p < R; ++p) value -= lambda(p) * gram[k * m + rows[p]];
    const double slack = tol * (1.0 + std::abs(bn(k)) + w0n) + margin * (std::abs(res[k]) + R * scale);
    if (value > slack) return true;
  }
  return false;
}

bool screened(int r, const int* rows, int m, const double* gram, const double* res, double tol, double w0n,
              const SmallRhs& bn) {
  switch (r) {
    case 3: return screened_out<3>(rows, m, gram, res, tol, w0n, bn);
    case 4: return screened_out<4>(rows, m, gram, res, tol, w0n, bn);
    case 5: return screened_out<5>(rows, m, gram, res, tol, w0n, bn);
    case 6: return screened_out<6>(rows, m, gram, res, tol, w0n, bn);
    default: return false;
  }
}

}  // namespace

// Over 80 lines: the rows' scaling, the feasibility test and the search over active sets (one
// and two rows in closed form), one algorithm that reads best whole.
bool project_onto_polyhedron(const SmallVec& w0, const SmallRows& A, const SmallRhs& b, SmallVec& w,
                             double tol, bool screen) {
  // rows scaled to unit normals first: a barrier row's normal can be 1e9 times a clearance
  // row's, and one global scale would make the clearance row vanish in the tolerance and in
  // the rank test. A zero row is 0 <= b: dropped, or the set is empty.
  SmallRows An(A.rows(), A.cols());
  SmallRhs bn(A.rows());
  int m = 0;
  for (int k = 0; k < A.rows(); ++k) {
    const double nk = A.row(k).norm();
    if (nk == 0.0) {
      if (b(k) < 0.0) {
        w = w0;
        return false;
      }
      continue;
    }
    An.row(m) = A.row(k) / nk;
    bn(m++) = b(k) / nk;
  }
  An.conservativeResize(m, A.cols());
  bn.conservativeResize(m);
  // a row counts as met within tol, relative to the data of that row, in the unit of w
  const double w0n = w0.norm();
  auto met = [&](int k, double value) { return value <= tol * (1.0 + std::abs(bn(k)) + w0n); };
  auto feasible = [&](const SmallVec& x) {
    for (int k = 0; k < m; ++k)
      if (!met(k, An.row(k).dot(x) - bn(k))) return false;
    return true;
  };
  // each row's residual a_k . w0 - b_k and squared norm, once: w0's test, the multipliers of
  // every set of rows
  double res[kMaxRows], sq[kMaxRows];
  bool inside = true;
  for (int k = 0; k < m; ++k) {
    res[k] = An.row(k).dot(w0) - bn(k);
    sq[k] = An.row(k).squaredNorm();
    inside = inside && met(k, res[k]);
  }
  w = w0;
  if (inside) return true;
  // subsets by increasing size, so the smallest active set wins among equals; sizes 1 and 2
  // (nearly every call) in closed form, in the same order as the general loop below
  const int n = static_cast<int>(A.cols());
  auto accept = [&](const SmallVec& x) {
    if (!feasible(x)) return false;
    w = x;
    return true;
  };
  // one active row a (|a| = 1 up to rounding): w = w0 - lambda a, lambda = (a.w0 - b) / a.a
  for (int k = 0; k < m; ++k) {
    const double lambda = res[k] / sq[k];
    if (lambda < -tol * (1.0 + std::abs(lambda))) continue;
    if (accept(w0 - lambda * An.row(k).transpose())) return true;
  }
  // two active rows p < q (masks in increasing order): the 2 x 2 Gram system by Cramer's rule
  for (int q = 1; n >= 2 && q < m; ++q)
    for (int p = 0; p < q; ++p) {
      const double gpp = sq[p], gqq = sq[q], gpq = An.row(p).dot(An.row(q));
      // the second pivot of the Gram matrix: ~0 for (anti)parallel rows, which a single row covers
      const double big = std::max(gpp, gqq), second = std::min(gpp, gqq) - gpq * gpq / big;
      if (second <= 1e-12) continue;
      const double rp = res[p], rq = res[q];
      const double det = gpp * gqq - gpq * gpq;
      const double lp = (gqq * rp - gpq * rq) / det, lq = (gpp * rq - gpq * rp) / det;
      const double scale = 1.0 + std::max(std::abs(lp), std::abs(lq));
      if (lp < -tol * scale || lq < -tol * scale) continue;
      if (accept(w0 - lp * An.row(p).transpose() - lq * An.row(q).transpose())) return true;
    }
  double gram[kMaxRows * kMaxRows];  // for screened_out: a_p . a_q (the product commutes exactly)
  if (screen && std::min(m, n) >= 3)
    for (int p = 0; p < m; ++p)
      for (int q = p; q < m; ++q) gram[p * m + q] = gram[q * m + p] = An.row(p).dot(An.row(q));
  for (int size = 3; size <= std::min(m, n); ++size) {
    // the masks of `size` rows in increasing order, each from the last (Gosper: the lowest run
    // of ones moves up by one, the rest of it drops to the bottom), not all 2^m filtered
    for (std::uint32_t mask = (1u << size) - 1; mask < (1u << m); mask = next_of_same_size(mask)) {
      int rows[kMaxRows], r = 0;  // size <= n <= kMaxDim
      for (int k = 0; k < m; ++k)
        if (mask & (1u << k)) rows[r++] = k;
      if (screen && screened(r, rows, m, gram, res, tol, w0n, bn)) continue;
      SmallRows As(r, A.cols());
      SmallRhs bs(r);
      for (int q = 0; q < r; ++q) {
        As.row(q) = An.row(rows[q]);
        bs(q) = bn(rows[q]);
      }
      // w = w0 - As^T lambda with As w = bs:  (As As^T) lambda = As w0 - bs
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDim, kMaxDim> G = As * As.transpose();
      Eigen::LDLT<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDim, kMaxDim>> ldlt(G);
      if (ldlt.info() != Eigen::Success || ldlt.vectorD().cwiseAbs().minCoeff() <= 1e-12)
        continue;  // dependent rows: a smaller or other set covers it
      const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDim, 1> lambda = ldlt.solve(As * w0 - bs);
      if ((lambda.array() < -tol * (1.0 + lambda.cwiseAbs().maxCoeff())).any()) continue;
      const SmallVec x = w0 - As.transpose() * lambda;
      if (!feasible(x)) continue;
      w = x;
      return true;
    }
  }
  return false;
}

// Speed limit ||v|| <= limit[blk] for each agent (block of `dim` in w; a limit of 0 is none),
// the hard rows A w <= b kept: w0 = the smallest-norm point of the hard rows is feasible, w is
// feasible, so every point of the segment [w0, w] is; take the farthest one along it within
// the limits. If w0 itself is too fast, the hard rows cannot hold within the limit: w0 is
// scaled down and B may grow.
bool limit_speed(const SmallRows& A, const SmallRhs& b, SmallVec& w, int dim, const double* limit) {
  SmallVec zero = SmallVec::Zero(w.size()), w0(w.size());
  if (!project_onto_polyhedron(zero, A, b, w0)) w0 = zero;
  double s_max = 1.0;
  bool over = false;
  for (int blk = 0; blk < w.size() / dim; ++blk) {
    if (limit[blk] <= 0.0) continue;
    const SmallVec a = w0.segment(blk * dim, dim), d = w.segment(blk * dim, dim) - a;
    if (a.norm() > limit[blk]) {
      over = true;
      continue;
    }
    // largest s in [0, 1] with ||a + s d|| <= limit
    const double qa = d.squaredNorm(), qb = 2.0 * a.dot(d), qc = a.squaredNorm() - limit[blk] * limit[blk];
    if (qa > 0.0) s_max = std::min(s_max, (-qb + std::sqrt(std::max(0.0, qb * qb - 4 * qa * qc))) / (2 * qa));
  }
  w = w0 + std::clamp(s_max, 0.0, 1.0) * (w - w0);
  if (over) {
    for (int blk = 0; blk < w.size() / dim; ++blk) {
      auto seg = w.segment(blk * dim, dim);
      const double nrm = seg.norm();
      if (limit[blk] > 0.0 && nrm > limit[blk]) seg *= limit[blk] / nrm;
    }
  }
  return !over;
}

bool project_within_speed(const SmallVec& w0, const SmallRows& A, const SmallRhs& b, SmallVec& w, int dim,
                          const double* limit, int cuts) {
  const int blocks = static_cast<int>(w.size()) / dim;
  SmallRows Ac = A;
  SmallRhs bc = b;
  for (int round = 0; round < cuts; ++round) {
    int over = 0;
    for (int blk = 0; blk < blocks; ++blk)
      over += limit[blk] > 0.0 && w.segment(blk * dim, dim).norm() > limit[blk];
    if (over == 0) return true;
    if (Ac.rows() + over > kMaxRows) break;
    const Eigen::Index m = Ac.rows();
    Ac.conservativeResize(m + over, Eigen::NoChange);
    bc.conservativeResize(m + over);
    Eigen::Index k = m;
    for (int blk = 0; blk < blocks; ++blk) {
      const auto seg = w.segment(blk * dim, dim);
      const double nrm = seg.norm();
      if (!(limit[blk] > 0.0 && nrm > limit[blk])) continue;
      Ac.row(k).setZero();
      Ac.row(k).segment(blk * dim, dim) = (seg / nrm).transpose();
      bc(k++) = limit[blk];
    }
    SmallVec next(w.size());
    if (!project_onto_polyhedron(w0, Ac, bc, next)) break;  // the cuts leave nothing: limit_speed decides
    w = next;
  }
  return limit_speed(A, b, w, dim, limit);
}

}  // namespace ftnav
