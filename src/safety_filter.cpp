// The safety filter (include/ftnav/safety_filter.hpp, docs/safety-filter.md).
//
// For agent i with nearest agent j (kinetic or static, centre distance, ties to the lowest
// index), u = (x_i - x_j) / d, d_c' = d_c(i, j) (1 + 1e-6), kappa' = min(kappa, 1 / dt):
//     clearance  -u . v_i <= kappa' (d - d_c') - u . v_j          (v_j: 0 for a static agent)
//     crowd      -u_ik . v_i <= s kappa' (d_ik - d_c')   up to kCrowd other agents or obstacle
//                parts within clearance_radius, least clearance first, s = 1/2 against a
//                kinetic agent, 1 against a static one or an obstacle part
// v_i is the Euclidean projection of v_desired_i onto these rows (solvers/projection.hpp). As in
// lbf the neighbour velocities are the simultaneous ones: a mutual nearest pair is one projection
// in (v_i, v_j) with one clearance row and both crowds; every other agent is solved after its
// nearest (solvers/neighbor_order.hpp), level by level over the threads (solvers/task_levels.hpp).
// Where the rows leave nothing, the fallback (lbf's level 3): the clearance row at half
// responsibility with v_j ignored, and the crowd (v_i = 0 meets it unless a pair already starts
// below its safety distance; then v_i = 0).
//
// The step check. Straight-line motion over the step makes each pair distance d(t) a convex
// function of t, so d(dt) >= d + dt d'(0) >= d_c' + (d - d_c')(1 - kappa' dt) >= d_c': a pair
// whose rows add up to d'(0) >= -kappa' (d - d_c') is safe for the whole step. Pairs without
// such rows (a crowd beyond kCrowd, a half row the other agent does not return, agents beyond
// clearance_radius) are checked exactly: the closest approach of each pair within reach during
// [0, dt] (and of each agent's segment to each obstacle part). Both agents of a pair that would
// come below its safety distance get v = 0 (kStopped), and the check runs again, until no pair
// offends; every agent at rest is safe, so it ends (in practice after one round).
#include "ftnav/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>

#include "ftnav/error.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/vec.hpp"
#include "neighbors.hpp"
#include "parallel.hpp"
#include "solvers/clearance_rows.hpp"
#include "solvers/neighbor_order.hpp"
#include "solvers/projection.hpp"
#include "solvers/task_levels.hpp"
#include "thread_tuner.hpp"
#include "world_io.hpp"

