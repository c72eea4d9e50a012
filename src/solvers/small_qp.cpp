// Goldfarb-Idnani dual active set for min 1/2 ||u - u_nom||^2 s.t. A u <= b (small_qp.hpp).
//
// Notation (rows scaled to unit norm): a_i^T u <= b_i, active set W with normals N (n x q),
// multipliers lambda_W >= 0, and the invariant u = u_nom - N lambda_W - lambda_p a_p with
// N^T u = b_W. Adding a violated constraint p moves along
//   z = (I - N (N^T N)^-1 N^T) a_p    (u <- u - t z: active rows stay tight)
//   r = (N^T N)^-1 N^T a_p            (lambda_W <- lambda_W - t r, lambda_p <- lambda_p + t)
// with t the smaller of the full step t2 = s_p / ||z||^2 (makes p tight, s_p = a_p^T u - b_p)
// and the partial step t1 = min_{r_j > 0} lambda_j / r_j (drops the active row j that would
// turn negative). z = 0 and r <= 0 proves infeasibility: a_p = N r, so y = (1 at p, -r on W)
// has A^T y = 0 and b^T y = b_p - a_p^T u = -s_p < 0.
#include "solvers/small_qp.hpp"

#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ftnav {

namespace {

constexpr double kFeasTol = 1e-12;  // relative constraint tolerance (small_qp.hpp)
constexpr double kDepTol = 1e-9;    // ||z|| below this: a_p depends on the active normals

using Vec = SmallQp::Vector;
using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kQpMaxVariables, kQpMaxVariables>;

// u and lambda_W from the active set alone: the projection of u_nom onto {N^T u = b_W}.
// N^T N = R^T R with N = Q R.
void project_on_active(const Vec& u_nom, const Mat& N, const Vec& b_W, Vec& u, Vec& lambda_W) {
  if (N.cols() == 0) {
    u = u_nom;
    lambda_W.resize(0);
    return;
  }
  const Eigen::HouseholderQR<Mat> qr(N);
  const auto R = qr.matrixQR().topLeftCorner(N.cols(), N.cols()).triangularView<Eigen::Upper>();
  Vec w = N.transpose() * u_nom - b_W;
  R.transpose().solveInPlace(w);
  R.solveInPlace(w);
  lambda_W = w.cwiseMax(0.0);
  u = u_nom - N * lambda_W;
}

}  // namespace

