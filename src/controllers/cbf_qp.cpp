// cbf-qp: safety barrier certificates (Wang, Ames, Egerstedt, "Safety barrier certificates for
// collisions-free multirobot systems", IEEE T-RO 33(3), 2017; the Robotarium's single-integrator
// barrier certificate), decentralised.
//
// Nominal velocity (the Robotarium's single-integrator position controller), m/s:
//   u_nom = k_nom (tau_i - x_i),  scaled down to ||u_nom|| <= min(max_speed, ||tau_i - x_i|| / dt)
// (the second bound: one Euler step never carries it past its goal).
//
// Barrier of the pair (i, j), every agent j (kinetic or static) with ||x_i - x_j|| <= sensing_radius:
//   h_ij = ||x_i - x_j||^2 - d_c^2  [m^2],  safe set h_ij >= 0.
// Centralised certificate (Wang et al. eq. for single integrators, the Robotarium's A, b):
//   dh_ij/dt = 2 (x_i - x_j)^T (u_i - u_j) >= -beta(h_ij),  i.e.
//   -2 (x_i - x_j)^T (u_i - u_j) <= beta(h_ij),  beta(h) = gamma sign(h) |h|^exponent
// (sign(h)|h|^p: the odd extension, an extended class-K function for any exponent > 0; for the
// default exponent 3 it is just gamma h^3).
//
// Decentralised split: agent i solves only for u_i and imposes
//   -2 (x_i - x_j)^T u_i <= rho_ij beta(h_ij),   rho_ij = 1/2 if j is kinetic and not arrived,
//                                                rho_ij = 1   if j is static or has arrived.
// Derivation: j imposes the same with (x_j - x_i), i.e. 2 (x_i - x_j)^T u_j <= rho_ji beta(h).
// Adding the two gives -2 (x_i - x_j)^T (u_i - u_j) <= (rho_ij + rho_ji) beta(h) = beta(h) for
// two moving agents: the centralised constraint holds without either knowing the other's u.
// A static or arrived j has u_j = 0 (the simulation holds arrived agents still), so i alone
// must meet the whole bound: rho = 1.
//
// Discrete time (option discrete_guard, default on): with the default integrator, explicit Euler,
//   h(t + dt) = h + dt 2 (x_i - x_j)^T (u_i - u_j) + dt^2 ||u_i - u_j||^2 >= h - dt beta(h).
// With beta(h) = min(gamma h^p, h / dt) for h >= 0 the step therefore never leaves the safe set
// (h(t + s dt) >= (1 - s) h for s in [0, 1], also within the step). The cap changes nothing
// while gamma dt h^(p-1) <= 1; it only stops a large gamma from allowing a step across h = 0.
//
// Speed limit ||u_i|| <= max_speed. The projection onto a convex set containing 0 is
// non-expansive, so whenever u = 0 is feasible (every h_ij >= 0) the QP solution satisfies
// ||u_i|| <= ||u_nom|| <= max_speed and the limit cannot bind. It is therefore imposed only when
// the solution without it is faster than max_speed (possible only when some h_ij < 0, where
// beta < 0 demands separation): then the QP is solved again with a polytope inscribed in the
// ball (2D: the regular 16-gon, 3D: the 26 facets with normals in {-1,0,1}^3, offsets set so
// that its farthest vertex is at max_speed), an inner approximation, so the limit holds.
//
// Infeasibility (counted in ControlStats::infeasible_events, one per agent-step):
//   1. CBF rows and speed polytope infeasible: drop the speed limit, keep the CBF solution;
//   2. CBF rows alone infeasible (several violated pairs demand opposite separations): stop, u_i = 0.
// With every h_ij >= 0, u = 0 satisfies all rows, so neither happens from a safe state.
//
// Each agent's QP is min 1/2 ||u - u_nom||^2 s.t. A u <= b, solved by small_qp (Goldfarb-Idnani).
//
// Deadlocks (not in Wang et al.; ftnav's addition, option deadlock_window W, 0 turns it off):
// the certificate only ever slows agents down, so a symmetric crossing stops at an equilibrium
// where every nominal is balanced by the rows (Grover, Liu, Sycara, "Deadlock analysis and
// resolution for multi-robot systems", WAFR 2020). Every W seconds each moving agent must
// have come closer to its goal by at least a quarter of what the nominal law alone would
// give, min(max_speed W, e0 (1 - exp(-k_nom W))) with e0 its distance then; if not, for the
// next W seconds its nominal is turned by an angle phi to the left of its goal direction (2D:
// counter-clockwise; 3D: towards e x z, or e x x when e is near z). A window that held a
// detour is not judged (the detour is meant to leave the goal direction), the next one is.
// Only the nominal changes: the rows stay hard, so safety is the same as without it. Counted
// in deadlocks_detected / deadlocks_resolved.
// The angle is a perturbation that breaks the symmetry (Wang, Ames, Egerstedt resolve
// deadlocks by perturbing the nominal; Grover, Liu, Sycara show that the deadlocked
// equilibria are unstable to such perturbations): phi is drawn anew at each detection,
// uniform in [detour_angle - detour_spread, detour_angle + detour_spread] within (0, 180)
// degrees, default (0, 180): any direction on the left. Deterministic: from the scenario's
// seed, the agent's id and its count of detours (splitmix64), so the same for any thread
// count. Why random: a jammed ring of N agents (neighbours at h = 0) admits only velocities
// within 180/N degrees of outward and is symmetric under rotation by 360/N degrees; one fixed
// angle moves every agent alike, so the ring only turns or breathes and stays a ring
// (measured: the fixed 75 degrees of the first version opened circle-8 only; 80-90 only turned
// it). Different angles break the ring: measured, circle-8/16/32/64 all arrive (docs/controllers.md).
// detour_spread = 0 gives one fixed angle.
//
// Defaults and why:
//   gamma = 100, exponent = 3: the Robotarium's create_single_integrator_barrier_certificate
//     (MATLAB and Python; its older barrierCertificate used 1e4). gamma carries units
//     m^(2 - 2p) / s; at ftnav's d_c = 2 m and 5 m/s a head-on pair starts braking near 1.09 d_c.
//   k_nom = 1 1/s: the Robotarium's single-integrator position controller gain.
//   max_speed = 5 m/s: not from the references (the Robotarium's 0.2 m/s belongs to a 3 m
//     arena); chosen once so that a 196 m crossing of the paper's disk (39 s) plus the
//     exponential approach of the nominal law (about 8 s from 5 m to 1 mm) fits t_end = 60 s.
//   sensing_radius = 5 d_c: beyond it the rows cannot bind (at 5 d_c, rho beta >= 4e7 m^2/s
//     and min(., h/dt) >= 9.6e4 m^2/s at dt = 1e-3, against |2 (x_i - x_j)^T u| <= 2 d max_speed
//     = 100 m^2/s), so leaving them out changes nothing.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "agent_key.hpp"
#include "controller_impl.hpp"
#include "ftnav/controller_registry.hpp"
#include "solvers/rotation.hpp"
#include "solvers/small_qp.hpp"
#include "ftnav/vec.hpp"
#include "neighbors.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {

