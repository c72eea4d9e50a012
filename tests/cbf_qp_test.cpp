// small_qp (Goldfarb-Idnani) against an exhaustive active-set enumeration, and the cbf-qp
// controller: its certificate rows at the solution on random states, runs on circle-8, a
// two-agent head-on case, and 3D.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iostream>
#include <optional>

#include "solvers/small_qp.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/controller.hpp"
#include "ftnav/error.hpp"
#include "ftnav/generators.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "controller_test_util.hpp"

namespace ftnav {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// --- the reference: every active set of at most n linearly independent rows -------------------
//
// A strictly convex QP that is feasible has a unique minimiser with KKT multipliers supported on
// at most n linearly independent rows (Caratheodory). For each such subset S the candidate is the
// projection of u_nom onto {A_S u = b_S}: lambda_S = (A_S A_S^T)^-1 (A_S u_nom - b_S),
// u = u_nom - A_S^T lambda_S; it is the minimiser iff lambda_S >= 0 and A u <= b. No candidate
// at all means the problem is infeasible.
std::optional<VectorXd> enumerate_minimiser(const VectorXd& u_nom, const MatrixXd& A, const VectorXd& b) {
  const int n = static_cast<int>(u_nom.size()), m = static_cast<int>(A.rows());
  std::optional<VectorXd> best;
  double best_f = std::numeric_limits<double>::infinity();
  std::vector<int> S;
  auto try_subset = [&] {
    const int q = static_cast<int>(S.size());
    MatrixXd AS(q, n);
    VectorXd bS(q);
    for (int k = 0; k < q; ++k) {  // unit rows: the rank test then measures angles
      const double norm = A.row(S[k]).norm();
      if (norm == 0.0) return;
      AS.row(k) = A.row(S[k]) / norm;
      bS[k] = b[S[k]] / norm;
    }
    // the projection onto {A_S u = b_S} through A_S^T = Q R (A_S A_S^T = R^T R), not the normal
    // equations: they square the condition number, and a vertex behind nearly dependent rows
    // (cond ~ 5e4) then lands 4e-3 m/s off (n 3 seed 328 below, checked in exact arithmetic)
    VectorXd u = u_nom;
    if (q > 0) {
      if (Eigen::JacobiSVD<MatrixXd>(AS).singularValues().minCoeff() < 1e-6) return;
      const Eigen::HouseholderQR<MatrixXd> qr(AS.transpose());
      const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(n, q);
      const auto R = qr.matrixQR().topLeftCorner(q, q).triangularView<Eigen::Upper>();
      const VectorXd w = R.transpose().solve(AS * u_nom - bS);
      const VectorXd lambda = R.solve(w);
      if (lambda.minCoeff() < -1e-9 * (1.0 + lambda.cwiseAbs().maxCoeff())) return;
      u = u_nom - Q * w;
    }
    // feasibility relative to the size of the terms of a_i^T u - b_i: a vertex far from the origin
    // (||u|| ~ 4e4 behind nearly dependent rows, cond ~ 5e4, as in n 3 seed 328 of the test
    // below, checked feasible in exact rational arithmetic) has round-off ~ eps cond ||a_i|| ||u||,
    // which a tolerance in units of b alone rejects, so the enumeration then wrongly found nothing.
    for (int i = 0; i < m; ++i)
      if (A.row(i).dot(u) - b[i] > 1e-9 * (1.0 + std::abs(b[i]) + A.row(i).norm() * u.norm())) return;
    const double f = 0.5 * (u - u_nom).squaredNorm();
    if (f < best_f) {
      best_f = f;
      best = u;
    }
  };
  auto visit = [&](auto&& self, int from) -> void {
    try_subset();
    if (static_cast<int>(S.size()) == n) return;
    for (int i = from; i < m; ++i) {
      S.push_back(i);
      self(self, i + 1);
      S.pop_back();
    }
  };
  visit(visit, 0);
  return best;
}

// --- a second reference: Hildreth's dual coordinate ascent ------------------------------------
//
// The dual of min 1/2 ||u - u_nom||^2 s.t. A u <= b is max_{lambda >= 0} of
// -1/2 ||A^T lambda||^2 + lambda^T (A u_nom - b), with u = u_nom - A^T lambda. Hildreth (1957)
// maximises it one multiplier at a time, exactly: lambda_i <- max(0, lambda_i + (a_i^T u - b_i)
// / ||a_i||^2). For a feasible problem u converges to the minimiser (linearly); it shares
// nothing with the active-set solver but the problem. Stops when no row is violated by more
// than tol and every row with lambda_i > 0 is tight within tol, or after max_sweeps.
VectorXd hildreth_projection(const VectorXd& u_nom, const MatrixXd& A, const VectorXd& b, double tol,
                             int max_sweeps = 200000) {
  const Eigen::Index m = A.rows();
  VectorXd lambda = VectorXd::Zero(m), u = u_nom;
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    double worst = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) {
      const double a2 = A.row(i).squaredNorm();
      if (a2 == 0.0) continue;
      const double residual = (A.row(i).dot(u) - b[i]) / std::sqrt(a2);  // [m/s], > 0: violated
      if (residual > 0.0 || lambda[i] > 0.0) worst = std::max(worst, std::abs(residual));
      const double next = std::max(0.0, lambda[i] + residual / std::sqrt(a2));
      u -= (next - lambda[i]) * A.row(i).transpose();
      lambda[i] = next;
    }
    if (worst <= tol) break;
  }
  return u;
}

