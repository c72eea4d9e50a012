// Euclidean projection onto a small polyhedron: min ||w - w0||^2 s.t. a_k . w <= b_k, by
// enumerating active sets of at most n linearly independent rows (at most kMaxRows constraints
// in n <= kMaxDim unknowns; an optimal active set of independent rows always exists). The
// projection is unique, so the first active set whose KKT conditions hold (multipliers >= 0,
// every constraint satisfied) is the answer. Exact, deterministic and allocation-free: used
// where there are 1-3 constraints per agent or pair.
#pragma once

#include <Eigen/Dense>
#include <cstdint>

namespace ftnav {

constexpr int kMaxDim = 6, kMaxRows = 12;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDim, 1>;
using SmallRows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxDim>;
using SmallRhs = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;

/// Projects w0 onto {w : A w <= b}. Returns false if no active set satisfies the KKT
/// conditions (the set is empty, up to the tolerance), leaving w = w0. `screen` false tests
/// every active set of 3 or more rows exactly, without first screening out those that must fail:
/// the same result, bit for bit, only slower (the tests compare the two).
bool project_onto_polyhedron(const SmallVec& w0, const SmallRows& A, const SmallRhs& b, SmallVec& w,
                             double tol = 1e-9, bool screen = true);

/// Speed limits ||w_blk|| <= limit[blk] for each block of `dim` entries of w (limit 0: none),
/// the rows A w <= b kept: w0, the smallest-norm point of the rows, and w are feasible, so every
/// point of [w0, w] is; w becomes the farthest one along it within the limits. Returns false
/// if w0 itself is too fast (the rows cannot hold within the limits): w0 is then scaled down
/// per block and a row may be broken (lbf counts it as barrier_relaxed).
bool limit_speed(const SmallRows& A, const SmallRhs& b, SmallVec& w, int dim, const double* limit);

/// w, the projection of w0 onto A w <= b, brought within the speed limits (limit_speed's
/// blocks) as rows: while a block is too fast, the cut w_hat_blk . v_blk <= limit (its current
/// direction) joins the rows and w0 is projected again (at most `cuts` rounds, while there is
/// room for rows), so the result is the projection onto the rows and the cuts, an outer
/// approximation of the ball that each round tightens; limit_speed guards the end. Returns
/// false as limit_speed does: the rows cannot hold within the limits.
bool project_within_speed(const SmallVec& w0, const SmallRows& A, const SmallRhs& b, SmallVec& w, int dim,
                          const double* limit, int cuts = 2);

}  // namespace ftnav