struct CbfOptions {
  double k_nom = 1.0;            ///< nominal gain [1/s], > 0
  double max_speed = 5.0;        ///< speed limit [m/s], > 0
  double gamma = 100.0;          ///< barrier gain [m^(2-2p)/s], > 0
  double exponent = 3.0;         ///< p in beta(h) = gamma sign(h)|h|^p, > 0
  double sensing_radius = 10.0;  ///< neighbours within this centre distance [m], > d_c
  bool discrete_guard = true;    ///< beta(h) = min(gamma h^p, h/dt) for h >= 0
  double deadlock_window = 1.0;  ///< W [s] of the progress check; 0: no deadlock detours
  double detour_angle = 90.0;    ///< centre of the detour's turn of the nominal [deg], (0, 180)
  double detour_spread = 90.0;   ///< half-width of the turn's uniform spread [deg], [0, 180]
  std::uint64_t seed = 1;        ///< the scenario's seed, for the turns
};

/// A uniform number in [0, 1) from (seed, agent, count): splitmix64 of their mix.
inline double unit_hash(std::uint64_t seed, std::uint64_t agent, std::uint64_t count) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + (agent << 32) + count;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

constexpr double kProgressFraction = 0.25;  ///< less progress than this share of the nominal's: deadlocked


/// Normals and offset of a polytope {u : n_k^T u <= c} inscribed in the ball of radius
/// `radius`: its farthest vertex is at distance `radius` (vertices found by enumerating
/// every D-subset of facets).
template <int D>
struct SpeedPolytope {
  std::vector<Vec<D>> normals;  ///< unit facet normals
  double far = 1.0;             ///< farthest vertex of {n_k^T u <= 1}: c = radius / far [m/s]
  double offset(double radius) const { return radius / far; }
};