VectorXd random_vector(Random& rng, int n, double scale) {
  VectorXd v(n);
  for (int k = 0; k < n; ++k) v[k] = scale * (2.0 * rng.uniform() - 1.0);
  return v;
}

// KKT conditions of min 1/2 ||u - u_nom||^2 s.t. A u <= b at (u, lambda).
void expect_kkt(const VectorXd& u_nom, const MatrixXd& A, const VectorXd& b, const SmallQpResult& r,
                const std::string& where) {
  // tolerances relative to the unit-scaled rows a_i / ||a_i|| and their multipliers lambda_i ||a_i||
  const double scale = 1.0 + u_nom.norm();
  ASSERT_EQ(r.lambda.size(), A.rows()) << where;
  EXPECT_GE(r.lambda.minCoeff(), 0.0) << where;  // dual feasibility
  double force = 0.0;
  for (Eigen::Index i = 0; i < A.rows(); ++i) force += r.lambda[i] * A.row(i).norm();
  EXPECT_LE((r.u - u_nom + A.transpose() * r.lambda).norm(), 1e-9 * (scale + force)) << where;  // stationarity
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const double norm = A.row(i).norm(), slack = (A.row(i).dot(r.u) - b[i]) / norm;
    const double tol = 1e-9 * (scale + r.u.norm() + std::abs(b[i]) / norm);
    EXPECT_LE(slack, tol) << where << " row " << i;  // primal feasibility
    if (r.lambda[i] * norm > 1e-9 * scale) {
      EXPECT_GE(slack, -tol) << where << " row " << i;  // complementarity: a row that pushes is tight
    }
  }
}

// feasible by construction: u_f satisfies every row, some of them tightly (degenerate vertices)
TEST(SmallQp, MatchesEnumerationOnRandomFeasibleInstances) {
  int constrained = 0;
  for (int n = 2; n <= 3; ++n)
    for (std::uint64_t seed = 1; seed <= 400; ++seed) {
      Random rng(seed * 7919 + n);
      const int m = 1 + static_cast<int>(rng.uniform() * (n == 2 ? 40 : 24));
      const VectorXd u_f = random_vector(rng, n, 3.0);
      MatrixXd A(m, n);
      VectorXd b(m);
      for (int i = 0; i < m; ++i) {
        A.row(i) = random_vector(rng, n, std::pow(10.0, 4.0 * rng.uniform() - 2.0)).transpose();
        if (i > 0 && rng.uniform() < 0.1) A.row(i) = A.row(i - 1) * (0.5 + rng.uniform());  // parallel
        const double slack = rng.uniform() < 0.2 ? 0.0 : rng.uniform() * A.row(i).norm();
        b[i] = A.row(i).dot(u_f) + slack;
      }
      const VectorXd u_nom = random_vector(rng, n, 20.0);
      const std::string where = "n " + std::to_string(n) + " seed " + std::to_string(seed);
      const SmallQpResult r = solve_small_qp(u_nom, A, b);
      const auto ref = enumerate_minimiser(u_nom, A, b);
      ASSERT_TRUE(ref.has_value()) << where;
      ASSERT_TRUE(r.optimal()) << where;
      EXPECT_LE((r.u - *ref).norm(), 1e-8 * (1.0 + ref->norm())) << where;
      expect_kkt(u_nom, A, b, r, where);
      if (!r.active.empty()) ++constrained;
    }
  EXPECT_GT(constrained, 600);  // the instances do exercise the active set
}

