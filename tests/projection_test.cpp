// project_onto_polyhedron (src/controllers/projection.hpp) against an independent reference:
// Dykstra's alternating projections onto the half-spaces {a_k . w <= b_k}, run to convergence,
// which converges to the Euclidean projection onto their intersection. Random instances in 2..6
// unknowns with 1..12 rows, rows of very different scales (a regression: a global tolerance
// once hid a row whose normal was 1e9 times smaller than another's), empty sets, duplicate,
// parallel and zero rows, and degenerate vertices (more active rows than unknowns).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "solvers/projection.hpp"

namespace ftnav {
namespace {

// Dykstra's method for {A w <= b}: cycle over the rows, each time projecting (iterate + its
// correction) onto one half-space. Returns false if it did not settle within max_sweeps.
bool dykstra(const SmallVec& w0, const SmallRows& A, const SmallRhs& b, SmallVec& w,
             int max_sweeps = 400000) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(A.cols());
  Eigen::MatrixXd corr = Eigen::MatrixXd::Zero(n, m);
  Eigen::VectorXd x = w0;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    double change = 0.0;
    for (int k = 0; k < m; ++k) {
      const Eigen::VectorXd a = A.row(k).transpose();
      const double a2 = a.squaredNorm();
      const Eigen::VectorXd y = x + corr.col(k);
      const double over = a.dot(y) - b(k);
      const Eigen::VectorXd z = over > 0.0 ? Eigen::VectorXd(y - (over / a2) * a) : y;
      corr.col(k) = y - z;
      change = std::max(change, (z - x).norm());
      x = z;
    }
    if (change <= 1e-15 * (1.0 + x.norm())) {
      w = x;
      return true;
    }
  }
  w = x;
  return false;
}

// worst violation of a row, in the unit of w (rows taken as unit normals)
double worst_violation(const SmallRows& A, const SmallRhs& b, const SmallVec& w) {
  double worst = 0.0;
  for (int k = 0; k < A.rows(); ++k) {
    const double nk = A.row(k).norm();
    if (nk > 0.0) worst = std::max(worst, (A.row(k).dot(w) - b(k)) / nk);
  }
  return worst;
}

SmallVec gaussian_vec(int n, std::mt19937_64& rng, double scale = 1.0) {
  std::normal_distribution<double> g(0.0, scale);
  SmallVec v(n);
  for (int k = 0; k < n; ++k) v(k) = g(rng);
  return v;
}

// A feasible instance: rows through or beside an interior point p (about a third of them
// active at p), each row scaled by 10^s with s uniform in [-log_scale, log_scale].
struct Instance {
  SmallVec w0;
  SmallRows A;
  SmallRhs b;
};

Instance feasible_instance(int n, int m, double log_scale, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0), us(-log_scale, log_scale);
  Instance in{gaussian_vec(n, rng, 3.0), SmallRows(m, n), SmallRhs(m)};
  const SmallVec p = gaussian_vec(n, rng);
  for (int k = 0; k < m; ++k) {
    const SmallVec a = gaussian_vec(n, rng);
    const double slack = u01(rng) < 0.35 ? 0.0 : u01(rng);
    const double scale = std::pow(10.0, us(rng));
    in.A.row(k) = scale * a.transpose();
    in.b(k) = scale * (a.dot(p) + slack);
  }
  return in;
}

// Compares the projection with Dykstra's answer. Returns false if Dykstra did not converge
// (the instance is then not counted).
bool expect_matches_reference(const Instance& in, const char* what) {
  SmallVec w, ref;
  if (!dykstra(in.w0, in.A, in.b, ref)) return false;
  const bool ok = project_onto_polyhedron(in.w0, in.A, in.b, w);
  const double scale = 1.0 + in.w0.norm() + ref.norm();
  EXPECT_TRUE(ok) << what;
  if (!ok) return true;
  EXPECT_LE(worst_violation(in.A, in.b, w), 1e-9 * scale) << what;
  EXPECT_LE((w - ref).norm(), 1e-7 * scale) << what << "\nw   = " << w.transpose() << "\nref = " << ref.transpose();
  // the projection is the nearest feasible point: no farther from w0 than the reference
  EXPECT_LE((w - in.w0).norm(), (ref - in.w0).norm() + 1e-9 * scale) << what;
  return true;
}