template <int D>
SpeedPolytope<D> speed_polytope() {
  SpeedPolytope<D> P;
  if constexpr (D == 2) {
    for (int k = 0; k < 16; ++k) {
      const double a = 2.0 * std::numbers::pi * k / 16.0;
      P.normals.push_back(Vec<2>(std::cos(a), std::sin(a)));
    }
  } else {
    for (int x = -1; x <= 1; ++x)
      for (int y = -1; y <= 1; ++y)
        for (int z = -1; z <= 1; ++z)
          if (x || y || z) P.normals.push_back(Vec<3>(x, y, z).normalized());
  }
  // farthest vertex of {n_k^T u <= 1}: every D-subset of facets whose solution is feasible
  const std::size_t m = P.normals.size();
  double far = 0.0;
  std::vector<std::size_t> idx(D);
  auto visit = [&](auto&& self, std::size_t from, int depth) -> void {
    if (depth == D) {
      Eigen::Matrix<double, D, D> M;
      for (int r = 0; r < D; ++r) M.row(r) = P.normals[idx[r]].transpose();
      if (std::abs(M.determinant()) < 1e-9) return;
      const Vec<D> v = M.partialPivLu().solve(Vec<D>::Ones());
      for (const Vec<D>& n : P.normals)
        if (n.dot(v) > 1.0 + 1e-9) return;
      far = std::max(far, v.norm());
      return;
    }
    for (std::size_t k = from; k < m; ++k) {
      idx[depth] = k;
      self(self, k + 1, depth + 1);
    }
  };
  visit(visit, 0, 0);
  P.far = far;
  return P;
}

/// Deadlock bookkeeping of one agent.
struct Memory {
  double check_time = std::numeric_limits<double>::quiet_NaN();  ///< [s] start of the window
  double check_error = 0.0;   ///< [m] distance to the goal then
  double detour_until = 0.0;  ///< [s] detouring while t < detour_until
  bool detoured = false;      ///< detected and not yet resolved
  double detour_angle = 0.0;  ///< [deg] turn of the current detour, (0, 180)
  std::uint64_t detours = 0;  ///< detours of this agent so far
  std::uint32_t check_leg = 0;  ///< the route leg of the window (a new leg starts a new window)
};

/// cbf-qp's memory between steps (deadlock windows) and its scratch.
struct CbfQpWorkspace final : ControllerWorkspaceOf<CbfQpWorkspace> {
  explicit CbfQpWorkspace(const Scenario& s) : memory(s.N()) {}
  std::vector<Memory> memory;  ///< (N) deadlock bookkeeping
  void remap_agents(std::span<const std::size_t> old_slot) override { remap_memory(memory, old_slot); }
  void forget_agent(std::size_t i) override { memory[i] = Memory{}; }
  std::string save_agent(std::size_t i) const override { return save_memory(memory, i); }
  void load_agent(std::size_t i, std::string_view bytes) override { load_memory(memory, i, bytes); }
  struct Scratch {
    std::vector<std::size_t> neighbours;  ///< neighbours of the agent being solved
    std::vector<ObstacleContact> contacts;  ///< obstacle parts within its sensing radius
    std::vector<double> A;                ///< constraint rows, column-major (m x D)
    std::vector<double> b;                ///< bounds (m)
    SmallQp qp, qp_limited;               ///< the certificate's QP, and with the speed limit
  };
  PerThread<Scratch> scratch;  ///< per thread
  ThreadStats thread_stats;    ///< counters of each thread during compute()
  std::size_t memory_bytes() const override { return capacity_bytes(memory); }
};