// random rows and random bounds, feasible or not: the solver and the enumeration must agree
TEST(SmallQp, AgreesWithEnumerationOnFeasibility) {
  int infeasible = 0, feasible = 0;
  for (int n = 2; n <= 3; ++n)
    for (std::uint64_t seed = 1; seed <= 400; ++seed) {
      Random rng(seed * 104729 + n);
      const int m = 2 + static_cast<int>(rng.uniform() * (n == 2 ? 14 : 10));
      MatrixXd A(m, n);
      VectorXd b(m);
      for (int i = 0; i < m; ++i) {
        A.row(i) = random_vector(rng, n, 1.0).transpose();
        b[i] = 2.0 * rng.uniform() - 1.4;  // often negative: 0 is often infeasible
      }
      const VectorXd u_nom = random_vector(rng, n, 5.0);
      const std::string where = "n " + std::to_string(n) + " seed " + std::to_string(seed);
      const SmallQpResult r = solve_small_qp(u_nom, A, b);
      const auto ref = enumerate_minimiser(u_nom, A, b);
      if (!ref) {
        ++infeasible;
        ASSERT_EQ(r.status, SmallQpResult::Status::infeasible) << where;
        // Farkas certificate: y >= 0, A^T y = 0, b^T y < 0
        const VectorXd& y = r.lambda;
        EXPECT_GE(y.minCoeff(), 0.0) << where;
        EXPECT_LE((A.transpose() * y).norm(), 1e-9 * y.norm() * A.norm()) << where;
        EXPECT_LT(b.dot(y), 0.0) << where;
      } else {
        ++feasible;
        ASSERT_TRUE(r.optimal()) << where;
        EXPECT_LE((r.u - *ref).norm(), 1e-8 * (1.0 + ref->norm())) << where;
        expect_kkt(u_nom, A, b, r, where);
      }
    }
  EXPECT_GT(infeasible, 50);
  EXPECT_GT(feasible, 50);
}

TEST(SmallQp, DetectsConstructedInfeasibility) {
  // u <= -1 and -u <= -1 (u >= 1) in the first coordinate
  MatrixXd A(2, 2);
  A << 1, 0, -1, 0;
  VectorXd b(2);
  b << -1, -1;
  const SmallQpResult r = solve_small_qp(VectorXd::Zero(2), A, b);
  EXPECT_EQ(r.status, SmallQpResult::Status::infeasible);
  // a zero row with a negative bound: 0 <= -1
  MatrixXd Z = MatrixXd::Zero(1, 3);
  VectorXd bz(1);
  bz << -1;
  EXPECT_EQ(solve_small_qp(VectorXd::Ones(3), Z, bz).status, SmallQpResult::Status::infeasible);
  bz << 1;
  const SmallQpResult z = solve_small_qp(VectorXd::Ones(3), Z, bz);
  ASSERT_TRUE(z.optimal());
  EXPECT_EQ(z.u, VectorXd::Ones(3));
  // no rows: the nominal itself
  const SmallQpResult none = solve_small_qp(VectorXd::Constant(2, 4.0), MatrixXd(0, 2), VectorXd(0));
  ASSERT_TRUE(none.optimal());
  EXPECT_EQ(none.u, VectorXd::Constant(2, 4.0));
}

// --- the controller -----------------------------------------------------------------------------

// A world of N kinetic agents at random positions (and a few static ones) for one compute().
struct World : test::Surroundings {
  Scenario scenario;
  State state;