// Over 80 lines: Goldfarb and Idnani's dual active-set method, step by step as in their paper
// (add a violated row, take a full or partial step, drop a row), one loop that reads best whole.
SmallQp::Status SmallQp::solve(const Eigen::Ref<const Eigen::VectorXd>& u_nom_in,
                               const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b) {
  const Eigen::Index n = u_nom_in.size(), m = A.rows();
  if (n > kQpMaxVariables) throw std::invalid_argument("SmallQp: more than kQpMaxVariables unknowns");
  const Vec u_nom = u_nom_in;
  const auto sm = static_cast<std::size_t>(m);
  lambda_.assign(sm, 0.0);
  active_.clear();
  iterations_ = 0;
  u_ = u_nom;
  auto row = [&](Eigen::Index i) { return Eigen::Map<const Eigen::VectorXd>(&rows_[static_cast<std::size_t>(i * n)], n); };

  // scale rows to unit norm; a zero row is 0 <= b_i
  rows_.resize(sm * static_cast<std::size_t>(n));
  bs_.resize(sm);
  norm_.resize(sm);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double nrm = A.row(i).norm();
    norm_[i] = nrm;
    for (Eigen::Index k = 0; k < n; ++k) rows_[static_cast<std::size_t>(i * n + k)] = nrm == 0.0 ? 0.0 : A(i, k) / nrm;
    bs_[i] = nrm == 0.0 ? b[i] : b[i] / nrm;
    if (nrm == 0.0 && b[i] < 0.0) {
      lambda_[i] = 1.0;  // 0^T u <= b_i < 0
      return status_ = Status::infeasible;
    }
  }

  std::vector<int>& W = active_;  // active rows
  Vec lambda_W(0);               // their multipliers (scaled rows)
  Mat N(n, 0);                   // their normals as columns
  Vec u = u_nom;
  const int max_iterations = 100 + 20 * static_cast<int>(m + n);
  is_active_.assign(sm, 0);

  auto rebuild_N = [&] {
    N.resize(n, static_cast<Eigen::Index>(W.size()));
    for (std::size_t k = 0; k < W.size(); ++k) N.col(static_cast<Eigen::Index>(k)) = row(W[k]);
  };
  auto finish = [&](Status status) {
    status_ = status;
    u_ = u;
    if (status != Status::infeasible)
      for (std::size_t k = 0; k < W.size(); ++k) lambda_[W[k]] = lambda_W[static_cast<Eigen::Index>(k)] / norm_[W[k]];
    return status;
  };

  for (;;) {
    // step 1: the most violated inactive row (scaled residual), none: optimal
    int p = -1;
    double worst = 0.0;
    const double un = u.norm();
    for (Eigen::Index i = 0; i < m; ++i) {
      if (is_active_[static_cast<std::size_t>(i)] || norm_[i] == 0.0) continue;
      const double s = row(i).dot(u) - bs_[i];
      if (s > kFeasTol * (1.0 + std::abs(bs_[i]) + un) && s > worst) {
        worst = s;
        p = static_cast<int>(i);
      }
    }
    if (p < 0) return finish(Status::optimal);

    // step 2: raise lambda_p until p is tight, dropping active rows on the way (its value is not
    // kept: a full step refreshes the multipliers from the new active set)
    const Vec a_p = row(p);
    for (;;) {
      if (++iterations_ > max_iterations) return finish(Status::iteration_limit);
      const Eigen::Index q = N.cols();
      Vec z = a_p, r(q);
      if (q > 0) {
        const Eigen::HouseholderQR<Mat> qr(N);
        const Mat Q1 = qr.householderQ() * Mat::Identity(n, q);
        const Vec c = Q1.transpose() * a_p;
        z = a_p - Q1 * c;
        r = c;
        qr.matrixQR().topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r);
      }
      const bool dependent = z.norm() <= kDepTol;
      const double s_p = a_p.dot(u) - bs_[p];

      // partial step: the first active multiplier to reach 0
      double t1 = std::numeric_limits<double>::infinity();
      Eigen::Index k_drop = -1;
      for (Eigen::Index k = 0; k < q; ++k)
        if (r[k] > 0.0 && lambda_W[k] / r[k] < t1) {
          t1 = lambda_W[k] / r[k];
          k_drop = k;
        }
      const double t2 = dependent ? std::numeric_limits<double>::infinity() : s_p / z.squaredNorm();

      if (dependent && k_drop < 0) {
        // a_p = N r with r <= 0: Farkas certificate in the original row scaling
        for (Eigen::Index k = 0; k < q; ++k) lambda_[W[static_cast<std::size_t>(k)]] = -r[k] / norm_[W[static_cast<std::size_t>(k)]];
        lambda_[p] = 1.0 / norm_[p];
        return finish(Status::infeasible);
      }

      const double t = std::min(t1, t2);
      if (!dependent) u -= t * z;
      lambda_W -= t * r;

      if (t2 <= t1) {
        // full step: p joins the active set; refresh u and lambda_W exactly from it
        W.push_back(p);
        is_active_[static_cast<std::size_t>(p)] = 1;
        rebuild_N();
        Vec b_W(static_cast<Eigen::Index>(W.size()));
        for (std::size_t k = 0; k < W.size(); ++k) b_W[static_cast<Eigen::Index>(k)] = bs_[W[k]];
        project_on_active(u_nom, N, b_W, u, lambda_W);
        break;
      }
      // partial step: drop the active row whose multiplier reached 0, keep raising lambda_p
      is_active_[static_cast<std::size_t>(W[static_cast<std::size_t>(k_drop)])] = 0;
      W.erase(W.begin() + k_drop);
      for (Eigen::Index k = k_drop; k + 1 < lambda_W.size(); ++k) lambda_W[k] = lambda_W[k + 1];
      lambda_W.conservativeResize(lambda_W.size() - 1);
      lambda_W = lambda_W.cwiseMax(0.0);
      rebuild_N();
    }
  }
}

SmallQpResult solve_small_qp(const Eigen::Ref<const Eigen::VectorXd>& u_nom,
                             const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::VectorXd>& b) {
  SmallQp qp;
  SmallQpResult res;
  res.status = qp.solve(u_nom, A, b);
  res.u = qp.u();
  res.lambda = qp.lambda();
  res.active = qp.active();
  res.iterations = qp.iterations();
  return res;
}

}  // namespace ftnav