TEST(Projection, RandomInstancesMatchDykstra) {
  std::mt19937_64 rng(20261213);
  int compared = 0, tried = 0, inside = 0;
  for (int n = 2; n <= 6; ++n)
    for (int m = 1; m <= 12; ++m)
      for (int rep = 0; rep < 6; ++rep) {
        const Instance in = feasible_instance(n, m, 0.0, rng);
        ++tried;
        inside += worst_violation(in.A, in.b, in.w0) <= 0.0;
        compared += expect_matches_reference(in, "unit-scale rows");
      }
  // the reference converged almost everywhere, and most w0 lay outside (the test projects)
  EXPECT_GE(compared, tried * 9 / 10);
  EXPECT_LE(inside, tried / 2);
}

TEST(Projection, RowsOfVeryDifferentScalesMatchDykstra) {
  std::mt19937_64 rng(7);
  int compared = 0, tried = 0;
  for (int n = 2; n <= 6; ++n)
    for (int m = 2; m <= 12; m += 2)
      for (int rep = 0; rep < 6; ++rep) {
        const Instance in = feasible_instance(n, m, 9.0, rng);  // row scales 1e-9 .. 1e9
        ++tried;
        compared += expect_matches_reference(in, "rows scaled 1e-9..1e9");
      }
  EXPECT_GE(compared, tried * 9 / 10);
}

// The screening of active sets of 3 to 6 rows (project_onto_polyhedron's `screen`) against
// the exact test of every set: the same return and the same bits of w, on instances made to
// sit at its thresholds: random rows of scales 1e-9..1e9, vertices with more active rows than
// unknowns moved by 1e-12..1e-3 (multipliers and slacks near zero), nearly dependent rows
// (copies turned by 1e-10..1e-2) and the shape of lbf's pair solve (4 unknowns: a clearance
// row (-u, u), crowd rows on one agent's half, barrier rows (g, h) and (h, g)).
bool same_bits(const SmallVec& a, const SmallVec& b) {
  if (a.size() != b.size()) return false;
  for (int k = 0; k < a.size(); ++k)
    if (std::memcmp(&a(k), &b(k), sizeof(double)) != 0) return false;
  return true;
}

void expect_screen_changes_nothing(const Instance& in, int& sets_of_three_or_more) {
  SmallVec fast, slow;
  const bool ok_fast = project_onto_polyhedron(in.w0, in.A, in.b, fast);
  const bool ok_slow = project_onto_polyhedron(in.w0, in.A, in.b, slow, 1e-9, false);
  EXPECT_EQ(ok_fast, ok_slow);
  EXPECT_TRUE(same_bits(fast, slow)) << "screened " << fast.transpose() << "\nexact    " << slow.transpose();
  // counts the instances whose answer is not w0, a row's or a pair's projection: the screen ran
  if (ok_slow && in.A.cols() >= 3 && in.A.rows() >= 3 && worst_violation(in.A, in.b, in.w0) > 0.0) {
    int tight = 0;
    for (int k = 0; k < in.A.rows(); ++k)
      tight += std::abs(in.A.row(k).dot(slow) - in.b(k)) <= 1e-9 * (1.0 + std::abs(in.b(k))) * in.A.row(k).norm();
    sets_of_three_or_more += tight >= 3;
  }
}