  void index() { Surroundings::index(scenario, state); }
};

// N agents uniform in a box of edge `box` (so pairs closer than d_c occur when `allow_unsafe`),
// goals anywhere within 30 m, some agents arrived, 3 static agents.
World random_world(int dim, std::size_t n, std::uint64_t seed, double box, bool allow_unsafe) {
  Random rng(seed);
  World w;
  Scenario& s = w.scenario;
  s.dimension = dim;
  s.R = 100.0;
  s.params.dt = 1e-3;
  auto point = [&](double scale) {
    std::vector<double> p(dim);
    for (double& c : p) c = scale * (rng.uniform() - 0.5);
    return p;
  };
  auto far_enough = [&](const std::vector<double>& p, const std::vector<double>& set) {
    for (std::size_t k = 0; k + dim <= set.size(); k += dim) {
      double d2 = 0.0;
      for (int c = 0; c < dim; ++c) d2 += (p[c] - set[k + c]) * (p[c] - set[k + c]);
      if (d2 < s.params.d_c * s.params.d_c) return false;
    }
    return true;
  };
  std::vector<double> all;
  while (s.start.size() < n * dim) {
    const auto p = point(box);
    if (!allow_unsafe && !far_enough(p, all)) continue;
    s.start.insert(s.start.end(), p.begin(), p.end());
    all.insert(all.end(), p.begin(), p.end());
    const auto g = point(60.0);
    s.goal.insert(s.goal.end(), g.begin(), g.end());
  }
  while (s.static_radius.size() < 3) {
    const auto p = point(box);
    if (!allow_unsafe && !far_enough(p, all)) continue;
    s.static_position.insert(s.static_position.end(), p.begin(), p.end());
    all.insert(all.end(), p.begin(), p.end());
    s.static_radius.push_back(s.params.r);
    s.static_label.push_back("obstacle");
  }
  w.state.x = s.start;
  w.state.v.assign(n * dim, 0.0);
  w.state.arrived.assign(n, 0);
  w.state.target = s.goal;
  w.state.leg.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) w.state.arrived[i] = rng.uniform() < 0.15;
  w.index();
  return w;
}

// The rows the brief specifies, written out again here (not taken from the controller):
// -2 (x_i - x_j)^T u_i <= rho gamma h^3 (capped at h/dt for h >= 0), rho = 1/2 or 1.
struct Rows {
  MatrixXd A;
  VectorXd b;
  VectorXd u_nom;
};

Rows certificate_rows(const World& w, std::size_t i, double gamma, double max_speed, double sensing) {
  const Scenario& s = w.scenario;
  const int dim = s.dimension;
  const std::size_t n = s.N();
  auto pos = [&](std::size_t j) {
    return j < n ? VectorXd(Eigen::Map<const VectorXd>(&w.state.x[j * dim], dim))
                 : VectorXd(Eigen::Map<const VectorXd>(&s.static_position[(j - n) * dim], dim));
  };
  const VectorXd x_i = pos(i), tau = Eigen::Map<const VectorXd>(&s.goal[i * dim], dim);
  Rows r;
  r.u_nom = tau - x_i;  // k_nom = 1
  const double cap = std::min(max_speed, (tau - x_i).norm() / s.params.dt);
  if (r.u_nom.norm() > cap) r.u_nom *= cap / r.u_nom.norm();
  std::vector<std::pair<VectorXd, double>> rows;
  for (std::size_t j = 0; j < n + s.M(); ++j) {
    if (j == i) continue;
    const VectorXd dx = x_i - pos(j);
    if (dx.norm() > sensing) continue;
    const double h = dx.squaredNorm() - s.params.d_c * s.params.d_c;
    double beta = gamma * h * h * h;
    if (h >= 0.0) beta = std::min(beta, h / s.params.dt);
    const double rho = (j < n && !w.state.arrived[j]) ? 0.5 : 1.0;
    rows.push_back({-2.0 * dx, rho * beta});
  }
  r.A.resize(static_cast<Eigen::Index>(rows.size()), dim);
  r.b.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    r.A.row(static_cast<Eigen::Index>(k)) = rows[k].first.transpose();
    r.b[static_cast<Eigen::Index>(k)] = rows[k].second;
  }
  return r;
}