namespace ftnav {

namespace {

constexpr int kCrowd = 4;                    ///< crowd rows per agent, as lbf
constexpr double kFloorMargin = 1.0 + 1e-6;  ///< d_c' = d_c (1 + 1e-6): the projection's 1e-9
constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

[[noreturn]] void bad(const std::string& field, const std::string& problem) {
  throw InputError("safety_filter", field, problem);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void check_finite(std::span<const double> a, const std::string& field) {
  for (std::size_t k = 0; k < a.size(); ++k)
    if (!std::isfinite(a[k])) bad(field, "entry " + std::to_string(k) + " is not finite (" + num(a[k]) + ")");
}

void check_radii(std::span<const double> a, const std::string& field) {
  check_finite(a, field);
  for (std::size_t k = 0; k < a.size(); ++k)
    if (!(a[k] > 0.0)) bad(field, "entry " + std::to_string(k) + " must be > 0, got " + num(a[k]));
}

void check_options(const SafetyFilterOptions& o) {
  if (o.dimension != 2 && o.dimension != 3) bad("dimension", "must be 2 or 3, got " + std::to_string(o.dimension));
  if (!(std::isfinite(o.r) && o.r > 0.0)) bad("r", "must be finite and > 0, got " + num(o.r));
  if (!(std::isfinite(o.d_c) && o.d_c > 2.0 * o.r))
    bad("d_c", "must be finite and > 2 r = " + num(2.0 * o.r) + ", got " + num(o.d_c));
  if (!(std::isfinite(o.kappa) && o.kappa > 0.0)) bad("kappa", "must be finite and > 0, got " + num(o.kappa));
  if (!(std::isfinite(o.clearance_radius) && (o.clearance_radius == 0.0 || o.clearance_radius >= o.d_c)))
    bad("clearance_radius", "must be 0 (2 d_c) or >= d_c = " + num(o.d_c) + ", got " + num(o.clearance_radius));
  if (o.threads < 0) bad("threads", "must be >= 0 (0: all cores), got " + std::to_string(o.threads));
}

void check_obstacle(const Obstacle& ob, int dim, const std::string& field) {
  using S = Obstacle::Shape;
  const bool flat = ob.shape == S::polygon || ob.shape == S::segment || ob.shape == S::circle;
  if ((flat && dim != 2) || (ob.shape == S::sphere && dim != 3))
    bad(field, std::string("a ") + shape_name(ob.shape) + " does not fit dimension " + std::to_string(dim));
  check_finite(ob.points, field);
  const std::size_t need = ob.shape == S::segment ? 4 : ob.shape == S::box ? 2 * dim : dim;
  if (ob.shape == S::polygon ? (ob.points.size() < 6 || ob.points.size() % 2) : ob.points.size() != need)
    bad(field, "wrong number of coordinates (" + std::to_string(ob.points.size()) + ")");
  if ((ob.shape == S::circle || ob.shape == S::sphere) && !(std::isfinite(ob.radius) && ob.radius > 0.0))
    bad(field, "radius must be finite and > 0, got " + num(ob.radius));
  if (ob.shape == S::box)
    for (int k = 0; k < dim; ++k)
      if (!(ob.points[k] < ob.points[dim + k])) bad(field, "box min must be < max in every coordinate");
}

/// The world of the obstacles, for ObstacleMap: no workspace walls, the filter's d_c and r.
Scenario obstacle_world(const SafetyFilterOptions& o, std::vector<Obstacle> obstacles) {
  Scenario s;
  s.source = "safety_filter";
  s.dimension = o.dimension;
  s.workspace = WorkspaceShape::none;
  s.params.r = o.r;
  s.params.d_c = o.d_c;
  s.obstacles = std::move(obstacles);
  return s;
}

}  // namespace

struct SafetyFilter::Impl {
  SafetyFilterOptions o;
  std::optional<ThreadTuner> tuner;  // threads 0: the count of each call, measured
  std::vector<double> static_position;  ///< (M x dim) [m]
  std::vector<double> static_radius;    ///< (M) [m]
  ObstacleMap map;
  double static_excess = 0.0;           ///< max r_s - r over static agents, >= 0 [m]
  bool static_uniform = true;           ///< every static agent has radius r
  // scratch, kept between calls (no allocation at the same N)
  UniformGrid grid;
  std::size_t grid_n = kNone;           ///< agents in the grid's kinetic layer (kNone: unbuilt)
  std::vector<std::size_t> nearest;     ///< (N) nearest agent, kNone if none
  std::vector<double> crowd_a;          ///< (N x kCrowd x dim) each agent's crowd rows a . v <= b
  std::vector<double> crowd_b;          ///< (N x kCrowd) [m/s]
  std::vector<std::uint8_t> crowd_count;  ///< (N) rows in use
  std::vector<std::uint8_t> arrived;    ///< (N) all 0: every kinetic agent moves
  TaskOrder order;                      ///< the tasks by level
  std::vector<std::uint8_t> offends;    ///< (N) the step check's verdict of each agent
  std::vector<double> partials;         ///< reduction scratch

  template <int D>
  void run(std::span<const double> x, std::span<const double> vd, double dt, std::span<const double> radius,
           std::span<double> v, std::span<std::uint8_t> flag);
};

namespace {

/// One call of the filter in dimension D: the rows, the solves and the step check.
template <int D>
struct Pass {
  SafetyFilter::Impl& f;
  std::span<const double> x, vd, radius;
  std::span<double> v;
  std::span<std::uint8_t> flag;
  std::size_t n;
  double kappa;       ///< kappa' = min(kappa, 1 / dt) [1/s]
  double dt;          ///< [s]
  double cr;          ///< clearance radius [m]
  double excess_max;  ///< max r_k - r over every agent, >= 0 [m]
  bool uniform;       ///< every agent has radius r

  struct Rows {
    Vec<D> a[kCrowd];
    double b[kCrowd];
    int c = 0;
  };