class CbfQp final : public ControllerImpl<CbfQp, CbfQpWorkspace> {
 public:
  CbfQp(const Scenario& s, const CbfOptions& o)
      : o_(o), excess_(s.largest_excess()), polygon2_(speed_polytope<2>()), polygon3_(speed_polytope<3>()) {
    uniform_ = s.default_radii();
  }
  std::string_view name() const override { return "cbf-qp"; }
  // the sensing radius, grown by the radii over r of both agents of a pair (its query)
  double interaction_range(const Scenario&) const override { return o_.sensing_radius + 2.0 * excess_; }
  bool uses_barrier() const override { return false; }
  // beta(h) [m^2/s] of the certificate, with the discrete-time cap for h >= 0
  double beta(double h, double dt) const {
    const double b = o_.gamma * (h < 0.0 ? -1.0 : 1.0) * std::pow(std::abs(h), o_.exponent);
    return (o_.discrete_guard && h >= 0.0) ? std::min(b, h / dt) : b;
  }

  // Over 80 lines: the per-agent stages (nominal, detour, rows, the QP and its two fallbacks)
  // in the order docs/controllers.md gives them, in the one parallel loop.
  // ControllerImpl calls it with the scenario's dimension
  template <int D>
  void run(const ControlInput& in, CbfQpWorkspace& w, std::span<double> v, ControlStats& stats) const {
    const Scenario& s = in.scenario;
    const Params& p = s.params;
    const std::size_t n = s.N();
    const SpeedPolytope<D>& poly = [&]() -> const SpeedPolytope<D>& {
      if constexpr (D == 2) return polygon2_; else return polygon3_;
    }();
    if (o_.deadlock_window > 0.0 && !in.intermediate) update_deadlocks<D>(in, w.memory, stats);
    const std::vector<Memory>& memory = w.memory;
    // every agent's QP from the state at t alone: split over the threads, each with its own
    // scratch and counters
    w.scratch.prepare();
    w.thread_stats.reset();
    parallel_for(n, [&](std::size_t i) {
      CbfQpWorkspace::Scratch& sc = w.scratch.mine();
      std::vector<std::size_t>& neighbours_ = sc.neighbours;

      ControlStats& stats = w.thread_stats.mine();
      auto out = row<D>(v.data(), i);
      if (in.state.arrived[i] || in.is_ghost(i)) {
        out.setZero();
        return;
      }
      const Vec<D> x_i = row<D>(in.state.x.data(), i);
      const Vec<D> e = Vec<D>(row<D>(in.state.target.data(), i)) - x_i;

      // nominal: k_nom (tau_i - x_i), at most max_speed and the remaining distance per step
      Vec<D> u_nom = o_.k_nom * e;
      const double max_speed = s.speed_limit(i, o_.max_speed);
      const double cap = std::min(max_speed, e.norm() / p.dt), un = u_nom.norm();
      if (un > cap) u_nom *= cap / un;
      // deadlock detour: the nominal turned by this detour's angle to the left, same magnitude
      if (memory[i].detour_until > in.state.t && un > 0.0) {
        const Vec<D> dir = e / e.norm();
        const double a = memory[i].detour_angle * std::numbers::pi / 180.0;
        u_nom = u_nom.norm() * (std::cos(a) * dir + std::sin(a) * left_of<D>(dir));
      }

      // one row per neighbour within sensing_radius, in id order (deterministic, src/agent_key.hpp)
      neighbours_.clear();
      const double excess_i = s.radius_of(i) - p.r;  // the radius grows with the agents' radii
      in.grid.for_each_within(x_i.data(), o_.sensing_radius + excess_i + excess_, [&](std::size_t j, double d2) {
        if (!uniform_) {
          const double radius = o_.sensing_radius + excess_i + (s.radius_of(j) - p.r);
          if (d2 > radius * radius) return;
        }
        if (j != i) neighbours_.push_back(j);
      });
      std::sort(neighbours_.begin(), neighbours_.end(),
                [&](std::size_t a, std::size_t b) { return agent_before(in.state.id, a, b); });
      // and one per obstacle part within the sensing radius (a static point of radius 0), in
      // part order
      sc.contacts.clear();
      in.obstacles.for_each_near(x_i.data(), o_.sensing_radius + excess_i - p.r,
                                 [&](const ObstacleContact& c) { sc.contacts.push_back(c); });
      const Eigen::Index ma = static_cast<Eigen::Index>(neighbours_.size());
      const Eigen::Index m = ma + static_cast<Eigen::Index>(sc.contacts.size());
      const Eigen::Index mp = static_cast<Eigen::Index>(poly.normals.size());
      // rows in the thread's buffers (their capacity kept: no allocation once warm)
      sc.A.resize(static_cast<std::size_t>((m + mp) * D));
      sc.b.resize(static_cast<std::size_t>(m + mp));
      Eigen::Map<Eigen::MatrixXd> A_(sc.A.data(), m + mp, D);
      Eigen::Map<Eigen::VectorXd> b_(sc.b.data(), m + mp);
      // obstacle part: h = s d^2 - c^2 with d its signed distance (s its sign), c the obstacle
      // clearance, n its outward normal (d/dt d = n . u), so dh/dt = 2 |d| n . u:
      //   -2 |d| n^T u <= beta(h), all of it i's (rho = 1)
      const double c_i = s.obstacle_clearance(i);
      for (Eigen::Index k = ma; k < m; ++k) {
        const ObstacleContact& c = sc.contacts[static_cast<std::size_t>(k - ma)];
        const double h = (c.distance < 0.0 ? -1.0 : 1.0) * c.distance * c.distance - c_i * c_i;
        A_.row(k) = -2.0 * std::abs(c.distance) * Vec<D>(row<D>(c.normal, 0)).transpose();
        b_[k] = beta(h, p.dt);
      }
      for (Eigen::Index k = 0; k < ma; ++k) {
        const std::size_t j = neighbours_[static_cast<std::size_t>(k)];
        const Vec<D> dx = x_i - row<D>(agent_position(s, in.state, j), 0);
        const double sd = s.safety_distance(i, j);  // the pair's safety distance, d_c for radius r
        const double h = dx.squaredNorm() - sd * sd;
        const double rho = (j < n && !in.state.arrived[j]) ? 0.5 : 1.0;
        A_.row(k) = -2.0 * dx.transpose();
        b_[k] = rho * beta(h, p.dt);
      }

      // 1. the certificate alone: exact whenever its solution is within the speed limit
      SmallQp& r = sc.qp;
      r.solve(u_nom, A_.topRows(m), b_.head(m));
      if (!r.optimal()) {
        ++stats.infeasible_events;  // fallback 2: stop
        out.setZero();
        return;
      }
      if (r.u().norm() <= max_speed * (1.0 + 1e-12)) {
        out = r.u();
        return;
      }
      // 2. too fast (some h_ij < 0): add the inscribed speed polytope
      for (Eigen::Index k = 0; k < mp; ++k) {
        A_.row(m + k) = poly.normals[static_cast<std::size_t>(k)].transpose();
        b_[m + k] = poly.offset(max_speed);
      }
      SmallQp& limited = sc.qp_limited;
      limited.solve(u_nom, A_, b_);
      if (limited.optimal()) {
        out = limited.u();
      } else {
        ++stats.infeasible_events;  // fallback 1: drop the speed limit
        out = r.u();
      }
    });
    w.thread_stats.sum_into(stats);
  }