std::vector<double> compute(World& w, const std::string& controller, ControlStats& stats) {
  auto c = make_controller(controller, w.scenario);
  std::vector<double> v(w.state.x.size(), 0.0);
  c->compute({w.scenario, w.state, w.nb, w.grid}, c->make_workspace(w.scenario).get(), v, stats);
  return v;
}

// From safe states the certificate alone decides (the speed limit cannot bind): the controller's
// velocity must be the enumeration's projection of u_nom onto the rows, to 1e-8.
TEST(CbfQp, SafeStatesGiveTheReferenceProjection) {
  int constrained = 0;
  for (int dim = 2; dim <= 3; ++dim)
    for (std::uint64_t seed = 1; seed <= 30; ++seed) {
      World w = random_world(dim, 12, seed, dim == 2 ? 14.0 : 9.0, false);
      ControlStats stats;
      const auto v = compute(w, "cbf-qp", stats);
      EXPECT_EQ(stats.infeasible_events, 0);
      for (std::size_t i = 0; i < w.scenario.N(); ++i) {
        const std::string where = "dim " + std::to_string(dim) + " seed " + std::to_string(seed) + " agent " + std::to_string(i);
        const VectorXd u = Eigen::Map<const VectorXd>(&v[i * dim], dim);
        if (w.state.arrived[i]) {
          EXPECT_EQ(u.norm(), 0.0) << where;
          continue;
        }
        const Rows r = certificate_rows(w, i, 100.0, 5.0, 10.0);
        for (Eigen::Index k = 0; k < r.A.rows(); ++k)
          EXPECT_LE(r.A.row(k).dot(u), r.b[k] + 1e-9 * (1.0 + std::abs(r.b[k])) * r.A.row(k).norm()) << where;
        EXPECT_LE(u.norm(), 5.0 * (1.0 + 1e-12)) << where;
        const auto ref = enumerate_minimiser(r.u_nom, r.A, r.b);
        ASSERT_TRUE(ref.has_value()) << where;
        EXPECT_LE((u - *ref).norm(), 1e-8 * (1.0 + ref->norm())) << where;
        const VectorXd dual = hildreth_projection(r.u_nom, r.A, r.b, 1e-12);
        EXPECT_LE((u - dual).norm(), 1e-7 * (1.0 + dual.norm())) << where;
        if (r.A.rows() > 0 && (u - r.u_nom).norm() > 1e-3) ++constrained;
      }
    }
  EXPECT_GT(constrained, 20);  // the certificate does change the nominal in these states
}

// Crowded states with pairs inside d_c: wherever no fallback was needed, every row holds and the
// speed limit holds; an agent in a safe neighbourhood is never infeasible.
TEST(CbfQp, RowsAndSpeedLimitHoldInCrowdedStates) {
  int unsafe_agents = 0, unlimited = 0;
  for (int dim = 2; dim <= 3; ++dim)
    for (std::uint64_t seed = 1; seed <= 40; ++seed) {
      World w = random_world(dim, 14, 1000 + seed, dim == 2 ? 8.0 : 6.0, true);
      const std::size_t n = w.scenario.N();
      for (std::size_t i = 0; i < n; ++i) {
        if (w.state.arrived[i]) continue;
        // solve agent i alone: the others arrived for this call, so its rows are all rho = 1
        World wi = w;
        ControlStats stats;
        std::fill(wi.state.arrived.begin(), wi.state.arrived.end(), 1);
        wi.state.arrived[i] = 0;
        const auto v = compute(wi, "cbf-qp", stats);
        const VectorXd u = Eigen::Map<const VectorXd>(&v[i * dim], dim);
        const Rows r = certificate_rows(wi, i, 100.0, 5.0, 10.0);
        const bool safe = r.b.size() == 0 || r.b.minCoeff() >= 0.0;
        if (!safe) ++unsafe_agents;
        const std::string where = "dim " + std::to_string(dim) + " seed " + std::to_string(seed) + " agent " + std::to_string(i);
        if (safe) {
          EXPECT_EQ(stats.infeasible_events, 0) << where;
        }
        if (stats.infeasible_events > 0) continue;
        for (Eigen::Index k = 0; k < r.A.rows(); ++k)
          EXPECT_LE(r.A.row(k).dot(u), r.b[k] + 1e-9 * (1.0 + std::abs(r.b[k])) * r.A.row(k).norm()) << where;
        EXPECT_LE(u.norm(), 5.0 * (1.0 + 1e-9)) << where;
        // where the certificate's own projection is within the speed limit, that is the answer
        const VectorXd dual = hildreth_projection(r.u_nom, r.A, r.b, 1e-11);
        bool dual_feasible = true;
        for (Eigen::Index k = 0; k < r.A.rows(); ++k)
          dual_feasible &= r.A.row(k).dot(dual) - r.b[k] <= 1e-9 * (1.0 + std::abs(r.b[k]) + r.A.row(k).norm() * dual.norm());
        if (dual_feasible && dual.norm() < 5.0 * (1.0 - 1e-6)) {
          ++unlimited;
          EXPECT_LE((u - dual).norm(), 1e-7 * (1.0 + dual.norm())) << where;
        }
      }
    }
  EXPECT_GT(unlimited, 20);
  EXPECT_GT(unsafe_agents, 20);  // the speed-polytope path is exercised
}