TEST(Projection, ScreeningActiveSetsChangesNoBit) {
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> u01(0.0, 1.0), ulog(-12.0, -2.0);
  int sets_of_three_or_more = 0;
  for (int rep = 0; rep < 400; ++rep)
    for (int n = 3; n <= 6; ++n) {
      const int m = 3 + static_cast<int>(rng() % 10);
      SCOPED_TRACE(testing::Message() << "rep " << rep << " n " << n << " m " << m);
      expect_screen_changes_nothing(feasible_instance(n, m, rep % 2 ? 9.0 : 0.0, rng), sets_of_three_or_more);
      // a vertex p where every row is active, moved by a tiny amount per row
      Instance v{SmallVec(n), SmallRows(m, n), SmallRhs(m)};
      const SmallVec p = gaussian_vec(n, rng);
      v.w0 = p;
      for (int k = 0; k < m; ++k) {
        SmallVec a = gaussian_vec(n, rng);
        if (k > 0 && u01(rng) < 0.3) {  // a near copy of the last row
          a = v.A.row(k - 1).transpose() + std::pow(10.0, ulog(rng)) * gaussian_vec(n, rng);
        }
        v.A.row(k) = a.transpose();
        v.b(k) = a.dot(p) + (u01(rng) < 0.5 ? 0.0 : std::pow(10.0, ulog(rng)) * (u01(rng) - 0.5));
        v.w0 += (u01(rng) < 0.2 ? std::pow(10.0, ulog(rng)) : u01(rng)) * a;
      }
      expect_screen_changes_nothing(v, sets_of_three_or_more);
    }
  for (int rep = 0; rep < 2000; ++rep) {  // lbf's pair solve in 2D
    const SmallVec u = gaussian_vec(2, rng).normalized(), g_i = gaussian_vec(2, rng), h_i = gaussian_vec(2, rng),
                   g_j = gaussian_vec(2, rng), h_j = gaussian_vec(2, rng);
    const int crowd = static_cast<int>(rng() % 4);
    Instance pr{gaussian_vec(4, rng, 5.0), SmallRows::Zero(3 + crowd, 4), SmallRhs(3 + crowd)};
    pr.A.row(0) << -u.transpose(), u.transpose();
    pr.b(0) = u01(rng) - 0.2;
    for (int q = 0; q < crowd; ++q) {
      const SmallVec c = gaussian_vec(2, rng).normalized();
      if (q % 2) pr.A.row(1 + q) << c.transpose(), 0.0, 0.0; else pr.A.row(1 + q) << 0.0, 0.0, c.transpose();
      pr.b(1 + q) = u01(rng);
    }
    pr.A.row(1 + crowd) << g_i.transpose(), h_i.transpose();
    pr.A.row(2 + crowd) << h_j.transpose(), g_j.transpose();
    pr.b(1 + crowd) = -u01(rng);
    pr.b(2 + crowd) = u01(rng) < 0.5 ? 0.0 : -u01(rng);
    expect_screen_changes_nothing(pr, sets_of_three_or_more);
  }
  // not vacuous: many answers lie on three or more rows, where the screen acts
  EXPECT_GE(sets_of_three_or_more, 300);
}

// Regression: one row's normal is 1e9 times the other's. With one tolerance for all rows the
// small row's violation (1e-3 here) vanished in it; the answer must still meet the small row.
TEST(Projection, SmallRowBesideHugeRowIsNotIgnored) {
  for (int n = 2; n <= 6; ++n) {
    SCOPED_TRACE(n);
    SmallRows A = SmallRows::Zero(2, n);
    SmallRhs b(2);
    A(0, 0) = 1e9;  // x_0 <= 1, as a row of scale 1e9 (a barrier row near d_c)
    b(0) = 1e9;
    A(1, 1) = 1.0;  // x_1 <= 0, unit scale (a clearance row)
    b(1) = 0.0;
    SmallVec w0 = SmallVec::Zero(n), w;
    w0(0) = 2.0;
    w0(1) = 1e-3;
    for (int k = 2; k < n; ++k) w0(k) = 0.5 * k;
    ASSERT_TRUE(project_onto_polyhedron(w0, A, b, w));
    SmallVec expect = w0;
    expect(0) = 1.0;
    expect(1) = 0.0;
    EXPECT_LE((w - expect).norm(), 1e-12) << w.transpose();
    // the same with the roles of the scales swapped, and with 1e-9 instead of 1e9
    for (double s : {1e-9, 1e9}) {
      SmallRows A2 = A;
      SmallRhs b2 = b;
      A2.row(0) *= s / 1e9;
      b2(0) *= s / 1e9;
      ASSERT_TRUE(project_onto_polyhedron(w0, A2, b2, w));
      EXPECT_LE((w - expect).norm(), 1e-12) << "scale " << s << ": " << w.transpose();
    }
  }
}

