// The safety filter (include/ftnav/safety_filter.hpp) against independent references: a
// brute-force filter (every pair, no grid, no task order), closed forms (a head-on pair), and
// the step certificate checked by an exact closest approach of every pair during the step.
#include "ftnav/safety_filter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <nlohmann/json.hpp>
#include <random>
#include <vector>

#include "ftnav/error.hpp"
#include "solvers/projection.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
void* counted_alloc(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace ftnav {
namespace {

using Flags = std::vector<std::uint8_t>;

/// A random configuration: n agents in a disk (2D) or ball (3D) at density `fill` (agents per
/// d_c^dim), every pair at or above its safety distance (random sequential addition), and
/// desired velocities of up to `speed` [m/s].
struct Config {
  int dim = 2;
  std::vector<double> x, v, radius;
};

Config dense(int dim, std::size_t n, double speed, std::uint64_t seed, bool radii = false, double fill = 0.5) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), ur(0.5, 1.5);
  const double d_c = 2.0, r = 0.99;
  const double R = d_c * std::pow(static_cast<double>(n) / fill, 1.0 / dim) * (dim == 2 ? 0.6 : 0.7);
  Config c;
  c.dim = dim;
  while (c.x.size() < n * dim) {
    double p[3] = {0, 0, 0}, s = 0.0;
    for (int k = 0; k < dim; ++k) {
      p[k] = R * u(rng);
      s += p[k] * p[k];
    }
    if (s > R * R) continue;
    const double rp = radii ? ur(rng) : r;
    bool ok = true;
    for (std::size_t j = 0; ok && j < c.x.size() / dim; ++j) {
      double d2 = 0.0;
      for (int k = 0; k < dim; ++k) d2 += (p[k] - c.x[j * dim + k]) * (p[k] - c.x[j * dim + k]);
      const double rj = radii ? c.radius[j] : r;
      ok = std::sqrt(d2) >= d_c + (rp - r) + (rj - r);
    }
    if (!ok) continue;
    c.x.insert(c.x.end(), p, p + dim);
    if (radii) c.radius.push_back(rp);
  }
  for (std::size_t k = 0; k < n * dim; ++k) c.v.push_back(speed * u(rng));
  return c;
}

double dist(const double* a, const double* b, int dim) {
  double s = 0.0;
  for (int k = 0; k < dim; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

/// The least distance of two straight-line motions a + t va, b + t vb over t in [0, dt]: the
/// minimum of the quadratic |p + t w|^2, compared with 64 samples of the motion.
double closest_approach(const double* a, const double* va, const double* b, const double* vb, int dim, double dt) {
  double pw = 0.0, ww = 0.0;
  for (int k = 0; k < dim; ++k) {
    const double p = a[k] - b[k], w = va[k] - vb[k];
    pw += p * w;
    ww += w * w;
  }
  auto at = [&](double t) {
    double s = 0.0;
    for (int k = 0; k < dim; ++k) {
      const double q = (a[k] + t * va[k]) - (b[k] + t * vb[k]);
      s += q * q;
    }
    return std::sqrt(s);
  };
  double best = std::min(at(0.0), at(dt));
  if (ww > 0.0) best = std::min(best, at(std::clamp(-pw / ww, 0.0, dt)));
  for (int s = 1; s < 64; ++s) best = std::min(best, at(dt * s / 64.0));
  return best;
}

/// Pairs (kinetic-kinetic and kinetic-static) that start at or above their safety distance
/// and come below it during the step: every pair, no grid.
int broken_pairs(const Config& c, const std::vector<double>& v, double dt, const std::vector<double>& st = {},
                 const std::vector<double>& st_radius = {}) {
  const int dim = c.dim;
  const std::size_t n = c.x.size() / dim, m = st.size() / dim;
  auto rad = [&](std::size_t k) { return c.radius.empty() ? 0.99 : c.radius[k]; };
  const double zero[3] = {0, 0, 0};
  int broken = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n + m; ++j) {
      const bool kin = j < n;
      const double* xj = kin ? &c.x[j * dim] : &st[(j - n) * dim];
      const double* vj = kin ? &v[j * dim] : zero;
      const double s = 2.0 + (rad(i) - 0.99) + ((kin ? rad(j) : st_radius[j - n]) - 0.99);
      if (dist(&c.x[i * dim], xj, dim) < s) continue;
      if (closest_approach(&c.x[i * dim], &v[i * dim], xj, vj, dim, dt) < s) ++broken;
    }
  }
  return broken;
}

std::vector<double> run(SafetyFilter& f, const Config& c, double dt, Flags* flags = nullptr) {
  std::vector<double> out(c.v.size());
  Flags fl(c.x.size() / c.dim);
  f.filter(c.x, c.v, dt, c.radius, out, fl);
  if (flags) *flags = fl;
  return out;
}

// --- the brute-force reference: every pair, no grid, agents solved by recursion ----------------

struct Reference {
  const Config& c;
  double dt, kappa, cr = 4.0;
  std::size_t n;
  std::vector<double> v;
  Flags flag, done;
  std::vector<std::size_t> nearest;

  Reference(const Config& cfg, double step, double k) : c(cfg), dt(step), kappa(std::min(k, 1.0 / step)) {
    n = c.x.size() / c.dim;
    v.assign(c.x.size(), 0.0);
    flag.assign(n, 0);
    done.assign(n, 0);
    nearest.assign(n, n);
    for (std::size_t i = 0; i < n; ++i) {
      double best = INFINITY;
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        double d2 = 0.0;
        for (int k = 0; k < c.dim; ++k) d2 += (c.x[i * c.dim + k] - c.x[j * c.dim + k]) * (c.x[i * c.dim + k] - c.x[j * c.dim + k]);
        if (d2 < best) best = d2, nearest[i] = j;  // ties: the lowest index, first seen
      }
    }
  }
  double floor() const { return 2.0 * (1.0 + 1e-6); }
  // a . v <= b rows of agent i against k: a = -(x_i - x_k)/d, b = share kappa (d - floor)
  void row(std::size_t i, std::size_t k, double share, double* a, double& b) const {
    double d2 = 0.0, diff[3];
    for (int q = 0; q < c.dim; ++q) {
      diff[q] = c.x[i * c.dim + q] - c.x[k * c.dim + q];
      d2 += diff[q] * diff[q];
    }
    const double d = std::sqrt(d2);
    for (int q = 0; q < c.dim; ++q) a[q] = -diff[q] / d;
    b = share * kappa * (d - floor());
  }
  // the crowd of i: agents other than i and skip within cr, by (d^2, index), at most 4
  std::vector<std::size_t> crowd(std::size_t i, std::size_t skip) const {
    std::vector<std::pair<double, std::size_t>> all;
    for (std::size_t k = 0; k < n; ++k) {
      if (k == i || k == skip) continue;
      double d2 = 0.0;
      for (int q = 0; q < c.dim; ++q) d2 += (c.x[i * c.dim + q] - c.x[k * c.dim + q]) * (c.x[i * c.dim + q] - c.x[k * c.dim + q]);
      if (d2 <= cr * cr) all.push_back({d2, k});
    }
    std::sort(all.begin(), all.end());
    std::vector<std::size_t> out;
    for (std::size_t q = 0; q < all.size() && q < 4; ++q) out.push_back(all[q].second);
    return out;
  }
  void solve(std::size_t i);
  void solve_alone(std::size_t i, std::size_t j, double share, bool with_vj);
  void check();
};

