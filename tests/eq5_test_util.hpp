// The paper's eq. 4 and 5 restated for the controller tests (gradient_test, lbf_paper_test),
// in plain Eigen without the library's barrier_terms, and random configurations of agents
// to evaluate them on.
//
//   e = x_i - tau_i,  d = ||x_i - x_j||,  x0 = d - d_c + 1/eps,  B_i = ||e||^2 / x0
//   g = dB_i/dx_i = 2 e / x0 - (||e||^2 / x0^2) (x_i - x_j) / d
//   v_i = -k1 ||g||^(alpha-1) g + gamma v_j,   gamma = 1 - 2 (e . v_j) / (x0 (g . v_j))
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "controller_test_util.hpp"
#include "ftnav/barrier.hpp"
#include "ftnav/controller.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/state.hpp"

namespace ftnav::test {

using Eigen::VectorXd;

struct Eq5 {
  VectorXd e, g;
  double x0 = 0.0;
  VectorXd nominal;  ///< -k1 ||g||^(alpha-1) g, the gradient term
};

/// The terms of agent i at x_i with goal tau and nearest agent at x_j.
inline Eq5 eq5_terms(const Params& p, const VectorXd& x_i, const VectorXd& tau, const VectorXd& x_j) {
  Eq5 t;
  t.e = x_i - tau;
  const double e2 = t.e.squaredNorm();
  const double d = (x_i - x_j).norm();
  t.x0 = d - p.d_c + 1.0 / p.eps;
  t.g = 2.0 * t.e / t.x0 - (e2 / (t.x0 * t.x0)) * (x_i - x_j) / d;
  const double gn = t.g.norm();
  t.nominal = gn > 0.0 ? VectorXd(-p.k1 * std::pow(gn, p.alpha - 1.0) * t.g) : VectorXd::Zero(x_i.size());
  return t;
}

/// gamma of eq. 5 for the sensed v_j.
inline double eq5_gamma(const Eq5& t, const VectorXd& v_j) { return 1.0 - 2.0 * t.e.dot(v_j) / (t.x0 * t.g.dot(v_j)); }

/// dB_i/dx_i by central differences of the library's barrier_value (the definition, eq. 4).
template <int D>
VectorXd barrier_gradient_fd(const Params& p, const VectorXd& x_i, const VectorXd& tau, const VectorXd& x_j) {
  VectorXd g(D);
  const double h = 1e-6 * std::max(1.0, x_i.norm());
  for (int k = 0; k < D; ++k) {
    Vec<D> up = x_i, down = x_i;
    up[k] += h;
    down[k] -= h;
    g[k] = (barrier_value<D>(up, Vec<D>(tau), Vec<D>(x_j), p.d_c, p.eps) -
            barrier_value<D>(down, Vec<D>(tau), Vec<D>(x_j), p.d_c, p.eps)) /
           (2.0 * h);
  }
  return g;
}

/// A scenario of kinetic agents at `x` with goals `tau` (no fence, no static agent unless
/// given), random paper-like parameters.
struct World {
  Scenario scenario;
  State state;
  Surroundings around;

  VectorXd x(std::size_t i) const { return Eigen::Map<const VectorXd>(&state.x[i * dim()], dim()); }
  VectorXd goal(std::size_t i) const { return Eigen::Map<const VectorXd>(&scenario.goal[i * dim()], dim()); }
  VectorXd sensed(std::size_t i) const { return Eigen::Map<const VectorXd>(&state.v[i * dim()], dim()); }
  int dim() const { return scenario.dimension; }

  /// The controller `name` with `options`, computed once at this state.
  std::vector<double> compute(const std::string& name, const nlohmann::json& options, ControlStats& stats) {
    scenario.options = options;
    around.index(scenario, state);
    const std::unique_ptr<Controller> c = make_controller(name, scenario, "test");
    std::vector<double> v(state.x.size(), std::nan(""));
    const auto ws = c->make_workspace(scenario);
    c->compute({scenario, state, around.nb, around.grid}, ws.get(), v, stats);
    return v;
  }
};

/// n agents in the disk/ball of radius 20 with goals there too, every pair more than
/// d_c + 0.5 apart (x0 >= 0.5: B is smooth enough for finite differences), sensed velocities
/// of about 3 m/s, random k1 in [1, 20] and alpha in [0.1, 0.9].
inline World random_world(int dim, std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  World w;
  Scenario& s = w.scenario;
  s.dimension = dim;
  s.R = 50.0;
  s.params.k1 = 1.0 + 19.0 * unit(rng);
  s.params.alpha = 0.1 + 0.8 * unit(rng);
  auto point = [&] {
    for (;;) {
      VectorXd p(dim);
      for (int k = 0; k < dim; ++k) p[k] = 20.0 * u(rng);
      if (p.norm() < 20.0) return p;
    }
  };
  std::vector<VectorXd> placed;
  while (placed.size() < n) {
    const VectorXd p = point();
    bool clear = true;
    for (const VectorXd& q : placed) clear = clear && (p - q).norm() > s.params.d_c + 0.5;
    if (clear) placed.push_back(p);
  }
  for (const VectorXd& p : placed) w.state.x.insert(w.state.x.end(), p.data(), p.data() + dim);
  for (std::size_t i = 0; i < n; ++i) {
    const VectorXd tau = point();
    s.goal.insert(s.goal.end(), tau.data(), tau.data() + dim);
  }
  s.start = w.state.x;
  for (std::size_t k = 0; k < n * static_cast<std::size_t>(dim); ++k) w.state.v.push_back(3.0 * normal(rng));
  w.state.arrived.assign(n, 0);
  w.state.target = s.goal;
  w.state.leg.assign(n, 0);
  return w;
}

/// ||a - b|| <= tol * scale, with a message.
inline ::testing::AssertionResult close(const VectorXd& a, const VectorXd& b, double tol, double scale) {
  const double err = (a - b).norm();
  if (err <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "got (" << a.transpose() << "), expected (" << b.transpose()
                                       << "): error " << err << " > " << tol << " * " << scale;
}

/// Agent i's row of a flat (N x dim) velocity array.
inline VectorXd agent(const std::vector<double>& v, std::size_t i, int dim) {
  return Eigen::Map<const VectorXd>(&v[i * dim], dim);
}

}  // namespace ftnav::test