TEST(Projection, FeasiblePointIsReturnedUnchanged) {
  std::mt19937_64 rng(3);
  int checked = 0;
  for (int rep = 0; rep < 300; ++rep) {
    Instance in = feasible_instance(2 + rep % 5, 1 + rep % 12, 4.0, rng);
    if (worst_violation(in.A, in.b, in.w0) > 0.0) continue;
    ++checked;
    SmallVec w;
    ASSERT_TRUE(project_onto_polyhedron(in.w0, in.A, in.b, w));
    EXPECT_EQ(w, in.w0);
  }
  EXPECT_GT(checked, 10);
}

// Empty sets by Farkas' lemma: rows with sum_k lambda_k a_k = 0 (lambda > 0) and
// sum_k lambda_k b_k < 0 admit no w. The answer is false, and w is left at w0.
TEST(Projection, EmptySetsReturnFalse) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.2, 2.0), us(-6.0, 6.0);
  for (int n = 2; n <= 6; ++n)
    for (int m = 2; m <= 12; ++m)
      for (int rep = 0; rep < 3; ++rep) {
        SCOPED_TRACE(testing::Message() << "n " << n << " m " << m << " rep " << rep);
        SmallRows A(m, n);
        SmallRhs b(m);
        SmallVec combo = SmallVec::Zero(n);
        double lb = 0.0;
        std::vector<double> lambda(m);
        for (int k = 0; k < m; ++k) lambda[k] = u(rng);
        for (int k = 0; k + 1 < m; ++k) {
          A.row(k) = gaussian_vec(n, rng).transpose();
          b(k) = gaussian_vec(1, rng)(0);
          combo += lambda[k] * A.row(k).transpose();
          lb += lambda[k] * b(k);
        }
        // the last row closes the combination: lambda_m a_m = -combo, lambda . b = -1
        A.row(m - 1) = (-combo / lambda[m - 1]).transpose();
        b(m - 1) = (-1.0 - lb) / lambda[m - 1];
        if (A.row(m - 1).norm() < 1e-3) continue;  // m = 2 is two opposite rows: fine; skip degenerate
        // random row scales do not change the set
        for (int k = 0; k < m; ++k) {
          const double s = std::pow(10.0, us(rng));
          A.row(k) *= s;
          b(k) *= s;
        }
        const SmallVec w0 = gaussian_vec(n, rng);
        SmallVec w = SmallVec::Constant(n, 42.0);
        EXPECT_FALSE(project_onto_polyhedron(w0, A, b, w));
        EXPECT_EQ(w, w0);
      }
}

TEST(Projection, ZeroRows) {
  SmallRows A = SmallRows::Zero(2, 2);
  SmallRhs b(2);
  A(0, 0) = 1.0;  // x <= 1
  b(0) = 1.0;
  b(1) = 0.5;  // 0 . w <= 0.5: always true, dropped
  const SmallVec w0 = SmallVec::Constant(2, 3.0);
  SmallVec w;
  ASSERT_TRUE(project_onto_polyhedron(w0, A, b, w));
  EXPECT_NEAR(w(0), 1.0, 1e-15);
  EXPECT_NEAR(w(1), 3.0, 1e-15);
  b(1) = -0.5;  // 0 . w <= -0.5: never
  EXPECT_FALSE(project_onto_polyhedron(w0, A, b, w));
  EXPECT_EQ(w, w0);
  b(1) = 0.0;  // 0 <= 0: true
  ASSERT_TRUE(project_onto_polyhedron(w0, A, b, w));
  EXPECT_NEAR(w(0), 1.0, 1e-15);
}