void Reference::solve_alone(std::size_t i, std::size_t j, double share, bool with_vj) {
  const int D = c.dim;
  const std::vector<std::size_t> cw = crowd(i, j);
  SmallRows A(1 + cw.size(), D);
  SmallRhs b(1 + cw.size());
  double a[3], bb;
  row(i, j, share, a, bb);
  for (int q = 0; q < D; ++q) A(0, q) = a[q];
  b(0) = bb;
  if (with_vj)
    for (int q = 0; q < D; ++q) b(0) += a[q] * v[j * D + q];
  for (std::size_t q = 0; q < cw.size(); ++q) {
    row(i, cw[q], 0.5, a, bb);
    for (int e = 0; e < D; ++e) A(1 + q, e) = a[e];
    b(1 + q) = bb;
  }
  SmallVec w0(D), w(D);
  for (int q = 0; q < D; ++q) w0(q) = c.v[i * D + q];
  if (!project_onto_polyhedron(w0, A, b, w)) {
    if (with_vj) return solve_alone(i, j, 0.5, false);
    w.setZero();
  }
  if (!with_vj) flag[i] = 1;
  for (int q = 0; q < D; ++q) v[i * D + q] = w(q);
}

void Reference::solve(std::size_t i) {
  if (done[i]) return;
  const std::size_t j = nearest[i];
  done[i] = 1;
  if (nearest[j] != i) {  // a follower: j first
    solve(j);
    return solve_alone(i, j, 1.0, true);
  }
  done[j] = 1;
  const std::size_t lo = std::min(i, j), hi = std::max(i, j);
  const int D = c.dim;
  const std::vector<std::size_t> ci = crowd(lo, hi), cj = crowd(hi, lo);
  const int m = 1 + static_cast<int>(ci.size() + cj.size());
  SmallRows A = SmallRows::Zero(m, 2 * D);
  SmallRhs b(m);
  double a[3], bb;
  row(lo, hi, 1.0, a, bb);
  for (int q = 0; q < D; ++q) A(0, q) = a[q], A(0, D + q) = -a[q];
  b(0) = bb;
  int k = 1;
  for (std::size_t q : ci) {
    row(lo, q, 0.5, a, bb);
    for (int e = 0; e < D; ++e) A(k, e) = a[e];
    b(k++) = bb;
  }
  for (std::size_t q : cj) {
    row(hi, q, 0.5, a, bb);
    for (int e = 0; e < D; ++e) A(k, D + e) = a[e];
    b(k++) = bb;
  }
  SmallVec w0(2 * D), w(2 * D);
  for (int q = 0; q < D; ++q) w0(q) = c.v[lo * D + q], w0(D + q) = c.v[hi * D + q];
  if (!project_onto_polyhedron(w0, A, b, w)) {
    solve_alone(lo, hi, 0.5, false);
    solve_alone(hi, lo, 0.5, false);
    return;
  }
  for (int q = 0; q < D; ++q) v[lo * D + q] = w(q), v[hi * D + q] = w(D + q);
}