Summary run(const std::string& scenario_name, const std::string& controller, nlohmann::json edit = {}) {
  std::string source;
  nlohmann::json doc = load_document(scenario_name, source);
  if (!edit.is_null()) doc.merge_patch(edit);
  Scenario s = scenario_from_json(doc, source);
  Simulation sim(s, controller);
  sim.run(nullptr, 0);
  return sim.summary();
}

TEST(CbfQp, Circle8WithoutCollision) {
  const Summary s = run("circle-8", "cbf-qp");
  EXPECT_EQ(s.counters.collisions, 0);
  EXPECT_EQ(s.counters.safety_violations, 0);
  EXPECT_GE(s.min_distance, 2.0);
  EXPECT_EQ(s.control.infeasible_events, 0);
  EXPECT_TRUE(s.all_arrived);
  std::cout << "[ cbf-qp circle-8 ] arrived " << s.arrived << "/" << s.agents << ", min_distance "
            << s.min_distance << ", makespan " << s.makespan << " s, deadlocks "
            << s.control.deadlocks_detected << " detected, " << s.control.deadlocks_resolved << " resolved\n";
}

// Jammed rings: circle-16 and circle-32 stop in a ring of touching agents (every nominal
// balanced by the rows). The detours, at angles drawn anew at each detection, open them: all
// arrive, never closer than d_c. Before (one fixed 75-degree turn, each detour window judged
// as no progress) neither opened: 0/16 and 0/32 arrived in 60 s.
TEST(CbfQp, JammedRingsOpenWithoutCollision) {
  for (const char* name : {"circle-16", "circle-32"}) {
    const Summary s = run(name, "cbf-qp");
    EXPECT_EQ(s.counters.safety_violations, 0) << name;
    EXPECT_GE(s.min_distance, 2.0) << name;
    EXPECT_EQ(s.control.infeasible_events, 0) << name;
    EXPECT_TRUE(s.all_arrived) << name << ": " << s.arrived << "/" << s.agents;
    EXPECT_GT(s.control.deadlocks_detected, 0) << name;  // the ring did jam
    std::cout << "[ cbf-qp " << name << " ] arrived " << s.arrived << "/" << s.agents << ", makespan "
              << s.makespan << " s, min_distance " << s.min_distance << ", deadlocks "
              << s.control.deadlocks_detected << " detected, " << s.control.deadlocks_resolved << " resolved\n";
  }
  // without detours the ring stays jammed: the test above is about the detours
  const Summary plain = run("circle-16", "cbf-qp", {{"options", {{"deadlock_window", 0.0}}}, {"t_end", 20.0}});
  EXPECT_EQ(plain.arrived, 0u);
  EXPECT_EQ(plain.counters.safety_violations, 0);
}

