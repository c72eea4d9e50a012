// The fence: M static agents on the workspace boundary (paper section II; docs/theory.md, section 'Model').
#include <algorithm>
#include <cmath>
#include <numbers>

#include "ftnav/scenario_io.hpp"

namespace ftnav {

namespace {

// 2D: neighbours on a circle of radius R are a chord 2 R sin(pi / M) apart; the gap between
// their surfaces is that minus 2 radius, and must stay below d_c.
long circle_count(double R, double radius, double d_c) {
  const double s = (d_c + 2.0 * radius) / (2.0 * R);  // sin(pi / M) must be below this
  if (s >= 1.0) return 3;
  return std::max(3L, static_cast<long>(std::floor(std::numbers::pi / std::asin(s))) + 1);
}

// 3D: a Fibonacci lattice has about the spacing of a hexagonal one of the same density, whose
// cell has area (sqrt 3 / 2) a^2 for neighbour spacing a. Aim at 85% of the largest allowed
// spacing (d_c + 2 radius) because the lattice is not perfectly regular; tests/fence_test.cpp
// checks the largest gap.
long sphere_count(double R, double radius, double d_c) {
  const double a = 0.85 * (d_c + 2.0 * radius);
  const double area = 4.0 * std::numbers::pi * R * R;
  return std::max(4L, static_cast<long>(std::ceil(area / (std::sqrt(3.0) / 2.0 * a * a))));
}

}  // namespace

std::vector<double> fence_positions(int dim, double R, double radius, double d_c, long count) {
  const long M = count >= 0 ? count
                            : (dim == 2 ? circle_count(R, radius, d_c) : sphere_count(R, radius, d_c));
  std::vector<double> p(static_cast<std::size_t>(M) * dim);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));  // golden angle [rad]
  for (long k = 0; k < M; ++k) {
    double* q = &p[static_cast<std::size_t>(k) * dim];
    if (dim == 2) {
      const double theta = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(M);
      q[0] = R * std::cos(theta);
      q[1] = R * std::sin(theta);
    } else {
      // Fibonacci sphere: z evenly spaced, longitude advancing by the golden angle
      const double z = 1.0 - (2.0 * static_cast<double>(k) + 1.0) / static_cast<double>(M);
      const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = golden * static_cast<double>(k);
      q[0] = R * rho * std::cos(phi);
      q[1] = R * rho * std::sin(phi);
      q[2] = R * z;
    }
  }
  return p;
}

}  // namespace ftnav