// the step check: both agents of a pair that comes below d_c during the step stop; again
void Reference::check() {
  for (;;) {
    Flags off(n, 0);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        if (dist(&c.x[i * c.dim], &c.x[j * c.dim], c.dim) < 2.0) continue;
        if (closest_approach(&c.x[i * c.dim], &v[i * c.dim], &c.x[j * c.dim], &v[j * c.dim], c.dim, dt) < 2.0)
          off[i] = off[j] = 1;
      }
    bool any = false;
    for (std::size_t i = 0; i < n; ++i)
      if (off[i] && flag[i] != 2) {
        any = true;
        flag[i] = 2;
        for (int q = 0; q < c.dim; ++q) v[i * c.dim + q] = 0.0;
      }
    if (!any) return;
  }
}

TEST(SafetyFilter, MatchesTheBruteForceReference) {
  for (const int dim : {2, 3})
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      const Config c = dense(dim, 300, 2.0, seed);
      SafetyFilter f({.dimension = dim});
      Flags flags;
      const std::vector<double> v = run(f, c, 0.1, &flags);
      Reference ref(c, 0.1, 5.0);
      for (std::size_t i = 0; i < ref.n; ++i) ref.solve(i);
      ref.check();
      int differ = 0;
      for (std::size_t k = 0; k < v.size(); ++k) differ += std::abs(v[k] - ref.v[k]) > 1e-9;
      EXPECT_EQ(differ, 0) << "dim " << dim << " seed " << seed;
      EXPECT_EQ(flags, ref.flag) << "dim " << dim << " seed " << seed;
    }
}