 private:

  // Deadlock bookkeeping, once per step (not at intermediate stages): every W seconds each
  // moving agent must have made kProgressFraction of the nominal's progress, else it detours.
  template <int D>
  void update_deadlocks(const ControlInput& in, std::vector<Memory>& memory, ControlStats& stats) const {
    const Scenario& s = in.scenario;
    const double t = in.state.t, W = o_.deadlock_window;
    for (std::size_t i = 0; i < s.N(); ++i) {
      if (in.is_ghost(i)) continue;  // its own process keeps its memory
      Memory& m = memory[i];
      const double err = (row<D>(in.state.x.data(), i) - row<D>(in.state.target.data(), i)).norm();
      if (in.state.arrived[i]) {
        if (m.detoured) ++stats.deadlocks_resolved;
        m.detoured = false;
        continue;
      }
      if (std::isnan(m.check_time) || m.check_leg != in.state.leg[i]) {  // distances to another target
        m.check_time = t;
        m.check_error = err;
        m.check_leg = in.state.leg[i];
        continue;
      }
      if (t - m.check_time < W * (1.0 - 1e-9)) continue;
      if (m.detour_until > m.check_time && m.detour_until <= t) {
        // the window held a detour, which leaves the goal direction on purpose: judge the next
        m.check_time = t;
        m.check_error = err;
        continue;
      }
      const double nominal =
          std::min(s.speed_limit(i, o_.max_speed) * W, m.check_error * (1.0 - std::exp(-o_.k_nom * W)));
      const bool progressed = m.check_error - err >= kProgressFraction * nominal;
      const bool detouring = m.detour_until > t;
      if (progressed && m.detoured && !detouring) {
        ++stats.deadlocks_resolved;
        m.detoured = false;
      } else if (!progressed && !detouring) {
        ++stats.deadlocks_detected;
        m.detoured = true;
        m.detour_until = t + W;
        // this detour's angle: uniform in [angle - spread, angle + spread] within (0, 180) deg
        const double lo = std::max(o_.detour_angle - o_.detour_spread, 0.0);
        const double hi = std::min(o_.detour_angle + o_.detour_spread, 180.0);
        m.detour_angle = std::clamp(lo + (hi - lo) * unit_hash(o_.seed, in.state.id[i], m.detours), 1e-9, 180.0 - 1e-9);
        ++m.detours;
      }
      m.check_time = t;
      m.check_error = err;
    }
  }