// Duplicate rows, the same row scaled, and parallel rows: dependent active sets must be
// skipped without losing the answer.
TEST(Projection, DuplicateAndParallelRowsMatchDykstra) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0), us(-8.0, 8.0);
  int compared = 0, tried = 0;
  for (int n = 2; n <= 6; ++n)
    for (int m = 2; m <= 12; ++m)
      for (int rep = 0; rep < 4; ++rep) {
        Instance in = feasible_instance(n, m, 0.0, rng);
        // rows k >= 1 copy an earlier row with probability 1/2: exactly, scaled, or shifted
        for (int k = 1; k < m; ++k) {
          if (u01(rng) < 0.5) continue;
          const int src = static_cast<int>(u01(rng) * k);
          const double s = u01(rng) < 0.5 ? 1.0 : std::pow(10.0, us(rng));
          in.A.row(k) = s * in.A.row(src);
          in.b(k) = s * in.b(src) + (u01(rng) < 0.5 ? 0.0 : s * u01(rng));
        }
        ++tried;
        compared += expect_matches_reference(in, "duplicate rows");
      }
  EXPECT_GE(compared, tried * 9 / 10);
}

// A vertex where more rows are active than there are unknowns, with w0 in its normal cone:
// the answer is the vertex itself.
TEST(Projection, DegenerateVertexWithMoreActiveRowsThanUnknowns) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  for (int n = 2; n <= 6; ++n)
    for (int extra = 1; extra <= 12 - n; ++extra)
      for (int rep = 0; rep < 3; ++rep) {
        SCOPED_TRACE(testing::Message() << "n " << n << " rows " << n + extra);
        const int m = n + extra;
        const SmallVec p = gaussian_vec(n, rng);
        SmallRows A(m, n);
        SmallRhs b(m);
        SmallVec w0 = p;
        for (int k = 0; k < m; ++k) {
          const SmallVec a = gaussian_vec(n, rng);
          A.row(k) = a.transpose();
          b(k) = a.dot(p);  // every row active at p
          w0 += u(rng) * a;  // w0 - p in the cone of the normals
        }
        SmallVec w;
        ASSERT_TRUE(project_onto_polyhedron(w0, A, b, w));
        EXPECT_LE((w - p).norm(), 1e-9 * (1.0 + w0.norm())) << w.transpose() << " vs " << p.transpose();
      }
}

// Nearly parallel rows (a narrow wedge): the vertex is found, or a point within the stated
// tolerance of both rows and of the true answer.
TEST(Projection, NarrowWedgeMatchesClosedForm) {
  for (double theta : {1e-2, 1e-4, 1e-6, 1e-8}) {
    SCOPED_TRACE(theta);
    // rows (cos t, +-sin t) . w <= 0: the wedge x <= -|y| tan t; w0 = (1, 0) projects to 0
    SmallRows A(2, 2);
    A << std::cos(theta), std::sin(theta), std::cos(theta), -std::sin(theta);
    SmallRhs b = SmallRhs::Zero(2);
    SmallVec w0(2), w;
    w0 << 1.0, 0.0;
    ASSERT_TRUE(project_onto_polyhedron(w0, A, b, w));
    EXPECT_LE(w.norm(), 1e-6) << w.transpose();
    EXPECT_LE(worst_violation(A, b, w), 3e-9);
  }
}

}  // namespace
}  // namespace ftnav