TEST(SafetyFilter, SafeDesiredVelocitiesPassUnchanged) {
  Config c;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int a = 0; a < 20; ++a)
    for (int b = 0; b < 20; ++b) {
      c.x.insert(c.x.end(), {3.0 * a, 3.0 * b});
      c.v.insert(c.v.end(), {u(rng), u(rng)});
    }
  SafetyFilter f({});
  Flags flags;
  EXPECT_EQ(run(f, c, 0.1, &flags), c.v);
  EXPECT_EQ(flags, Flags(400, kSafeRows));
}

TEST(SafetyFilter, HeadOnPairGetsTheSymmetricProjection) {
  // x = -/+ 1.1, v = +/- 1: the pair row v_1x - v_2x <= kappa (d - d_c'), d = 2.2
  Config c;
  c.x = {-1.1, 0.0, 1.1, 0.0};
  c.v = {1.0, 0.0, -1.0, 0.0};
  SafetyFilter f({});
  Flags flags;
  const std::vector<double> v = run(f, c, 0.1, &flags);
  const double gap = 5.0 * (2.2 - 2.0 * (1.0 + 1e-6));  // the closing speed allowed [m/s]
  EXPECT_NEAR(v[0], 0.5 * gap, 1e-12);
  EXPECT_NEAR(v[2], -0.5 * gap, 1e-12);
  EXPECT_EQ(v[1], 0.0);
  EXPECT_EQ(v[3], 0.0);
  EXPECT_EQ(flags, Flags(2, kSafeRows));
  EXPECT_EQ(broken_pairs(c, v, 0.1), 0);
}

TEST(SafetyFilter, NoPairComesBelowItsSafetyDistanceDuringTheStep) {
  int stopped = 0, agents = 0;
  for (const int dim : {2, 3})
    for (const bool radii : {false, true})
      for (const double dt : {0.05, 0.5})
        for (const std::uint64_t seed : {11u, 12u}) {
          const Config c = dense(dim, 400, 3.0, seed, radii, 0.6);
          EXPECT_GT(broken_pairs(c, c.v, dt), 0);  // the desired velocities do collide
          SafetyFilter f({.dimension = dim});
          Flags flags;
          const std::vector<double> v = run(f, c, dt, &flags);
          EXPECT_EQ(broken_pairs(c, v, dt), 0) << "dim " << dim << " radii " << radii << " dt " << dt;
          stopped += static_cast<int>(std::count(flags.begin(), flags.end(), kStopped));
          agents += 400;
        }
  // the rows alone miss pairs at dt = 0.5 s (crowds beyond kCrowd, unreturned half rows,
  // pairs beyond the clearance radius): the step check stopped them
  EXPECT_GT(stopped, 0);
  RecordProperty("stopped_by_the_step_check", stopped);
  std::printf("stopped by the step check: %d of %d agents\n", stopped, agents);
}

TEST(SafetyFilter, BitIdenticalForAnyThreadCount) {
  for (const int dim : {2, 3}) {
    const Config c = dense(dim, 3000, 2.0, 5, true);
    std::vector<std::vector<double>> out;
    std::vector<Flags> flags;
    for (const int t : {1, 2, 4}) {
      SafetyFilter f({.dimension = dim, .threads = t});
      flags.emplace_back();
      out.push_back(run(f, c, 0.1, &flags.back()));
    }
    EXPECT_EQ(out[0], out[1]);
    EXPECT_EQ(out[0], out[2]);
    EXPECT_EQ(flags[0], flags[1]);
    EXPECT_EQ(flags[0], flags[2]);
  }
}

TEST(SafetyFilter, StaticAgentsKeepTheirDistance) {
  // a row of static agents of radius 1.5 at y = 0; agents above it, desired straight down
  std::vector<double> st, st_r;
  for (int k = -10; k <= 10; ++k) st.insert(st.end(), {2.0 * k, 0.0}), st_r.push_back(1.5);
  Config c;
  for (int k = -5; k <= 5; ++k) {
    c.x.insert(c.x.end(), {4.0 * k + 0.3, 2.6 + 0.05 * k * k});
    c.v.insert(c.v.end(), {0.0, -3.0});
  }
  SafetyFilter f({}, st, st_r);
  Flags flags;
  const std::vector<double> v = run(f, c, 0.1, &flags);
  EXPECT_GT(broken_pairs(c, c.v, 0.1, st, st_r), 0);
  EXPECT_EQ(broken_pairs(c, v, 0.1, st, st_r), 0);
  for (std::size_t i = 0; i < v.size() / 2; ++i) EXPECT_LT(v[2 * i + 1], 0.0);  // still heads down
}

