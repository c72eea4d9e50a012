// The fixed rotational sense that deadlock detours share (lbf, cbf-qp): the same for every
// agent, so two agents that meet head-on turn the same way and pass.
#pragma once

#include <Eigen/Geometry>
#include <cmath>

#include "ftnav/vec.hpp"

namespace ftnav {

/// The unit vector to the left of unit vector u: 2D u turned by +90 degrees; 3D u x z (u x x
/// when u is nearly along z).
template <int D>
Vec<D> left_of(const Vec<D>& u) {
  if constexpr (D == 2) {
    return Vec<D>(-u(1), u(0));
  } else {
    const Vec<D> axis = std::abs(u(2)) < 0.9 ? Vec<D>(0, 0, 1) : Vec<D>(1, 0, 0);
    return u.cross(axis).normalized();
  }
}

}  // namespace ftnav
