// A small dense QP: the Euclidean projection of u_nom onto a polyhedron,
//
//   minimise 1/2 ||u - u_nom||^2   subject to   A u <= b,      u in R^n, A (m x n),
//
// for few variables (n = 2 or 3 here; at most 6) and tens of constraints. The method is the
// dual active-set method of Goldfarb and Idnani ("A numerically stable dual method for solving
// strictly convex quadratic programs", Math. Programming 27, 1983) with Hessian G = I: it
// starts at the unconstrained minimiser u_nom and adds one violated constraint at a time,
// dropping active ones whose multiplier would turn negative, so every iterate is dual feasible
// and the objective grows at every full step. It ends in one of three ways:
//   - optimal: A u <= b within tolerance, with multipliers lambda >= 0 such that
//     u = u_nom - A^T lambda and lambda_i (a_i^T u - b_i) = 0 (the KKT conditions);
//   - infeasible: no u satisfies A u <= b, proven by a Farkas certificate y >= 0 with
//     A^T y = 0 and b^T y < 0 (returned in `lambda`), found when a violated constraint's
//     normal is a non-positive combination of the active normals;
//   - iteration_limit: a guard against cycling under round-off (never seen in the tests).
// The active normals are kept linearly independent (at most n of them) and are factored
// afresh (Householder QR) at each iteration: at n <= 3 that costs less than keeping
// Givens updates and cannot drift.
//
// Rows are scaled to unit norm internally, so b may span many orders of magnitude (a CBF
// bound gamma h^3 can be 1e14 far away). A zero row a_i = 0 is the constraint 0 <= b_i: it
// is dropped if b_i >= 0 and makes the problem infeasible (certificate y = e_i) otherwise.
// Tolerance: a constraint counts as met when a_i^T u - b_i <= tol (||a_i|| (1 + ||u||) + |b_i|)
// with tol = 1e-12, i.e. relative to the size of the terms of the unit-scaled row, so a far
// vertex (||u|| >> 1 behind nearly dependent rows) is not refused for its round-off.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace ftnav {

constexpr int kQpMaxVariables = 6;  ///< n <= this

struct SmallQpResult {
  enum class Status { optimal, infeasible, iteration_limit };
  Status status = Status::optimal;
  Eigen::VectorXd u;       ///< (n) the minimiser if optimal, else the last iterate
  Eigen::VectorXd lambda;  ///< (m) optimal: KKT multipliers >= 0 of A u <= b;
                           ///< infeasible: Farkas certificate y >= 0, A^T y = 0, b^T y < 0
  std::vector<int> active; ///< rows active at the end (linearly independent, at most n)
  int iterations = 0;      ///< constraints added or dropped
  bool optimal() const { return status == Status::optimal; }
};

/// The solver with its storage: solve() allocates nothing once it has seen the largest m
/// (a controller keeps one per thread). n <= kQpMaxVariables.
class SmallQp {
 public:
  using Status = SmallQpResult::Status;
  using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kQpMaxVariables, 1>;

  /// Solves min 1/2 ||u - u_nom||^2 s.t. A u <= b (A is m x n, b has m entries, m >= 0).
  Status solve(const Eigen::Ref<const Eigen::VectorXd>& u_nom, const Eigen::Ref<const Eigen::MatrixXd>& A,
               const Eigen::Ref<const Eigen::VectorXd>& b);

  Status status() const { return status_; }
  bool optimal() const { return status_ == Status::optimal; }
  const Vector& u() const { return u_; }  ///< as SmallQpResult::u
  /// (m) as SmallQpResult::lambda
  Eigen::Map<const Eigen::VectorXd> lambda() const {
    return {lambda_.data(), static_cast<Eigen::Index>(lambda_.size())};
  }
  const std::vector<int>& active() const { return active_; }
  int iterations() const { return iterations_; }

 private:
  Status status_ = Status::optimal;
  Vector u_;
  std::vector<double> lambda_;
  std::vector<int> active_;  ///< the active set W
  int iterations_ = 0;
  std::vector<double> rows_;  ///< (m x n, row-major) unit-scaled rows
  std::vector<double> bs_, norm_;
  std::vector<char> is_active_;
};

/// The same, returning a result of its own (for tests and one-off calls).
SmallQpResult solve_small_qp(const Eigen::Ref<const Eigen::VectorXd>& u_nom,
                             const Eigen::Ref<const Eigen::MatrixXd>& A,
                             const Eigen::Ref<const Eigen::VectorXd>& b);

}  // namespace ftnav