TEST(SafetyFilter, ObstaclesKeepTheirClearance) {
  // a disk of radius 3 at the origin and a wall x = 6 (a segment); agents head at both
  Obstacle disk{Obstacle::Shape::circle, {0.0, 0.0}, 3.0, "disk"};
  Obstacle wall{Obstacle::Shape::segment, {6.0, -40.0, 6.0, 40.0}, 0.0, "wall"};
  SafetyFilter f({}, {}, {}, {disk, wall});
  Config c;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 12; ++k) {  // a ring at 4.2 m (clearance 1.01 from the disk), 2.2 m apart
    const double a = 2.0 * M_PI * k / 12;
    c.x.insert(c.x.end(), {4.2 * std::cos(a), 4.2 * std::sin(a)});
    c.v.insert(c.v.end(), {-4.0 * std::cos(a) + u(rng), -4.0 * std::sin(a) + u(rng)});
  }
  for (int k = 0; k < 8; ++k) {  // near the wall, clearance 1.01
    c.x.insert(c.x.end(), {4.8, 8.0 + 2.5 * k});
    c.v.insert(c.v.end(), {5.0, u(rng)});
  }
  const double dt = 0.2;
  Flags flags;
  const std::vector<double> v = run(f, c, dt, &flags);
  EXPECT_EQ(broken_pairs(c, v, dt), 0);
  for (std::size_t i = 0; i < v.size() / 2; ++i)
    for (int s = 0; s <= 64; ++s) {
      const double t = dt * s / 64.0, px = c.x[2 * i] + t * v[2 * i], py = c.x[2 * i + 1] + t * v[2 * i + 1];
      EXPECT_GE(std::hypot(px, py) - 3.0, 1.01 - 1e-9) << "agent " << i;
      EXPECT_GE(6.0 - px, 1.01 - 1e-9) << "agent " << i;
    }
  // the ring's agents still move (tangentially) where the desired velocity has a tangential part
  double moving = 0.0;
  for (int i = 0; i < 12; ++i) moving += std::hypot(v[2 * i], v[2 * i + 1]);
  EXPECT_GT(moving, 1.0);
}

// distance from point p to the segment [a, b] (2D)
double to_segment(const double* p, const double* a, const double* b) {
  const double ab[2] = {b[0] - a[0], b[1] - a[1]}, ap[2] = {p[0] - a[0], p[1] - a[1]};
  const double t = std::clamp((ab[0] * ap[0] + ab[1] * ap[1]) / (ab[0] * ab[0] + ab[1] * ab[1]), 0.0, 1.0);
  return std::hypot(ap[0] - t * ab[0], ap[1] - t * ab[1]);
}

