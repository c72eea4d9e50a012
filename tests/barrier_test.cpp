// The barrier B_i and its gradients (include/ftnav/barrier.hpp) against finite differences,
// and the paper's Lemmas 2, 3 and 4 checked numerically (docs/theory.md, section 'Barrier B_i (eq. 4)' and Fact 2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "neighbors.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/barrier.hpp"
#include "ftnav/controller.hpp"
#include "ftnav/generators.hpp"

namespace ftnav {
namespace {

constexpr double kDc = 2.0;     // d_c [m], the paper's
constexpr double kEps = 1e4;    // eps, the paper's
constexpr double kAlpha = 1.0 / 3.0;
constexpr double kK1 = 10.0;

template <int D>
Vec<D> uniform_in_box(Random& rng, double half) {
  Vec<D> p;
  for (int k = 0; k < D; ++k) p[k] = half * (2.0 * rng.uniform() - 1.0);
  return p;
}

template <int D>
Vec<D> unit_vector(Random& rng) {
  for (;;) {
    const Vec<D> p = uniform_in_box<D>(rng, 1.0);
    const double n = p.norm();
    if (n > 0.1 && n <= 1.0) return p / n;
  }
}

// One random configuration: x_i, its goal tau, a neighbour x_j with clearance d - d_c
// log-uniform in [1e-3, 30] m (close calls as well as far neighbours).
template <int D>
struct Config {
  Vec<D> x, tau, x_j;
};

template <int D>
Config<D> random_config(Random& rng) {
  Config<D> c;
  c.x = uniform_in_box<D>(rng, 40.0);
  c.tau = uniform_in_box<D>(rng, 40.0);
  const double clearance = 1e-3 * std::pow(3e4, rng.uniform());
  c.x_j = c.x + (kDc + clearance) * unit_vector<D>(rng);
  return c;
}

// The size of the two terms of g (2 ||e|| / x0 and ||e||^2 / x0^2): the scale that rounding
// and finite-difference errors of g and h are measured against.
template <int D>
double gradient_scale(const BarrierTerms<D>& b) {
  return 2.0 * std::sqrt(b.e2) / b.x0 + b.e2 / (b.x0 * b.x0);
}

// Central difference of barrier_value along coordinate k of x_i (which = 0) or of x_j (which = 1).
template <int D>
double central_difference(const Config<D>& c, int which, int k, double step) {
  Config<D> p = c, m = c;
  (which == 0 ? p.x : p.x_j)[k] += step;
  (which == 0 ? m.x : m.x_j)[k] -= step;
  return (barrier_value<D>(p.x, p.tau, p.x_j, kDc, kEps) - barrier_value<D>(m.x, m.tau, m.x_j, kDc, kEps)) /
         (2.0 * step);
}

template <class T>
class BarrierTest : public ::testing::Test {};
using Dims = ::testing::Types<std::integral_constant<int, 2>, std::integral_constant<int, 3>>;
TYPED_TEST_SUITE(BarrierTest, Dims);

TYPED_TEST(BarrierTest, TermsAgreeWithBarrierValue) {
  constexpr int D = TypeParam::value;
  Random rng(11 + D);
  for (int n = 0; n < 1000; ++n) {
    const Config<D> c = random_config<D>(rng);
    const BarrierTerms<D> b = barrier_terms<D>(c.x, c.tau, c.x_j, kDc, kEps);
    const double B = barrier_value<D>(c.x, c.tau, c.x_j, kDc, kEps);
    ASSERT_NEAR(b.B, B, 1e-14 * B) << "state " << n;
    ASSERT_NEAR(b.x0, b.d - kDc + 1.0 / kEps, 1e-15 * b.d);
    ASSERT_NEAR(b.u.norm(), 1.0, 1e-15);
  }
}

TYPED_TEST(BarrierTest, GradientsMatchCentralDifferences) {
  constexpr int D = TypeParam::value;
  Random rng(100 + D);
  double worst = 0.0;  // largest error / scale seen
  for (int n = 0; n < 1000; ++n) {
    const Config<D> c = random_config<D>(rng);
    const BarrierTerms<D> b = barrier_terms<D>(c.x, c.tau, c.x_j, kDc, kEps);
    // step well inside the clearance (B is analytic for x0 > 0) and the distance to the goal
    const double step = 1e-4 * std::min({1.0, b.x0, std::sqrt(b.e2)});
    Vec<D> g_fd, h_fd;
    for (int k = 0; k < D; ++k) {
      g_fd[k] = central_difference<D>(c, 0, k, step);
      h_fd[k] = central_difference<D>(c, 1, k, step);
    }
    const double scale = gradient_scale(b);
    const double err = std::max((b.g - g_fd).norm(), (b.h - h_fd).norm()) / scale;
    worst = std::max(worst, err);
    ASSERT_LT((b.g - g_fd).norm(), 1e-6 * scale) << "state " << n << " g " << b.g.transpose()
                                                 << " fd " << g_fd.transpose();
    ASSERT_LT((b.h - h_fd).norm(), 1e-6 * scale) << "state " << n << " h " << b.h.transpose()
                                                 << " fd " << h_fd.transpose();
  }
  std::cout << "[ measured ] " << D << "D: max |grad - central difference| / scale = " << worst << "\n";
}

TYPED_TEST(BarrierTest, GradientsSumToTwoEOverX0) {
  constexpr int D = TypeParam::value;
  Random rng(200 + D);
  for (int n = 0; n < 1000; ++n) {
    const Config<D> c = random_config<D>(rng);
    const BarrierTerms<D> b = barrier_terms<D>(c.x, c.tau, c.x_j, kDc, kEps);
    const Vec<D> expected = 2.0 * (c.x - c.tau) / b.x0;
    ASSERT_LT((b.g + b.h - expected).norm(), 1e-14 * gradient_scale(b)) << "state " << n;
  }
}

// Lemma 2: with the neighbour's current velocity v_j, the paper's
//   v_i = -k1 ||g||^(alpha-1) g + gamma v_j,   gamma = 1 - 2 (e . v_j) / (x0 (g . v_j))
// gives dB/dt = g . v_i + h . v_j = -k1 ||g||^(alpha+1). Checked twice: with the analytic
// gradients, and by a central difference of B along (x_i + s v_i, x_j + s v_j).
TYPED_TEST(BarrierTest, Lemma2CompensationGivesTheFiniteTimeRate) {
  constexpr int D = TypeParam::value;
  Random rng(300 + D);
  const int states = 1000;
  int skipped = 0;
  double worst_analytic = 0.0, worst_fd = 0.0, worst_fd_rate = 0.0;
  for (int n = 0; n < states; ++n) {
    const Config<D> c = random_config<D>(rng);
    const Vec<D> v_j = 5.0 * rng.uniform() * unit_vector<D>(rng);  // [m/s], speed in [0, 5)
    const BarrierTerms<D> b = barrier_terms<D>(c.x, c.tau, c.x_j, kDc, kEps);
    const double gn = b.g.norm(), gv = b.g.dot(v_j);
    // gamma divides by g . v_j (docs/theory.md, Fact 1): leave out near-orthogonal states
    if (std::abs(gv) < 1e-3 * gn * v_j.norm()) {
      ++skipped;
      continue;
    }
    const double gamma = 1.0 - 2.0 * b.e.dot(v_j) / (b.x0 * gv);
    const Vec<D> v_i = -kK1 * std::pow(gn, kAlpha - 1.0) * b.g + gamma * v_j;
    const double rate = -kK1 * std::pow(gn, kAlpha + 1.0);  // -k1 ||g||^(alpha+1)

    // the terms that cancel, for the rounding scale
    const double scale = std::abs(rate) + std::abs(gamma * gv) + std::abs(b.h.dot(v_j));
    const double analytic = b.g.dot(v_i) + b.h.dot(v_j);
    worst_analytic = std::max(worst_analytic, std::abs(analytic - rate) / scale);
    ASSERT_NEAR(analytic, rate, 1e-12 * scale) << "state " << n << " gamma " << gamma;

    // dB/ds along the joint motion; the step keeps both agents well inside the clearance
    const double speed = v_i.norm() + v_j.norm();
    const double s = 1e-4 * std::min({1.0, b.x0, std::sqrt(b.e2)}) / std::max(speed, 1.0);
    const double Bp = barrier_value<D>(c.x + s * v_i, c.tau, c.x_j + s * v_j, kDc, kEps);
    const double Bm = barrier_value<D>(c.x - s * v_i, c.tau, c.x_j - s * v_j, kDc, kEps);
    const double fd = (Bp - Bm) / (2.0 * s);
    // scale of a directional difference: |g| |v_i| + |h| |v_j|
    const double fd_scale = gn * v_i.norm() + b.h.norm() * v_j.norm();
    worst_fd = std::max(worst_fd, std::abs(fd - rate) / fd_scale);
    worst_fd_rate = std::max(worst_fd_rate, std::abs(fd - rate) / std::abs(rate));
    ASSERT_NEAR(fd, rate, 1e-6 * std::abs(rate)) << "state " << n << " gamma " << gamma;
  }
  std::cout << "[ measured ] " << D << "D Lemma 2 on " << states << " states, " << skipped
            << " skipped (|g.v_j| < 1e-3 |g| |v_j|); max relative error: analytic " << worst_analytic
            << ", finite difference " << worst_fd << " (of |g||v_i| + |h||v_j|), " << worst_fd_rate
            << " (of k1 |g|^(alpha+1))\n";
  EXPECT_LT(skipped, states / 20);  // the skip rule must leave the test something to check
}

// The controller lbf-paper reads v_j from state.v (the velocity the neighbour applied): with
// that velocity set to the neighbour's current one, its output must meet Lemma 2 as well.
TYPED_TEST(BarrierTest, Lemma2HoldsForTheLbfPaperController) {
  constexpr int D = TypeParam::value;
  Random rng(400 + D);
  Scenario s;
  s.dimension = D;
  s.params.d_c = kDc;
  s.params.eps = kEps;
  s.params.alpha = kAlpha;
  s.params.k1 = kK1;
  std::unique_ptr<Controller> controller = make_controller("lbf-paper", s, "test");
  int checked = 0;
  for (int n = 0; n < 300; ++n) {
    const Config<D> c = random_config<D>(rng);
    const Vec<D> v_j = 5.0 * rng.uniform() * unit_vector<D>(rng);
    // agent 0 at x with goal tau, agent 1 (its only neighbour) at x_j moving with v_j
    s.start.assign(2 * D, 0.0);
    s.goal.assign(2 * D, 0.0);
    for (int k = 0; k < D; ++k) {
      s.start[k] = c.x[k];
      s.start[D + k] = c.x_j[k];
      s.goal[k] = c.tau[k];
      s.goal[D + k] = c.x_j[k] + 1.0;
    }
    State st;
    st.x = s.start;
    st.v.assign(2 * D, 0.0);
    for (int k = 0; k < D; ++k) st.v[D + k] = v_j[k];
    st.arrived.assign(2, 0);
    st.target = s.goal;
    st.leg.assign(2, 0);
    UniformGrid grid;
    grid.build(D, st.x, s.static_position);
    Neighborhood nb;
    nb.nearest = {1, 0};
    const double d = (c.x - c.x_j).norm();
    nb.distance = {d, d};
    std::vector<double> v(2 * D, 0.0);
    ControlStats stats;
    controller->compute({s, st, nb, grid}, controller->make_workspace(s).get(), v, stats);

    const BarrierTerms<D> b = barrier_terms<D>(c.x, c.tau, c.x_j, kDc, kEps);
    const double gn = b.g.norm(), gv = b.g.dot(v_j);
    if (std::abs(gv) < 1e-3 * gn * v_j.norm()) continue;
    const Vec<D> v_i = row<D>(v.data(), 0);
    const double rate = -kK1 * std::pow(gn, kAlpha + 1.0);
    const double gamma = 1.0 - 2.0 * b.e.dot(v_j) / (b.x0 * gv);
    const double scale = std::abs(rate) + std::abs(gamma * gv) + std::abs(b.h.dot(v_j));
    ASSERT_NEAR(b.g.dot(v_i) + b.h.dot(v_j), rate, 1e-10 * scale) << "state " << n;
    ++checked;
  }
  EXPECT_GT(checked, 250);
}

// Lemma 3: B <= eps ||x - tau||^2 wherever ||x - x_j|| >= d_c (x0 >= 1/eps there), with
// equality at d = d_c.
TYPED_TEST(BarrierTest, Lemma3BoundOutsideTheSafetyDistance) {
  constexpr int D = TypeParam::value;
  Random rng(500 + D);
  for (int n = 0; n < 2000; ++n) {
    const Vec<D> x = uniform_in_box<D>(rng, 40.0), tau = uniform_in_box<D>(rng, 40.0);
    const double e2 = (x - tau).squaredNorm();
    const double d = kDc + (n % 2 == 0 ? 1e-9 : 30.0) * rng.uniform();
    const Vec<D> x_j = x + d * unit_vector<D>(rng);
    ASSERT_LE(barrier_value<D>(x, tau, x_j, kDc, kEps), kEps * e2 * (1.0 + 1e-8)) << "state " << n;
    // at d = d_c (to rounding) the bound is attained
    const Vec<D> x_c = x + kDc * unit_vector<D>(rng);
    ASSERT_NEAR(barrier_value<D>(x, tau, x_c, kDc, kEps), kEps * e2, 1e-8 * kEps * e2) << "state " << n;
  }
}

// Lemma 4 (docs/theory.md, Fact 2): at the critical point g = 0 although x != tau, with ||e|| = 2 x0,
// straight behind the neighbour as seen from the goal.
TYPED_TEST(BarrierTest, Lemma4CriticalPointHasZeroGradient) {
  constexpr int D = TypeParam::value;
  Random rng(600 + D);
  for (int n = 0; n < 1000; ++n) {
    const Vec<D> tau = uniform_in_box<D>(rng, 40.0);
    const Vec<D> x_j = tau + (0.01 + 50.0 * rng.uniform()) * unit_vector<D>(rng);
    const Vec<D> x = lemma4_critical_point<D>(tau, x_j, kDc, kEps);
    const BarrierTerms<D> b = barrier_terms<D>(x, tau, x_j, kDc, kEps);
    const double en = std::sqrt(b.e2);
    ASSERT_GT(en, kDc) << "state " << n;                                       // x != tau
    ASSERT_LT(b.g.norm(), 1e-13 * gradient_scale(b)) << "state " << n;          // g = 0
    ASSERT_NEAR(en, 2.0 * b.x0, 1e-13 * en) << "state " << n;                   // ||e|| = 2 x0
    ASSERT_GT(b.d, kDc) << "state " << n;                                       // reachable
    // on the ray from tau through x_j, beyond x_j
    const Vec<D> w = (x_j - tau).normalized();
    ASSERT_LT((b.e - en * w).norm(), 1e-12 * en) << "state " << n;
    ASSERT_NEAR(en, (x_j - tau).norm() + b.d, 1e-12 * en) << "state " << n;
    ASSERT_NEAR(b.d, (x_j - tau).norm() + 2.0 * kDc - 2.0 / kEps, 1e-12 * en) << "state " << n;
    // and a real critical point: B is stationary there to second order
    const Vec<D> probe = 1e-4 * unit_vector<D>(rng);
    const double Bp = barrier_value<D>(x + probe, tau, x_j, kDc, kEps);
    const double Bm = barrier_value<D>(x - probe, tau, x_j, kDc, kEps);
    ASSERT_LT(std::abs(Bp - Bm) / 2e-4, 1e-6 * gradient_scale(b)) << "state " << n;
  }
}

}  // namespace
}  // namespace ftnav