  CbfOptions o_;
  double excess_ = 0.0;   ///< the scenario's largest r_j - r [m]
  bool uniform_ = true;   ///< every agent has radius r
  SpeedPolytope<2> polygon2_;
  SpeedPolytope<3> polygon3_;
};

}  // namespace

ControllerInfo controller_cbf_qp() {
  using O = OptionSpec;
  return {"cbf-qp",
          "safety barrier certificates (Wang, Ames, Egerstedt 2017): per-agent QP, -2 dx^T u <= gamma h^3",
          {O::number("k_nom", "1", 1e-9, 1e9, "[1/s] nominal gain: u_nom = k_nom (tau_i - x_i)"),
           O::number("max_speed", "5", 1e-9, 1e9, "[m/s] speed limit"),
           O::number("gamma", "100", 1e-12, 1e12, "[m^(2-2p)/s] barrier gain"),
           O::number("exponent", "3", 1e-3, 10.0, "p in beta(h) = gamma sign(h) |h|^p"),
           O::number("sensing_radius", "5 d_c", 0.0, 1e9, "[m] neighbours within this centre distance")
               .at_least("d_c", [](const Scenario& s) { return s.params.d_c; }),
           O::boolean("discrete_guard", true, "beta(h) = min(gamma h^p, h / dt) for h >= 0: no step across h = 0"),
           O::number("deadlock_window", "1", 0.0, 1e9, "[s] window of the progress check; 0: no deadlock detours"),
           O::number("detour_angle", "90", 1e-9, 180.0 - 1e-9, "[deg] centre of the detour's turn of the nominal"),
           O::number("detour_spread", "90", 0.0, 180.0, "[deg] half-width of the turn's uniform spread")},
          [](const Scenario& s, const OptionReader& options) {
            CbfOptions o;
            o.k_nom = options.number("k_nom", o.k_nom);
            o.max_speed = options.number("max_speed", o.max_speed);
            o.gamma = options.number("gamma", o.gamma);
            o.exponent = options.number("exponent", o.exponent);
            o.sensing_radius = options.number("sensing_radius", 5.0 * s.params.d_c);
            o.discrete_guard = options.boolean("discrete_guard", o.discrete_guard);
            o.deadlock_window = options.number("deadlock_window", o.deadlock_window);
            o.detour_angle = options.number("detour_angle", o.detour_angle);
            o.detour_spread = options.number("detour_spread", o.detour_spread);
            o.seed = s.seed;
            return std::make_unique<CbfQp>(s, o);
          }};
}

}  // namespace ftnav