TEST(SafetyFilter, PolygonAndSphereKeepTheirClearance) {
  // 2D: a square [-2, 2]^2 as a polygon; 16 agents on a ring of radius 4.6 heading for its centre
  const std::vector<double> sq = {-2, -2, 2, -2, 2, 2, -2, 2};
  SafetyFilter f2(SafetyFilterOptions{}, {}, {}, {Obstacle{Obstacle::Shape::polygon, sq, 0.0, ""}});
  Config c;
  for (int k = 0; k < 12; ++k) {
    const double a = 2.0 * M_PI * (k + 0.3) / 12;
    c.x.insert(c.x.end(), {4.6 * std::cos(a), 4.6 * std::sin(a)});
    c.v.insert(c.v.end(), {-6.0 * std::cos(a), -6.0 * std::sin(a)});
  }
  const double dt = 0.2;
  const std::vector<double> v = run(f2, c, dt);
  for (std::size_t i = 0; i < 12; ++i)
    for (int s = 0; s <= 64; ++s) {
      const double t = dt * s / 64.0, p[2] = {c.x[2 * i] + t * v[2 * i], c.x[2 * i + 1] + t * v[2 * i + 1]};
      double d = INFINITY;
      for (int e = 0; e < 4; ++e) d = std::min(d, to_segment(p, &sq[2 * e], &sq[2 * ((e + 1) % 4)]));
      EXPECT_GE(d, 1.01 - 1e-9) << "agent " << i << " t " << t;
    }
  // 3D: a ball of radius 2 at the origin; agents on a sphere of radius 3.2 heading in
  SafetyFilter f3({.dimension = 3}, {}, {}, {Obstacle{Obstacle::Shape::sphere, {0, 0, 0}, 2.0, ""}});
  Config b;
  b.dim = 3;
  for (const double z : {-1.0, 0.0, 1.0})
    for (int k = 0; k < 4; ++k) {
      const double a = 2.0 * M_PI * k / 4 + z, rho = 3.2 * std::sqrt(1.0 - 0.25 * z * z);
      b.x.insert(b.x.end(), {rho * std::cos(a), rho * std::sin(a), 1.6 * z});
    }
  for (std::size_t k = 0; k < b.x.size(); ++k) b.v.push_back(-4.0 * b.x[k]);
  for (std::size_t i = 0; i < 12; ++i)  // the starts keep d_c (2.36 m the closest pair)
    for (std::size_t j = i + 1; j < 12; ++j) ASSERT_GE(dist(&b.x[3 * i], &b.x[3 * j], 3), 2.0);
  const std::vector<double> w = run(f3, b, dt);
  EXPECT_EQ(broken_pairs(b, w, dt), 0);
  for (std::size_t i = 0; i < b.x.size() / 3; ++i)
    for (int s = 0; s <= 64; ++s) {
      const double t = dt * s / 64.0;
      double r2 = 0.0;
      for (int k = 0; k < 3; ++k) r2 += std::pow(b.x[3 * i + k] + t * w[3 * i + k], 2);
      EXPECT_GE(std::sqrt(r2) - 2.0, 1.01 - 1e-9) << "agent " << i;
    }
}

TEST(SafetyFilter, FallbackWhereNoVelocityMeetsTheRows) {
  // an agent between two static agents, both closer than d_c: its rows ask it to move away
  // from both; the fallback (half responsibility, no neighbour velocity) cannot either: v = 0
  SafetyFilter f(SafetyFilterOptions{}, {-1.5, 0.0, 1.5, 0.0});
  Config c;
  c.x = {0.0, 0.0};
  c.v = {0.3, 0.2};
  Flags flags;
  EXPECT_EQ(run(f, c, 0.1, &flags), std::vector<double>({0.0, 0.0}));
  EXPECT_EQ(flags, Flags{kFallback});
}

TEST(SafetyFilter, ScratchReusedAcrossSizesGivesTheSameBits) {
  const Config a = dense(2, 500, 2.0, 21), b = dense(2, 300, 2.0, 22);
  SafetyFilter reused(SafetyFilterOptions{});
  run(reused, a, 0.1);
  Flags fr, ff;
  const std::vector<double> vr = run(reused, b, 0.1, &fr);
  SafetyFilter fresh(SafetyFilterOptions{});
  EXPECT_EQ(vr, run(fresh, b, 0.1, &ff));
  EXPECT_EQ(fr, ff);
}

TEST(SafetyFilter, ObstaclesFromTheScenarioFormat) {
  const nlohmann::json j = nlohmann::json::parse(R"([{"circle": {"center": [0, 0], "radius": 2}},
      {"polygon": [[5, 0], [7, 0], [7, 2]]}, {"segment": [[0, 5], [3, 5]], "label": "w"}])");
  const std::vector<Obstacle> obs = obstacles_from_json(j, 2, "test");
  ASSERT_EQ(obs.size(), 3u);
  EXPECT_EQ(obs[0].shape, Obstacle::Shape::circle);
  EXPECT_EQ(obs[2].label, "w");
  EXPECT_THROW(obstacles_from_json(nlohmann::json::parse(R"([{"sphere": {"center": [0, 0], "radius": 2}}])"), 2, "t"),
               InputError);
  EXPECT_THROW(obstacles_from_json(nlohmann::json::parse(R"([{"circle": {"center": [0, 0], "radius": -1}}])"), 2, "t"),
               InputError);
}