  double radius_of(std::size_t k) const {
    return k < n ? (radius.empty() ? f.o.r : radius[k]) : f.static_radius[k - n];
  }
  /// d_c(i, k) = d_c + (r_i - r) + (r_k - r) [m]
  double safety(std::size_t i, std::size_t k) const { return f.o.d_c + (radius_of(i) - f.o.r) + (radius_of(k) - f.o.r); }
  Vec<D> pos(std::size_t k) const {
    return k < n ? Vec<D>(row<D>(x.data(), k)) : Vec<D>(row<D>(f.static_position.data(), k - n));
  }
  Vec<D> vel(std::size_t k) const { return k < n ? Vec<D>(row<D>(v.data(), k)) : Vec<D>(Vec<D>::Zero()); }

  void gather(std::size_t i) const;
  void crowd(std::size_t i, Rows& out) const;
  bool project_alone(std::size_t i, const Vec<D>* a0, double b0, const Rows& c) const;
  void solve_single(std::size_t i, std::size_t j) const;
  void solve_pair(std::size_t i, std::size_t j) const;
  void fallback(std::size_t i, std::size_t j, const Rows& c) const;
  bool offends(std::size_t i, double v_max) const;
};

// One grid query per agent: its nearest agent (as UniformGrid::nearest: least d^2, ties to
// the lowest index; the grid's search when none is within reach) and its crowd rows: at most
// kCrowd agents (the nearest left out: it has a row of its own) or obstacle parts within the
// clearance radius, least clearance first (lbf's crowd_rows). Kept per agent for the solves:
// top kCrowd + 1 less the nearest is top kCrowd of the others.
template <int D>
void Pass<D>::gather(std::size_t i) const {
  const std::size_t m = f.static_radius.size();
  const double r = f.o.r, excess_i = radius_of(i) - r;
  const double reach = cr + excess_i + excess_max;  // the widest pair's radius [m]
  const Vec<D> x_i = pos(i);
  ClosestFirst<kCrowd + 1> best;
  double near_d2 = std::numeric_limits<double>::infinity();
  std::size_t near = kNone;
  f.grid.for_each_within(x_i.data(), reach, [&](std::size_t k, double d2) {
    if (k == i) return;
    if (d2 < near_d2 || (d2 == near_d2 && k < near)) near_d2 = d2, near = k;
    ClosestFirst<kCrowd + 1>::Near cand{d2, k};
    if (!uniform) {
      const double excess_k = radius_of(k) - r, rad = cr + excess_i + excess_k;
      if (d2 > rad * rad) return;
      cand.key = std::sqrt(d2) - excess_k;
    }
    best.offer(cand);
  });
  if (near == kNone) {
    const Nearest q = f.grid.nearest(i);
    near = q.index;
  }
  f.nearest[i] = near;
  ObstacleContact kept[kCrowd + 2];  // a contact in a slot no entry of the crowd names
  f.map.for_each_near(x_i.data(), cr + excess_i - r, [&](const ObstacleContact& oc) {
    std::size_t slot = 0;
    while (best.holds(n + m + slot)) ++slot;
    const double key = oc.distance + r;
    kept[slot] = oc;
    best.offer({uniform ? key * key : key, n + m + slot});
  });
  int c = 0;
  double* a = &f.crowd_a[i * kCrowd * D];
  double* b = &f.crowd_b[i * kCrowd];
  for (int q = 0; q < best.count && c < kCrowd; ++q) {
    const std::size_t k = best.best[q].k;
    if (k == near) continue;
    Vec<D> aq;
    if (k >= n + m) {  // an obstacle part, at the obstacle clearance d_c + (r_i - r) - r
      const ObstacleContact& oc = kept[k - n - m];
      obstacle_row<D>(oc.normal, oc.distance, kappa, (f.o.d_c + excess_i - r) * kFloorMargin, aq, b[c]);
    } else {
      clearance_row<D>(x_i, pos(k), k < n ? 0.5 : 1.0, kappa, safety(i, k) * kFloorMargin, aq, b[c]);
    }
    row<D>(a, c++) = aq;
  }
  f.crowd_count[i] = static_cast<std::uint8_t>(c);
}

template <int D>
void Pass<D>::crowd(std::size_t i, Rows& out) const {
  out.c = f.crowd_count[i];
  for (int q = 0; q < out.c; ++q) {
    out.a[q] = row<D>(&f.crowd_a[i * kCrowd * D], static_cast<std::size_t>(q));
    out.b[q] = f.crowd_b[i * kCrowd + static_cast<std::size_t>(q)];
  }
}

// v_i = the projection of v_desired_i onto {a0 . v <= b0 (if a0), crowd rows}; false if empty.
template <int D>
bool Pass<D>::project_alone(std::size_t i, const Vec<D>* a0, double b0, const Rows& c) const {
  const int m = (a0 ? 1 : 0) + c.c;
  SmallRows A(m, D);
  SmallRhs b(m);
  int k = 0;
  if (a0) {
    A.row(k) = a0->transpose();
    b(k++) = b0;
  }
  for (int q = 0; q < c.c; ++q, ++k) {
    A.row(k) = c.a[q].transpose();
    b(k) = c.b[q];
  }
  const SmallVec w0 = row<D>(vd.data(), i);
  SmallVec w(D);
  if (!project_onto_polyhedron(w0, A, b, w)) return false;
  row<D>(v.data(), i) = w;
  return true;
}

// lbf's level 3: the clearance row against j at half responsibility (full against a static
// one), j's velocity ignored, and the crowd; v_i = 0 if even that is empty.
template <int D>
void Pass<D>::fallback(std::size_t i, std::size_t j, const Rows& c) const {
  flag[i] = kFallback;
  Vec<D> a0;
  double b0 = 0.0;
  if (j != kNone) clearance_row<D>(pos(i), pos(j), j < n ? 0.5 : 1.0, kappa, safety(i, j) * kFloorMargin, a0, b0);
  if (!project_alone(i, j != kNone ? &a0 : nullptr, b0, c)) row<D>(v.data(), i).setZero();
}

// Agent i alone (nearest static, none, or solved before: v_j known).
template <int D>
void Pass<D>::solve_single(std::size_t i, std::size_t j) const {
  Rows c;
  crowd(i, c);
  flag[i] = kSafeRows;
  Vec<D> a0;
  double b0 = 0.0;
  if (j != kNone) {
    clearance_row<D>(pos(i), pos(j), 1.0, kappa, safety(i, j) * kFloorMargin, a0, b0);
    b0 += a0.dot(vel(j));  // - u . v_j
  }
  if (project_alone(i, j != kNone ? &a0 : nullptr, b0, c)) return;
  fallback(i, j, c);
}

// A mutual nearest pair: one projection of (v_desired_i, v_desired_j) onto the pair's
// clearance row  [-u, u] . (v_i, v_j) <= kappa' (d - d_c')  and both crowds.
template <int D>
void Pass<D>::solve_pair(std::size_t i, std::size_t j) const {
  Rows ci, cj;
  crowd(i, ci);
  crowd(j, cj);
  const int m = 1 + ci.c + cj.c;
  SmallRows A = SmallRows::Zero(m, 2 * D);
  SmallRhs b(m);
  Vec<D> a;
  clearance_row<D>(pos(i), pos(j), 1.0, kappa, safety(i, j) * kFloorMargin, a, b(0));
  A.row(0) << a.transpose(), -a.transpose();
  for (int q = 0; q < ci.c; ++q) {
    A.row(1 + q).template head<D>() = ci.a[q].transpose();
    b(1 + q) = ci.b[q];
  }
  for (int q = 0; q < cj.c; ++q) {
    A.row(1 + ci.c + q).template tail<D>() = cj.a[q].transpose();
    b(1 + ci.c + q) = cj.b[q];
  }
  SmallVec w0(2 * D), w(2 * D);
  w0 << row<D>(vd.data(), i), row<D>(vd.data(), j);
  if (project_onto_polyhedron(w0, A, b, w)) {
    row<D>(v.data(), i) = w.template head<D>();
    row<D>(v.data(), j) = w.template tail<D>();
    flag[i] = flag[j] = kSafeRows;
    return;
  }
  fallback(i, j, ci);  // the two half rows add up to the pair's clearance row
  fallback(j, i, cj);
}

// The step check of agent i: some agent or obstacle part that starts at or above its safety
// distance from i comes below it during [0, dt] of straight-line motion (exact closest
// approach). A pair is evaluated from its lower index, so both agents see the same numbers.
template <int D>
bool Pass<D>::offends(std::size_t i, double v_max) const {
  const double r = f.o.r, excess_i = radius_of(i) - r;
  const Vec<D> x_i = pos(i), v_i = vel(i);
  const double reach = f.o.d_c + excess_i + excess_max + dt * (v_i.norm() + v_max);
  bool bad_pair = false;
  f.grid.for_each_within(x_i.data(), reach, [&](std::size_t k, double) {
    if (k == i || bad_pair) return;
    const std::size_t lo = std::min(i, k), hi = std::max(i, k);
    const Vec<D> p = pos(lo) - pos(hi), w = vel(lo) - vel(hi);
    const double s = safety(lo, hi), w2 = w.squaredNorm();
    if (p.norm() < s || w2 == 0.0) return;  // started below: not the check's business
    const double t = std::clamp(-p.dot(w) / w2, 0.0, dt);
    if ((p + t * w).norm() < s) bad_pair = true;
  });
  if (bad_pair || f.map.empty()) return bad_pair;
  const double clearance = f.o.d_c + excess_i - r;  // to an obstacle [m]
  const Vec<D> y_i = x_i + dt * v_i;
  f.map.for_each_part_near_motion(x_i.data(), y_i.data(), clearance, [&](std::uint32_t part) {
    if (bad_pair || f.map.contact(part, x_i.data()).distance < clearance) return;
    if (f.map.closest_on_motion(part, x_i.data(), y_i.data()) < clearance) bad_pair = true;
  });
  return bad_pair;
}

}  // namespace

template <int D>
void SafetyFilter::Impl::run(std::span<const double> x, std::span<const double> vd, double dt,
                             std::span<const double> radius, std::span<double> v, std::span<std::uint8_t> flag) {
  const std::size_t n = x.size() / D;
  double excess = static_excess;
  bool uniform = static_uniform;
  for (const double rk : radius) {
    excess = std::max(excess, rk - o.r);
    uniform = uniform && rk == o.r;
  }
  Pass<D> p{*this, x, vd, radius, v, flag, n, std::min(o.kappa, 1.0 / dt), dt,
            o.clearance_radius > 0.0 ? o.clearance_radius : 2.0 * o.d_c, excess, uniform};
  if (grid_n == kNone) grid.build(D, x, static_position);
  else grid.update(x);
  grid_n = n;
  nearest.resize(n);
  crowd_a.resize(n * kCrowd * D);
  crowd_b.resize(n * kCrowd);
  crowd_count.resize(n);
  arrived.assign(n, 0);
  offends.assign(n, 0);
  parallel_for_in(grid.order(), [&](std::size_t i) { p.gather(i); });
  neighbor_order(n, nearest, arrived, order);
  order_by_level(n, order);
  for (std::size_t l = 0; l < order.levels(); ++l)
    parallel_for(order.level_size(l), [&](std::size_t q) {
      const NeighborTask& t = order.task(l, q);
      if (t.kind == NeighborTask::kPair) p.solve_pair(t.i(), t.j());
      else p.solve_single(t.i(), t.j());
    });
  // the step check, until no pair offends (each round stops at least one more agent)
  for (;;) {
    const double v_max = reduce_blocks(
        n, 0.0,
        [&](std::size_t b, std::size_t e, double& acc) {
          for (std::size_t i = b; i < e; ++i) acc = std::max(acc, Vec<D>(row<D>(v.data(), i)).norm());
        },
        [](double& acc, double part) { acc = std::max(acc, part); }, partials);
    parallel_for_in(grid.order(), [&](std::size_t i) { offends[i] = flag[i] != kStopped && p.offends(i, v_max); });
    bool any = false;
    for (std::size_t i = 0; i < n; ++i) any = any || offends[i];
    if (!any) break;
    parallel_for(n, [&](std::size_t i) {
      if (!offends[i]) return;
      row<D>(v.data(), i).setZero();
      flag[i] = kStopped;
    });
  }
}

SafetyFilter::SafetyFilter(SafetyFilterOptions o, std::vector<double> static_position,
                           std::vector<double> static_radius, std::vector<Obstacle> obstacles) {
  check_options(o);
  const auto dim = static_cast<std::size_t>(o.dimension);
  if (static_position.size() % dim != 0)
    bad("static_position", "expected M x " + std::to_string(dim) + " numbers, got " + std::to_string(static_position.size()));
  const std::size_t m = static_position.size() / dim;
  check_finite(static_position, "static_position");
  if (static_radius.empty()) static_radius.assign(m, o.r);
  if (static_radius.size() != m)
    bad("static_radius", "expected " + std::to_string(m) + " radii (one per static agent), got " +
                             std::to_string(static_radius.size()));
  check_radii(static_radius, "static_radius");
  for (std::size_t k = 0; k < obstacles.size(); ++k) check_obstacle(obstacles[k], o.dimension, "obstacles[" + std::to_string(k) + "]");
  impl_ = std::make_unique<Impl>();
  impl_->o = o;
  impl_->static_position = std::move(static_position);
  impl_->static_radius = std::move(static_radius);
  impl_->map = ObstacleMap(obstacle_world(o, std::move(obstacles)));
  for (const double rs : impl_->static_radius) {
    impl_->static_excess = std::max(impl_->static_excess, rs - o.r);
    impl_->static_uniform = impl_->static_uniform && rs == o.r;
  }
}

SafetyFilter::~SafetyFilter() = default;
SafetyFilter::SafetyFilter(SafetyFilter&&) noexcept = default;
SafetyFilter& SafetyFilter::operator=(SafetyFilter&&) noexcept = default;

const SafetyFilterOptions& SafetyFilter::options() const { return impl_->o; }

void SafetyFilter::filter(std::span<const double> x, std::span<const double> v_desired, double dt,
                          std::span<const double> radius, std::span<double> v_safe, std::span<std::uint8_t> fallback) {
  const auto dim = static_cast<std::size_t>(impl_->o.dimension);
  if (x.size() % dim != 0) bad("x", "expected N x " + std::to_string(dim) + " numbers, got " + std::to_string(x.size()));
  const std::size_t n = x.size() / dim;
  if (v_desired.size() != x.size())
    bad("v_desired", "expected " + std::to_string(x.size()) + " numbers (as x), got " + std::to_string(v_desired.size()));
  if (!radius.empty() && radius.size() != n)
    bad("radius", "expected " + std::to_string(n) + " radii or none, got " + std::to_string(radius.size()));
  if (v_safe.size() != x.size())
    bad("v_safe", "expected " + std::to_string(x.size()) + " numbers (as x), got " + std::to_string(v_safe.size()));
  if (fallback.size() != n) bad("fallback", "expected " + std::to_string(n) + " flags, got " + std::to_string(fallback.size()));
  if (!(std::isfinite(dt) && dt > 0.0)) bad("dt", "must be finite and > 0, got " + num(dt));
  check_finite(x, "x");
  check_finite(v_desired, "v_desired");
  check_radii(radius, "radius");
  std::optional<ThreadTuner>& tuner = impl_->tuner;
  if (impl_->o.threads == 0 && !tuner) tuner.emplace(hardware_threads());
  const ScopedThreads threads(tuner ? tuner->threads() : impl_->o.threads);
  auto run = [&] {
    with_dimension(impl_->o.dimension, [&](auto d) { impl_->run<decltype(d)::value>(x, v_desired, dt, radius, v_safe, fallback); });
  };
  if (tuner) tuner->measure(static_cast<double>(n), run);
  else run();
}

std::vector<Obstacle> obstacles_from_json(const nlohmann::json& obstacles, int dimension, const std::string& source) {
  SafetyFilterOptions o;
  o.dimension = dimension;
  if (dimension != 2 && dimension != 3) bad("dimension", "must be 2 or 3, got " + std::to_string(dimension));
  Scenario s = obstacle_world(o, {});
  s.source = source;
  const nlohmann::json top = {{"obstacles", obstacles}};
  read_world(json_reader::ObjectReader(top, "", source, {"obstacles"}), s);
  return std::move(s.obstacles);
}

}  // namespace ftnav
