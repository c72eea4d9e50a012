// The clearance rows shared by lbf (src/controllers/lbf.cpp) and the safety filter
// (src/safety_filter.cpp): the crowd's closest-first selection and the row of one neighbour.
//
// A clearance row asks that the distance d = ||x_i - x_k|| [m] to a neighbour shrink at most
// at the rate share * kappa (d - d_c') [m/s] (kappa [1/s] > 0, share in {0.5, 1}: half
// responsibility against a moving neighbour, full against a static one):
//     d/dt ||x_i - x_k|| >= -share kappa (d - d_c')   <=>   -u . v_i <= share kappa (d - d_c'),
// u = (x_i - x_k) / d. An obstacle part at signed distance d with unit normal n (into free
// space) gives  -n . v_i <= kappa (d - d_c').
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "agent_key.hpp"
#include "ftnav/vec.hpp"

namespace ftnav {

/// At most K candidates (key, index), kept sorted by key, ties to the lowest index (with the
/// agents' ids, State::id: to the lowest id, src/agent_key.hpp): the crowd of an agent,
/// closest (least key: d^2 or clearance) first. No allocation.
template <int K>
struct ClosestFirst {
  struct Near {
    double key;     ///< the order: d^2 [m^2] or a clearance [m]
    std::size_t k;  ///< the candidate
  };
  Near best[K];
  int count = 0;
  std::span<const std::uint64_t> id;  ///< the order of ties, or none (by index)

  ClosestFirst() = default;
  explicit ClosestFirst(std::span<const std::uint64_t> ids) : id(ids) {}

  void offer(const Near& cand) {
    auto before = [this](const Near& x, const Near& y) {
      return x.key < y.key || (x.key == y.key && agent_before(id, x.k, y.k));
    };
    if (count == K && !before(cand, best[count - 1])) return;
    int pos = count < K ? count++ : count - 1;
    while (pos > 0 && before(cand, best[pos - 1])) {
      best[pos] = best[pos - 1];
      --pos;
    }
    best[pos] = cand;
  }
  /// the candidate k is among those kept
  bool holds(std::size_t k) const {
    for (int q = 0; q < count; ++q)
      if (best[q].k == k) return true;
    return false;
  }
};

/// The clearance row of agent i at x_i against a neighbour at x_k:  a . v_i <= rhs with
/// a = -u (0 if the centres coincide), rhs = share kappa (d - floor); floor = d_c' [m].
template <int D>
inline void clearance_row(const Vec<D>& x_i, const Vec<D>& x_k, double share, double kappa, double floor,
                          Vec<D>& a, double& rhs) {
  const Vec<D> diff = x_i - x_k;
  const double d = diff.norm();
  a = d > 0.0 ? Vec<D>(-diff / d) : Vec<D>(Vec<D>::Zero());
  rhs = share * kappa * (d - floor);
}

/// The row of an obstacle part at signed distance `distance` [m], unit normal `normal` (D
/// numbers, into free space):  -n . v_i <= kappa (distance - floor).
template <int D>
inline void obstacle_row(const double* normal, double distance, double kappa, double floor, Vec<D>& a,
                         double& rhs) {
  a = -Vec<D>(row<D>(normal, 0));
  rhs = kappa * (distance - floor);
}

}  // namespace ftnav