// Two agents swapping along the x axis: exactly head on, or on parallel lines `offset` apart.
nlohmann::json head_on(double offset) {
  return {{"name", "head-on"},     {"dimension", 2},    {"R", 30.0}, {"r", 0.99}, {"d_c", 2.0},
          {"goal_tolerance", 1e-3}, {"dt", 1e-3},        {"t_end", 30.0},
          {"agents", {{{"start", {-10.0, 0.0}}, {"goal", {10.0, 0.0}}},
                      {{"start", {10.0, offset}}, {"goal", {-10.0, offset}}}}}};
}

Summary run_doc(const nlohmann::json& doc, const std::string& controller) {
  Scenario s = scenario_from_json(doc, "test");
  Simulation sim(s, controller);
  sim.run(nullptr, 0);
  return sim.summary();
}

TEST(CbfQp, HeadOnPairStaysSafe) {
  // exactly head on, without detours: the certificate only slows them (a deadlock, as the
  // method is known to have)
  nlohmann::json plain = head_on(0.0);
  plain["options"] = {{"deadlock_window", 0.0}};
  const Summary exact = run_doc(plain, "cbf-qp");
  EXPECT_EQ(exact.counters.safety_violations, 0);
  EXPECT_GE(exact.min_distance, 2.0);
  EXPECT_EQ(exact.arrived, 0u);
  EXPECT_EQ(exact.control.deadlocks_detected, 0);
  // with the default detours the deadlock is found and left, and both arrive, still safe
  const Summary detour = run_doc(head_on(0.0), "cbf-qp");
  EXPECT_EQ(detour.counters.safety_violations, 0);
  EXPECT_GE(detour.min_distance, 2.0);
  EXPECT_TRUE(detour.all_arrived);
  EXPECT_GE(detour.control.deadlocks_detected, 2);
  EXPECT_GE(detour.control.deadlocks_resolved, 2);
  // a small offset breaks the symmetry: they slide past each other and both arrive
  const Summary offset = run_doc(head_on(0.5), "cbf-qp");
  EXPECT_EQ(offset.counters.safety_violations, 0);
  EXPECT_GE(offset.min_distance, 2.0);
  EXPECT_TRUE(offset.all_arrived);
}

TEST(CbfQp, ThreeDimensionalSwapStaysSafe) {
  // six agents on the axes of a ball, each to the opposite point (exact symmetry broken by a tilt)
  nlohmann::json agents = nlohmann::json::array();
  for (int a = 0; a < 3; ++a)
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      std::vector<double> p(3, 0.0);
      p[a] = 12.0 * sgn;
      p[(a + 1) % 3] = 0.3 * sgn;
      agents.push_back({{"start", p}, {"goal", {-p[0], -p[1], -p[2]}}});
    }
  const nlohmann::json doc = {{"name", "swap-3d"}, {"dimension", 3}, {"R", 30.0}, {"r", 0.99},
                              {"d_c", 2.0},        {"dt", 1e-3},     {"t_end", 30.0}, {"agents", agents}};
  const Summary s = run_doc(doc, "cbf-qp");
  EXPECT_EQ(s.counters.safety_violations, 0);
  EXPECT_GE(s.min_distance, 2.0);
  std::cout << "[ cbf-qp swap-3d ] arrived " << s.arrived << "/" << s.agents << ", min_distance "
            << s.min_distance << "\n";
}

TEST(CbfQp, RejectsBadOptions) {
  std::string source;
  Scenario s = scenario_from_json(load_document("circle-8", source), source);
  s.options = {{"gamma", -1.0}};
  EXPECT_THROW(make_controller("cbf-qp", s), InputError);
  s.options = {{"discrete_guard", 3}};
  EXPECT_THROW(make_controller("cbf-qp", s), InputError);
  s.options = {{"gama", 1.0}};
  EXPECT_THROW(make_controller("cbf-qp", s), InputError);
  s.options = {{"detour_spread", 181.0}};
  EXPECT_THROW(make_controller("cbf-qp", s), InputError);
  s.options = {{"detour_angle", 80.0}, {"detour_spread", 0.0}};
  EXPECT_NO_THROW(make_controller("cbf-qp", s));
}

}  // namespace
}  // namespace ftnav