// the message of the InputError thrown by f, or "" if none
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SafetyFilter, BadInputNamesTheArgument) {
  EXPECT_NE(error_of([] { SafetyFilter f({.dimension = 4}); }).find("dimension"), std::string::npos);
  EXPECT_NE(error_of([] { SafetyFilter f({.d_c = 1.9}); }).find("d_c"), std::string::npos);
  EXPECT_NE(error_of([] { SafetyFilter f({.kappa = 0.0}); }).find("kappa"), std::string::npos);
  EXPECT_NE(error_of([] { SafetyFilter f({.clearance_radius = 1.0}); }).find("clearance_radius"), std::string::npos);
  EXPECT_NE(error_of([] { SafetyFilter f({}, {1.0, 2.0, 3.0}); }).find("static_position"), std::string::npos);
  EXPECT_NE(error_of([] { SafetyFilter f({}, {1.0, 2.0}, {-1.0}); }).find("static_radius"), std::string::npos);
  EXPECT_NE(error_of([] { SafetyFilter f({.dimension = 3}, {}, {}, {Obstacle{Obstacle::Shape::circle, {0, 0}, 1.0, ""}}); })
                .find("obstacles[0]"),
            std::string::npos);
  SafetyFilter f({});
  std::vector<double> x = {0, 0, 5, 0}, v = {1, 0, 0, 0}, out(4);
  Flags fl(2);
  auto call = [&](std::vector<double> xx, std::vector<double> vv, double dt, std::vector<double> r, std::size_t n_out) {
    std::vector<double> o(n_out);
    Flags ff(xx.size() / 2);
    return error_of([&] { f.filter(xx, vv, dt, r, o, ff); });
  };
  EXPECT_NE(call({0, 0, 5}, {1, 0, 0}, 0.1, {}, 3).find("x:"), std::string::npos);
  EXPECT_NE(call(x, {1, 0}, 0.1, {}, 4).find("v_desired"), std::string::npos);
  EXPECT_NE(call(x, v, 0.0, {}, 4).find("dt"), std::string::npos);
  EXPECT_NE(call(x, v, NAN, {}, 4).find("dt"), std::string::npos);
  EXPECT_NE(call({0, NAN, 5, 0}, v, 0.1, {}, 4).find("x:"), std::string::npos);
  EXPECT_NE(call(x, {1, INFINITY, 0, 0}, 0.1, {}, 4).find("v_desired"), std::string::npos);
  EXPECT_NE(call(x, v, 0.1, {1.0}, 4).find("radius"), std::string::npos);
  EXPECT_NE(call(x, v, 0.1, {1.0, 0.0}, 4).find("radius"), std::string::npos);
  EXPECT_NE(call(x, v, 0.1, {}, 2).find("v_safe"), std::string::npos);
  EXPECT_EQ(error_of([&] { f.filter(x, v, 0.1, {}, out, fl); }), "");
}

TEST(SafetyFilter, NoAllocationOnRepeatedCalls) {
  for (const int threads : {1, 2}) {
    const Config c = dense(2, 2000, 2.0, 9);
    Obstacle disk{Obstacle::Shape::circle, {0.0, 0.0}, 3.0, ""};
    SafetyFilter f({.threads = threads}, {}, {}, {disk});
    std::vector<double> out(c.v.size());
    Flags fl(c.x.size() / 2);
    for (int k = 0; k < 3; ++k) f.filter(c.x, c.v, 0.1, {}, out, fl);  // warm-up
    allocations = 0;
    counting = true;
    for (int k = 0; k < 5; ++k) f.filter(c.x, c.v, 0.1, {}, out, fl);
    counting = false;
    EXPECT_EQ(allocations.load(), 0) << threads << " threads";
  }
}

}  // namespace
}  // namespace ftnav
