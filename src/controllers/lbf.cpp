// lbf: the paper's barrier and finite-time rate, made well-posed (docs/controllers.md, "lbf").
//
// For agent i with nearest agent j (x_j, v_j known at the same instant), B_i, g, h as in
// barrier.hpp, e = x_i - tau_i, u = (x_i - x_j) / d, the velocity is the Euclidean projection of
// the nominal
//     v_nom = -k1 ||e||^(alpha-1) e          (option nominal = "goal", the default: the
//                                             finite-time law towards the goal)
//     v_nom = -k1 ||g||^(alpha-1) g          (nominal = "barrier": the paper's gradient term)
//     v_nom = the caller's, each step         (nominal = "external": State::nominal, a user's
//                                             own policy; only levels 2 and 3 below, no detours)
// onto the rows of the first acceptable level (a level whose rows leave nothing, or whose
// result is not acceptable, gives way to the next):
//     clearance  d/dt ||x_i - x_j|| >= -kappa (d - d_c')   -u . v_i <= kappa (d - d_c') - u . v_j
//     crowd      the same against up to kCrowd other agents within clearance_radius, closest
//                first, half responsibility against a moving one:  -u_ik . v_i <= s kappa (d_ik - d_c')
//     safety     dB_i/dt <= 0                                     g . v_i <= -h . v_j
//     rate       dB_i/dt <= -k1 ||g||^(alpha+1)                   g . v_i <= -k1 ||g||^(alpha+1) - h . v_j
// level 0 {clearance, crowd, safety, rate}, accepted if it does not move away from the goal;
// level 1 {clearance, crowd, safety}; level 2 {clearance, crowd}; level 3 the clearance against
// the nearest at half responsibility with its velocity ignored (v_i = 0 always meets it). Each
// level is a projection onto at most 2 + kCrowd half-spaces (solvers/projection.hpp): no
// division that can blow up. d_c' = d_c (1 + 1e-6).
// Neighbour velocities are the simultaneous ones (docs/theory.md, Fact 6): a mutual nearest
// pair is one projection in (v_i, v_j) with both agents' rows and one clearance row, and every
// other agent is solved after the agent it looks at (solvers/neighbor_order.hpp), level by level
// of that order over the threads (solvers/task_levels.hpp). Optional speed limit v_max: the
// nominal saturated at it, min(v_max, k1 ||e||^alpha) towards the goal, and the limit as rows of
// each level (a level that cannot hold within it gives way); beyond the clearance radius B's
// levels only while they cost no progress (delays_far). Deadlocks (no progress over a window,
// unless the nearest agent progressed: yielding) get a detour: a tangential push with a
// rotational sense round the nearest agent (in a notch, round the first pressing agent whose
// tangent is free: detour_side; the other sense after a detour that did not free it, or after
// a detection no closer to the goal than the last), starting at level 2, with the clearance
// still hard; under a limit only round a near agent, and lasting until the agent is closer to
// its goal than where it began (docs/controllers.md, "Deadlocks").
#include <algorithm>
#include <cstdint>
#include <cmath>

#include "solvers/clearance_rows.hpp"
#include "agent_key.hpp"
#include "solvers/neighbor_order.hpp"
#include "solvers/task_levels.hpp"
#include "solvers/projection.hpp"
#include "controller_impl.hpp"
#include "ftnav/controller_registry.hpp"
#include "solvers/rotation.hpp"
#include "ftnav/barrier.hpp"
#include "neighbors.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {

struct LbfOptions {
  bool simultaneous = true;     ///< neighbour velocities at the same instant (else previous step)
  double kappa = 5.0;           ///< clearance gain [1/s], > 0
  double v_max = 0.0;           ///< speed limit [m/s]; 0: none
  double deadlock_window = 1.0; ///< [s] an agent that gets less than deadlock_progress closer
  double deadlock_progress = 0.1;  ///< [m] to its goal over a window is deadlocked
  bool goal_nominal = true;     ///< v_nom = -k1 ||e||^(alpha-1) e (goal); else the paper's gradient
  bool external_nominal = false;  ///< v_nom = the caller's (State::nominal): clearance levels only
  double clearance_radius = 4.0;   ///< [m] agents closer than this get a clearance row; set to 2 d_c
  double sidestep = 35.0;  ///< [m] under a limit, the gap within which a nearest agent closing at v_max starts a sidestep; 0: none (the default among obstacles)
};

constexpr int kCrowd = 4;  ///< at most this many crowd rows per agent (projection.hpp: kMaxRows)

/// Deadlock bookkeeping of one agent: 64 bytes (doubles first, then the counters and flags,
/// so that no padding sits between them), one per agent.
struct Memory {
  double check_time = std::numeric_limits<double>::quiet_NaN();  ///< [s] start of the window
  double check_error = 0.0;   ///< [m] distance to the goal then
  double detour_until = 0.0;  ///< [s] end of the detour's window
  double detour_error = 0.0;  ///< [m] distance to the goal when the detour began
  double detection_error = std::numeric_limits<double>::quiet_NaN();  ///< [m] distance to the goal at the last detection
  std::uint32_t detour_windows = 0;  ///< windows the detour has lasted
  std::uint32_t check_leg = 0;  ///< the route leg of the window (a new leg starts a new window)
  std::uint32_t yield_windows = 0;  ///< windows in a row without progress while its nearest progressed
  bool detoured = false;      ///< detected and not yet resolved
  bool detouring = false;     ///< inside a detour's window: detour_until - t > 0 at the last check
  std::int8_t sense = 1;      ///< the detour's side: +1 left tangents, -1 right ones
};
static_assert(sizeof(Memory) == 56);

/// lbf's memory between steps (deadlock windows) and its scratch.
struct LbfWorkspace final : ControllerWorkspaceOf<LbfWorkspace> {
  explicit LbfWorkspace(const Scenario& s) : memory(s.N()) {}
  std::vector<Memory> memory;             ///< (N) deadlock bookkeeping
  std::vector<std::uint8_t> nearest_progressing;  ///< (N) update_deadlocks' first pass: i's nearest gives way
  void remap_agents(std::span<const std::size_t> old_slot) override { remap_memory(memory, old_slot); }
  void forget_agent(std::size_t i) override { memory[i] = Memory{}; }
  std::string save_agent(std::size_t i) const override { return save_memory(memory, i); }
  void load_agent(std::size_t i, std::string_view bytes) override { load_memory(memory, i, bytes); }
  TaskOrder order;                        ///< the step's tasks by level
  std::vector<std::size_t> barrier_nearest;  ///< (N) with obstacles: each agent's B neighbour
  ThreadStats thread_stats;               ///< counters of each thread during compute()
  std::size_t memory_bytes() const override {
    return capacity_bytes(memory) + capacity_bytes(nearest_progressing) + order.memory_bytes() + capacity_bytes(barrier_nearest);
  }
};

class Lbf final : public ControllerImpl<Lbf, LbfWorkspace> {
 public:
  Lbf(const Scenario& s, LbfOptions o) : o_(o), excess_(s.largest_excess()) {
    uniform_ = s.default_radii();
  }
  std::string_view name() const override { return "lbf"; }
  bool solves_after_nearest() const override { return o_.simultaneous; }
  double neighbour_range(const Scenario& s) const override {
    // the clearance rows' neighbours and the contacts of a detour (detour_turn)
    return std::max(o_.clearance_radius, s.params.d_c * (1.0 + kTight)) + 2.0 * excess_;
  }
  bool uses_barrier() const override { return true; }
  bool certified_by_default() const override { return true; }
  // ControllerImpl calls it with the scenario's dimension
  template <int D>
  void run(const ControlInput& in, LbfWorkspace& w, std::span<double> v, ControlStats& stats) const {
    const Scenario& s = in.scenario;
    const std::size_t n = s.N();
    // the caller's nominal is the caller's policy: no deadlock detours of lbf's own
    if (!in.intermediate && !o_.external_nominal) update_deadlocks<D>(in, w.memory, w.nearest_progressing, stats);

    // with obstacles, an agent whose barrier neighbour is an obstacle point is solved alone
    const std::vector<std::size_t>* nearest = &in.neighborhood.nearest;
    if (!in.neighborhood.obstacle.empty()) {
      w.barrier_nearest.resize(n);
      parallel_for(n, [&](std::size_t i) { w.barrier_nearest[i] = barrier_neighbor(s, in.state, in.neighborhood, i).j; });
      nearest = &w.barrier_nearest;
    }
    neighbor_order(n, *nearest, in.state.arrived, w.order, in.state.id);
    // level by level (task_levels.hpp): a level's tasks only read velocities of lower levels,
    // so each level is split over the threads with the same bits as in order
    order_by_level(n, w.order);
    parallel_for(n * D, [&](std::size_t k) { v[k] = 0.0; });  // arrived agents; others overwritten
    w.thread_stats.reset();
    const std::vector<Memory>& memory = w.memory;
    for (std::size_t l = 0; l < w.order.levels(); ++l) {
      parallel_for(w.order.level_size(l), [&](std::size_t q) {
        const NeighborTask& t = w.order.task(l, q);
        const std::size_t i = t.i(), j = t.j();
        // a ghost (a run split across processes) is solved, for the agents solved after it,
        // and counted by its own process
        ControlStats ghost_stats;
        ControlStats& st = in.is_ghost(i) ? ghost_stats : w.thread_stats.mine();
        ControlStats& st_j = j < n && in.is_ghost(j) ? ghost_stats : w.thread_stats.mine();
        if (t.kind == NeighborTask::kPair && o_.simultaneous) {
          solve_pair<D>(in, memory, i, j, v, st, st_j);
          return;
        }
        // v_j: 0 for static/arrived, the value just computed (simultaneous), or last step's
        Vec<D> v_j = Vec<D>::Zero();
        if (j < n && !in.state.arrived[j])
          v_j = o_.simultaneous && t.kind == NeighborTask::kFollower ? Vec<D>(row<D>(v.data(), j))
                                                                     : Vec<D>(row<D>(in.state.v.data(), j));
        solve_single<D>(in, memory, i, j, v_j, v, st);
        if (t.kind == NeighborTask::kPair) {  // previous-step model: the pair's second agent too
          const Vec<D> v_i = in.state.arrived[i] ? Vec<D>(Vec<D>::Zero()) : Vec<D>(row<D>(in.state.v.data(), i));
          solve_single<D>(in, memory, j, i, v_i, v, st_j);
        }
      });
    }
    w.thread_stats.sum_into(stats);
  }

 private:

  // the rows of one agent's problem, in the unknowns (v_i) or (v_i, v_j)
  template <int D>
  struct Rows {
    BarrierTerms<D> b;
    Vec<D> v_nom;
    double rate;  ///< k1 ||g||^(alpha+1)
    double push = 0.0;  ///< [m/s] a detour's push along detour_side; 0: no detour
  };

  template <int D>
  Rows<D> rows_of(const ControlInput& in, const Memory& m, std::size_t i, std::size_t j, const Vec<D>& x_j) const {
    const Scenario& s = in.scenario;
    const Params& p = s.params;
    Rows<D> r{barrier_terms<D>(row<D>(in.state.x.data(), i), row<D>(in.state.target.data(), i), x_j,
                               pair_safety(s, i, j), p.eps),
              Vec<D>::Zero(), 0.0};
    const double gn = r.b.g.norm();
    const bool goal = o_.goal_nominal && r.b.e2 > 0.0;
    if (gn > 0.0) {
      if (!goal) r.v_nom = -p.k1 * std::pow(gn, p.alpha - 1.0) * r.b.g;
      r.rate = p.k1 * std::pow(gn, p.alpha + 1.0);
    }
    if (goal) r.v_nom = -p.k1 * std::pow(r.b.e2, 0.5 * (p.alpha - 1.0)) * r.b.e;
    if (o_.external_nominal) {
      r.v_nom = in.nominal.empty() ? Vec<D>::Zero() : Vec<D>(row<D>(in.nominal.data(), i));
      return r;
    }
    // with a speed limit the nominal is the law saturated at it: speed min(v_max, k1 ||e||^alpha)
    const double limit = s.speed_limit(i, o_.v_max);
    if (const double speed = r.v_nom.norm(); limit > 0.0 && speed > limit) r.v_nom *= limit / speed;
    if (o_.sidestep > 0.0 && limit > 0.0 && !m.detouring) r.v_nom += sidestep<D>(in, i, j, r.b, limit);
    // a detour's push along its side (detour_side, once the crowd rows are known), round a
    // neighbour within the clearance radius only: farther, the detour is the nominal at level 2
    // (a stall of B between two distant neighbours, which a push round one of them 18 m away
    // turned into a run 15 s from the goal: random-20-51 at 5 m/s, stop 17)
    if (m.detouring && r.b.e2 > 0.0 && r.b.x0 > 0.0 && (limit == 0.0 || r.b.d <= reach_of(s, i, j))) {
      // with a limit: kDetourPush v_max, which the speed rows bring back within the limit (the
      // projection keeps most of the push: the detour turns the nominal by about
      // atan(kDetourPush)); without: the speed the attractive part alone would command
      r.push = limit > 0.0 ? kDetourPush * limit : p.k1 * std::pow(2.0 * std::sqrt(r.b.e2) / r.b.x0, p.alpha);
    }
    return r;
  }

  // The sidestep under a speed limit (called only with option sidestep > 0), a traffic rule
  // that turns a jam into a roundabout: when i's nearest agent j moves (not arrived) and closes
  // on it, c = -u . (v_i - v_j) > 0 with both agents' velocities of the last step, on a
  // collision course (at those velocities their closest approach comes within d_c of the
  // safety distance), the gap d - d_c' is below H c / v_max (H = option sidestep [m]) and no
  // obstacle lies within the clearance radius, the nominal gains f v_max to the left of the way
  // to the goal, f = 1 - gap / (H c / v_max) in (0, 1]; in a converging front (below) the
  // reach is kFront H c / v_max. Both agents of a head-on pair turn left and pass; a ring of
  // agents bound for its centre turns the same way round it. The rows are unchanged: it moves
  // the nominal only.
  // With H = 35 m the matched suite's circles of 8 to 64 agents beat every baseline (circle-16
  // at 5 m/s 29.1 -> 21.0 s, no detections); without the collision course, pairs that would
  // pass anyway turned too (random-20 at 2 m/s 80.0 -> 81.7 s, paths 1.00 -> 1.04); beside
  // walls it turned agents into them (doorway-40 at 2 m/s left 3 of 40 short), stop 25.
  static constexpr double kSidestepCourse = 1.0;  ///< [d_c] the closest approach's margin
  static constexpr double kFront = 4.0;  ///< the reach's factor in a converging front

  // p = x_i - x_k (||p|| = d) changing at w, closing at c = -p . w / d > 0: on a collision
  // course when the closest approach, at t* = c d / |w|^2, comes within kSidestepCourse d_c of
  // their safety distance `floor` [m]
  template <int D>
  static bool on_collision_course(const Vec<D>& p, const Vec<D>& w, double d, double closing, double floor, double d_c) {
    const double closest = (p + (closing * d / w.squaredNorm()) * w).norm();  // [m]
    return closest < floor + kSidestepCourse * d_c;
  }

  // A converging front: besides the nearest agent j, another moving agent within the clearance
  // radius of i closes on it on a collision course (closest approach within kSidestepCourse
  // d_c of their safety distance). A ring bound for its centre is one from its first step, its
  // neighbours 3 m apart closing slowly (0.25 m/s on circle-128 at 5 m/s, 0.12 on circle-256):
  // with the reach H c / v_max alone circle-256's ring did not turn until it jammed (139 s),
  // with 4 H it turns as one (82.9 s). A longer reach for every pair cost the crowds, where slow
  // closers are streams that merge (dense-200 at 2 m/s 113 -> 125 s with H = 150 m), stop 26.
  template <int D>
  bool converging_front(const ControlInput& in, std::size_t i, std::size_t j, const Vec<D>& v_i) const {
    const Scenario& s = in.scenario;
    const State& st = in.state;
    const std::size_t n = s.N();
    const Vec<D> x_i = row<D>(st.x.data(), i);
    bool found = false;
    in.grid.for_each_within(x_i.data(), o_.clearance_radius + 2.0 * excess_, [&](std::size_t k, double d2) {
      if (found || k == i || k == j || k >= n || st.arrived[k]) return;
      const double d = std::sqrt(d2);
      if (!(d > 0.0) || d > reach_of(s, i, k)) return;
      const Vec<D> p = x_i - Vec<D>(row<D>(st.x.data(), k));
      const Vec<D> w = v_i - Vec<D>(row<D>(st.v.data(), k));
      const double closing = -p.dot(w) / d;
      found = closing > 0.0 && on_collision_course<D>(p, w, d, closing, clearance_floor(s, i, k), s.params.d_c);
    });
    return found;
  }
  template <int D>
  Vec<D> sidestep(const ControlInput& in, std::size_t i, std::size_t j, const BarrierTerms<D>& b, double limit) const {
    const State& st = in.state;
    if (!(b.e2 > 0.0) || j >= in.scenario.N() || st.arrived[j]) return Vec<D>::Zero();
    // not beside a wall or an obstacle: a turn there runs into it (doorway-40 at 2 m/s: 37 of 40)
    if (!in.neighborhood.obstacle.empty() && in.neighborhood.obstacle[i].distance < o_.clearance_radius) return Vec<D>::Zero();
    const Vec<D> v_i = st.arrived[i] ? Vec<D>(Vec<D>::Zero()) : Vec<D>(row<D>(st.v.data(), i));
    const Vec<D> w = v_i - Vec<D>(row<D>(st.v.data(), j));  // [m/s] relative velocity
    const double closing = -b.u.dot(w);                       // [m/s]
    const double reach = o_.sidestep * closing / limit;       // [m]
    const double floor = clearance_floor(in.scenario, i, j);
    const double gap = b.d - floor;
    if (!(closing > 0.0) || !(gap < kFront * reach)) return Vec<D>::Zero();
    if (!on_collision_course<D>(Vec<D>(b.d * b.u), w, b.d, closing, floor, in.scenario.params.d_c)) return Vec<D>::Zero();
    const double front = converging_front<D>(in, i, j, v_i) ? kFront : 1.0;
    if (!(gap < front * reach)) return Vec<D>::Zero();
    const double f = 1.0 - std::max(gap, 0.0) / (front * reach);
    return f * limit * left_of<D>(Vec<D>(-b.e / std::sqrt(b.e2)));
  }

  // The detour's side, a unit vector. Round one neighbour: left of u (round an obstacle point:
  // along its surface towards the target). Pressed into a notch, against two or more agents
  // within kTight d_c of their floors at once (arrived agents side by side with a gap too
  // narrow to pass), the tangent round the nearest may run into another one, where the
  // projection stops the agent dead and the detour never frees it (dense-400 at 5 m/s, stop
  // 17). The side is then the left tangent round the first of them, nearest first, that is
  // free: moving along it approaches none of the others, or its circle (centre the contact,
  // radius the agent's distance to it) keeps each of them beyond its safety distance; if none
  // is (a pocket), straight out along the sum of their u. `sense` -1 takes right tangents
  // instead: a detour that ran out without freeing the agent is followed by one the other way.
  template <int D>
  Vec<D> detour_side(const ControlInput& in, std::size_t i, const BarrierTerms<D>& b, std::size_t j, double sense) const {
    const Scenario& s = in.scenario;
    const Vec<D> turn = sense * left_of<D>(b.u);
    if (j == BarrierNeighbor::kObstacle) return along_obstacle<D>(b, turn);
    const double tight = kTight * s.params.d_c;
    if (!(b.d - clearance_floor(s, i, j) <= tight)) return turn;
    struct Contact {
      Vec<D> x, u;
      double d;
      std::size_t k;
    };
    constexpr int kMost = 13;  // pressing agents of equal radii: at most 6 in 2D, 12 in 3D
    Contact c[kMost];
    int count = 0;
    c[count++] = {Vec<D>(row<D>(agent_position(s, in.state, j), 0)), b.u, b.d, j};
    const Vec<D> x_i = row<D>(in.state.x.data(), i);
    const double reach = s.params.d_c + (s.radius_of(i) - s.params.r) + excess_ + tight;
    in.grid.for_each_within(x_i.data(), reach, [&](std::size_t k, double d2) {
      const double d = std::sqrt(d2);
      if (k == i || k == j || count == kMost || !(d - clearance_floor(s, i, k) <= tight) || !(d > 0.0)) return;
      const Vec<D> x_k = row<D>(agent_position(s, in.state, k), 0);
      c[count++] = {x_k, Vec<D>((x_i - x_k) / d), d, k};
    });
    if (count < 2) return turn;
    // nearest first, ties to the lowest id (the grid's order is its own); GCC 12 sees the
    // sort's unrolled insertion step of 16 reach past the 13 (-Warray-bounds, a false positive)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Warray-bounds"
    std::sort(c + 1, c + count, [&](const Contact& x, const Contact& y) {
      return x.d < y.d || (x.d == y.d && agent_before(in.state.id, x.k, y.k));
    });
#pragma GCC diagnostic pop
    for (int a = 0; a < count; ++a) {
      const Vec<D> t = a == 0 ? turn : Vec<D>(sense * left_of<D>(c[a].u));
      bool free = true;
      for (int q = 0; q < count && free; ++q)
        free = q == a || t.dot(c[q].u) >= 0.0 ||
               (c[a].x - c[q].x).norm() - c[a].d >= clearance_floor(s, i, c[q].k);
      if (free) return t;
    }
    Vec<D> out = Vec<D>::Zero();
    for (int q = 0; q < count; ++q) out += c[q].u;
    return out.norm() > 0.0 ? Vec<D>(out.normalized()) : turn;
  }
  // A neighbour within kTight d_c of its floor presses on the agent. At 0.1 d_c an agent in a
  // pocket of three arrived agents 2.1-2.3 m away (dense-400-4 at 2 m/s) bounced between the
  // left tangents of whichever was nearest, in a cycle of 22 s for good; from 0.2 d_c it leaves.
  static constexpr double kTight = 0.3;

  // A detour under a speed limit pushes sideways at kDetourPush v_max before the limit: measured
  // on the matched suite at 5 m/s (30 random-20 seeds, circles, 3 dense-200 seeds), a push of 1
  // v_max left circle-64 jammed (6 of 64 arrived), 3 and 10 arrived in 52.8 and 51.9 s, every
  // case arrived; the same turn at the nominal's own speed (no push beyond the limit) arrived
  // in 1 of 3 dense-200 seeds.
  static constexpr double kDetourPush = 3.0;

  // The detour's direction round an obstacle (i's barrier neighbour is an obstacle point):
  // along its surface on the side towards the target. left_of(u) alone may turn away from it
  // and slide the agent along a wall away from where it goes (the doorway's failure).
  template <int D>
  static Vec<D> along_obstacle(const BarrierTerms<D>& b, const Vec<D>& turn) {
    return turn.dot(b.e) > 0.0 ? Vec<D>(-turn) : turn;  // e = x_i - target: -e points to it
  }

  // Clearance rows of agent i against the other agents within clearance_radius (the nearest
  // one, `skip`, excluded: it has an exact row of its own), at most kCrowd of them, closest
  // first. Half responsibility against a moving kinetic agent (both see each other: the
  // radius is symmetric, so the two halves add up to d/dt d_ik >= -kappa (d_ik - d_c)), full
  // against a static or arrived one:  -u_ik . v_i <= share kappa (d_ik - d_c). With radii of
  // their own, d_c is the pair's safety distance, the radius grows by (r_i - r) + (r_k - r)
  // and "closest" means least clearance.
  template <int D>
  int crowd_rows(const ControlInput& in, std::size_t i, std::size_t skip, std::size_t skip2,
                 Vec<D>* a, double* rhs) const {
    const Scenario& s = in.scenario;
    const std::size_t n = s.N();
    const double excess_i = s.radius_of(i) - s.params.r;
    const double reach = o_.clearance_radius + excess_i + excess_;  // the widest pair's radius
    const Vec<D> x_i = row<D>(in.state.x.data(), i);
    // d2: the order, d^2 or (radii of their own) d - r_k; k: the agent, or N + M + q for the
    // q-th obstacle contact kept
    ClosestFirst<kCrowd> crowd(in.state.id);  // solvers/clearance_rows.hpp
    // every other agent is at least as far as the nearest: none within the radius (the margin
    // covers the rounding of the two distances)
    if (in.neighborhood.distance[i] <= reach * (1.0 + 1e-9))
      in.grid.for_each_within(x_i.data(), reach, [&](std::size_t k, double d2) {
        if (k == i || k == skip || k == skip2) return;
        ClosestFirst<kCrowd>::Near cand{d2, k};
        if (!uniform_) {
          const double excess_k = s.radius_of(k) - s.params.r, radius = o_.clearance_radius + excess_i + excess_k;
          if (d2 > radius * radius) return;
          cand.key = std::sqrt(d2) - excess_k;
        }
        crowd.offer(cand);
      });
    // obstacle parts within the clearance radius (a point of radius 0: its excess is -r) are
    // candidates beside the agents, static ones (full responsibility), ordered with them by
    // clearance; the part that is i's barrier neighbour (skip = kObstacle) has its exact row
    // (a contact is kept in a slot no entry of the crowd names: there are kCrowd + 1 slots)
    ObstacleContact kept[kCrowd + 1];
    if (!in.obstacles.empty()) {
      const std::uint32_t skip_part = skip == BarrierNeighbor::kObstacle ? in.neighborhood.obstacle[i].part
                                                                         : std::numeric_limits<std::uint32_t>::max();
      in.obstacles.for_each_near(x_i.data(), o_.clearance_radius + excess_i - s.params.r, [&](const ObstacleContact& oc) {
        if (oc.part == skip_part) return;
        std::size_t slot = 0;
        while (crowd.holds(n + s.M() + slot)) ++slot;
        const double key = oc.distance + s.params.r;
        kept[slot] = oc;
        crowd.offer({uniform_ ? key * key : key, n + s.M() + slot});
      });
    }
    for (int q = 0; q < crowd.count; ++q) {
      const std::size_t k = crowd.best[q].k;
      if (k >= n + s.M()) {  // an obstacle part: -n . v_i <= kappa (d - floor)
        const ObstacleContact& oc = kept[k - n - s.M()];
        obstacle_row<D>(oc.normal, oc.distance, o_.kappa, clearance_floor(s, i, BarrierNeighbor::kObstacle), a[q], rhs[q]);
        continue;
      }
      const bool moving = k < n && !in.state.arrived[k];
      clearance_row<D>(x_i, row<D>(agent_position(s, in.state, k), 0), moving ? 0.5 : 1.0, o_.kappa,
                       clearance_floor(s, i, k), a[q], rhs[q]);
    }
    return crowd.count;
  }

  // levels: 0 {rate, safety, clearance}, 1 {safety, clearance}, 2 {clearance}, 3 {clearance
  // with the nearest's velocity ignored at half responsibility: v_i = 0 always meets it}.
  // Clearance = the exact row against the nearest plus the crowd rows. A detouring agent
  // starts at 2.
  template <int D>
  void solve_single(const ControlInput& in, const std::vector<Memory>& memory, std::size_t i, std::size_t j,
                    const Vec<D>& v_j, std::span<double> v, ControlStats& stats) const {
    const std::size_t n = in.scenario.N();
    const double floor = clearance_floor(in.scenario, i, j);
    const Vec<D> x_j = neighbor_position<D>(in, i, j);
    Rows<D> r = rows_of<D>(in, memory[i], i, j, x_j);
    if (r.b.e2 == 0.0) {
      row<D>(v.data(), i).setZero();
      return;
    }
    Vec<D> ca[kCrowd];
    double cb[kCrowd];
    const int c = crowd_rows<D>(in, i, j, j, ca, cb);
    if (r.push > 0.0) r.v_nom += r.push * detour_side<D>(in, i, r.b, j, memory[i].sense);
    const double hv = r.b.h.dot(v_j);
    const bool j_moving = j < n && !in.state.arrived[j];
    SmallVec w0 = r.v_nom, w(D);
    // the caller's nominal keeps the clearance rows only (levels 2 and 3): B is the caller's
    int level = memory[i].detouring || o_.external_nominal ? 2 : 0;
    const double limit[1] = {in.scenario.speed_limit(i, o_.v_max)};
    const double reach = reach_of(in.scenario, i, j);  // beyond it B's levels may not delay i
    for (;; ++level) {
      const int m = (level < 2 ? 2 : 1) + c;
      SmallRows A(m, D);
      SmallRhs b(m);
      A.row(0) = -r.b.u.transpose();
      b(0) = level < 3 ? o_.kappa * (r.b.d - floor) - r.b.u.dot(v_j)
                       : (j_moving ? 0.5 : 1.0) * o_.kappa * (r.b.d - floor);
      for (int q = 0; q < c; ++q) {
        A.row(1 + q) = ca[q].transpose();
        b(1 + q) = cb[q];
      }
      if (level < 2) {
        A.row(m - 1) = r.b.g.transpose();
        b(m - 1) = level == 0 ? -r.rate - hv : -hv;
      }
      const double bound = 2.0 * (r.v_nom.norm() + v_j.norm());
      // the speed limit joins the level's rows (project_within_speed); a level whose rows cannot
      // hold within it gives way, but for the clearance levels, where the limit wins
      bool ok = project_onto_polyhedron(w0, A, b, w), slowed = false, held = true;
      if (ok && limit[0] > 0.0 && w.norm() > limit[0]) {
        slowed = true;
        held = project_within_speed(w0, A, b, w, D, limit);
      }
      ok = ok && (held || level >= 2) && (level > 0 || !retreats<D>(w, r.b.e)) && (level >= 2 || w.norm() <= bound) &&
           (level >= 2 || !delays_far<D>(w, r.v_nom, r.b.e, limit[0], r.b.d, reach));
      if (ok || level == 3) {
        if (!ok) w.setZero();  // cannot happen (0 is feasible at level 3); a guard
        if (ok && slowed) {
          ++stats.speed_limited;
          if (!held) ++stats.barrier_relaxed;
        }
        break;
      }
    }
    count_level(level, memory[i].detouring, stats);
    row<D>(v.data(), i) = w.template head<D>();
  }

  template <int D>
  // stats counts what is i's (and the pair's), stats_j what is j's: the same in one process
  void solve_pair(const ControlInput& in, const std::vector<Memory>& memory, std::size_t i, std::size_t j,
                  std::span<double> v, ControlStats& stats, ControlStats& stats_j) const {
    const Vec<D> x_i = row<D>(in.state.x.data(), i), x_j = row<D>(in.state.x.data(), j);
    Rows<D> ri = rows_of<D>(in, memory[i], i, j, x_j), rj = rows_of<D>(in, memory[j], j, i, x_i);
    Vec<D> cai[kCrowd], caj[kCrowd];
    double cbi[kCrowd], cbj[kCrowd];
    const int ci = crowd_rows<D>(in, i, j, j, cai, cbi), cj = crowd_rows<D>(in, j, i, i, caj, cbj);
    if (ri.push > 0.0) ri.v_nom += ri.push * detour_side<D>(in, i, ri.b, j, memory[i].sense);
    if (rj.push > 0.0) rj.v_nom += rj.push * detour_side<D>(in, j, rj.b, i, memory[j].sense);
    SmallVec w0(2 * D), w(2 * D);
    w0 << ri.v_nom, rj.v_nom;
    const bool detour = memory[i].detouring || memory[j].detouring;
    int level = detour || o_.external_nominal ? 2 : 0;
    const double limit[2] = {in.scenario.speed_limit(i, o_.v_max), in.scenario.speed_limit(j, o_.v_max)};
    const double reach[2] = {reach_of(in.scenario, i, j), reach_of(in.scenario, j, i)};
    for (;; ++level) {
      // rows: clearance of the pair, crowd rows of each, then (agents not at their goal) each
      // agent's barrier row
      SmallRows A(3 + ci + cj, 2 * D);
      SmallRhs b(3 + ci + cj);
      A.setZero();
      int m = 0;
      A.row(m) << -ri.b.u.transpose(), ri.b.u.transpose();
      b(m++) = o_.kappa * (ri.b.d - clearance_floor(in.scenario, i, j));
      for (int q = 0; q < ci; ++q) {
        A.row(m).template head<D>() = cai[q].transpose();
        b(m++) = cbi[q];
      }
      for (int q = 0; q < cj; ++q) {
        A.row(m).template tail<D>() = caj[q].transpose();
        b(m++) = cbj[q];
      }
      if (level < 2) {
        if (ri.b.e2 > 0.0) {
          A.row(m) << ri.b.g.transpose(), ri.b.h.transpose();
          b(m++) = level == 0 ? -ri.rate : 0.0;
        }
        if (rj.b.e2 > 0.0) {
          A.row(m) << rj.b.h.transpose(), rj.b.g.transpose();
          b(m++) = level == 0 ? -rj.rate : 0.0;
        }
      }
      const SmallRows Am = A.topRows(m);
      const SmallRhs bm = b.head(m);
      const double bound = 2.0 * (ri.v_nom.norm() + rj.v_nom.norm());
      // the speed limits join the rows, as for one agent (solve_single)
      bool ok = project_onto_polyhedron(w0, Am, bm, w), slowed = false, held = true;
      if (ok && ((limit[0] > 0.0 && w.template head<D>().norm() > limit[0]) ||
                 (limit[1] > 0.0 && w.template tail<D>().norm() > limit[1]))) {
        slowed = true;
        held = project_within_speed(w0, Am, bm, w, D, limit);
      }
      ok = ok && (held || level >= 2) &&
           (level > 0 || (!retreats<D>(w.template head<D>(), ri.b.e) && !retreats<D>(w.template tail<D>(), rj.b.e))) &&
           (level >= 2 || (w.template head<D>().norm() <= bound && w.template tail<D>().norm() <= bound)) &&
           (level >= 2 || (!delays_far<D>(w.template head<D>(), ri.v_nom, ri.b.e, limit[0], ri.b.d, reach[0]) &&
                           !delays_far<D>(w.template tail<D>(), rj.v_nom, rj.b.e, limit[1], rj.b.d, reach[1])));
      if (ok || level >= 2) {
        // level 2 is the pair's clearance and crowd rows, which w = 0 always meets
        if (!ok) w.setZero();
        if (ok && slowed) {
          ++stats.speed_limited;  // both agents' velocities move to the limit together
          ++stats_j.speed_limited;
          if (!held) ++stats.barrier_relaxed;
        }
        break;
      }
    }
    count_level(level, detour, stats);  // once for each agent of the pair
    count_level(level, detour, stats_j);
    row<D>(v.data(), i) = w.template head<D>();
    row<D>(v.data(), j) = w.template tail<D>();
    if (ri.b.e2 == 0.0) row<D>(v.data(), i).setZero();
    if (rj.b.e2 == 0.0) row<D>(v.data(), j).setZero();
  }

  // With the goal-directed nominal, the finite-time rate of B_i is kept only while it can be
  // met without moving away from the goal (e . v_i <= 0): B_i far from the goal is dominated by
  // the clearance term (docs/theory.md, Fact 3), and meeting its rate by fleeing a neighbour is what
  // stalls the paper's law between neighbours.
  template <int D, class V>
  bool retreats(const V& w, const Vec<D>& e) const {
    return o_.goal_nominal && e.dot(Vec<D>(w)) > 0.0;
  }

  // Under a speed limit, B's rows (levels 0 and 1) act on an agent whose barrier neighbour is
  // beyond the clearance radius only while they cost it no progress: a level whose solution
  // makes less progress towards the target than the nominal (-e . w < -e . v_nom) gives way.
  // Between distant agents B's rows only delayed: a head-on pair of random-20-64 at 5 m/s,
  // 14 m apart, held each other at 0.27 m/s for a second, until the deadlock's detour; an agent
  // of random-20-4 drove sideways at full speed for 1.4 s, its nearest 23 m away (stop 18).
  // Safety there is the clearance rows' and the certified step's; every such level is counted
  // as relaxed.
  template <int D, class V>
  static bool delays_far(const V& w, const Vec<D>& v_nom, const Vec<D>& e, double limit, double d, double reach) {
    return limit > 0.0 && d > reach && -e.dot(Vec<D>(w)) < (1.0 - 1e-9) * -e.dot(v_nom);
  }
  // the distance within which agent i's neighbour j gets clearance rows: clearance_radius for
  // agents of radius r, wider by their excess radii (an obstacle point has radius 0)
  double reach_of(const Scenario& s, std::size_t i, std::size_t j) const {
    const Params& p = s.params;
    return o_.clearance_radius + (s.radius_of(i) - p.r) + (j == BarrierNeighbor::kObstacle ? -p.r : s.radius_of(j) - p.r);
  }

  // The clearance rows aim at the pair's safety distance (1 + 1e-6): the projection meets its
  // rows up to a relative 1e-9, and this margin keeps a pair pressed against it from creeping
  // below it by that.
  static double clearance_floor(const Scenario& s, std::size_t i, std::size_t j) {
    return pair_safety(s, i, j) * (1.0 + 1e-6);
  }

  // the safety distance of i to its neighbour j, an agent or (kObstacle) its nearest obstacle point
  static double pair_safety(const Scenario& s, std::size_t i, std::size_t j) {
    return j == BarrierNeighbor::kObstacle ? s.obstacle_clearance(i) : s.safety_distance(i, j);
  }

  template <int D>
  static Vec<D> neighbor_position(const ControlInput& in, std::size_t i, std::size_t j) {
    return j == BarrierNeighbor::kObstacle ? Vec<D>(row<D>(in.neighborhood.obstacle[i].point, 0))
                                           : Vec<D>(row<D>(agent_position(in.scenario, in.state, j), 0));
  }

  void count_level(int level, bool detour, ControlStats& stats) const {
    if (o_.external_nominal) {  // B is not lbf's to keep: only a clearance row that failed counts
      if (level >= 3) ++stats.infeasible_events;
      return;
    }
    if (detour) return;  // a detour gives up the rate on purpose; counted as a deadlock
    if (level >= 1) ++stats.rate_relaxed;
    if (level >= 2) ++stats.barrier_relaxed;
    if (level >= 3) ++stats.infeasible_events;  // the exact clearance row could not be met
  }

  // With a limit an agent must progress by at most kProgressShare of what the limit allows in a
  // window (kProgressShare v_max window).
  static constexpr double kProgressShare = 0.02;
  // A detour under a limit lasts at most the windows in which the agent would go
  // kDetourReach d_c at full speed (and at least 4): a goal no way round reaches gets a fresh
  // detection, and a detour from where the agent is then.
  static constexpr double kDetourReach = 20.0;
  std::uint32_t detour_windows_most(const Scenario& s, double limit) const {
    return static_cast<std::uint32_t>(std::max(4.0, std::ceil(kDetourReach * s.params.d_c / (limit * o_.deadlock_window))));
  }

  // A window without progress is forgiven, at most kYieldWindows in a row, to an agent whose
  // nearest agent is moving on to its own goal meanwhile: it gives way by design (the pair's
  // rows let the other pass first) and is free once the other has passed.
  static constexpr std::uint32_t kYieldWindows = 2;

  // Deadlock bookkeeping, once per step: every deadlock_window seconds each moving agent must
  // have come closer to its goal by deadlock_progress (with a speed limit, at most
  // kProgressShare v_max window); if not, and it is not yielding (above), it detours for a
  // window, under a limit until it is closer than where the detour began (Bug's rule, below).
  // Reads every agent's progress first (nearest_progressing), then decides: the same for any order.
  template <int D>
  void update_deadlocks(const ControlInput& in, std::vector<Memory>& memory, std::vector<std::uint8_t>& nearest_progressing,
                        ControlStats& stats) const {
    const Scenario& s = in.scenario;
    const std::size_t n = s.N();
    const double t = in.state.t;
    auto error = [&](std::size_t i) { return (row<D>(in.state.x.data(), i) - row<D>(in.state.target.data(), i)).norm(); };
    // [m] the progress a window asks of an agent of speed limit `limit` (0: none)
    auto need_for = [&](double limit) {
      return limit > 0.0 ? std::min(o_.deadlock_progress, kProgressShare * limit * o_.deadlock_window) : o_.deadlock_progress;
    };
    // i's window (moving, on the leg it was begun on) ends now: read before the second pass
    // changes i's memory, and by it once nothing else has
    auto window_ends = [&](std::size_t i, const Memory& m) {
      return !in.state.arrived[i] && !std::isnan(m.check_time) && m.check_leg == in.state.leg[i] &&
             !(t - m.check_time < o_.deadlock_window);
    };
    // first pass, reading only: does i's nearest j approach its own goal fast enough to make a
    // window of i's count as giving way? j's rate [m/s] since its window began, from its memory
    // before any is updated (one byte per agent, not j's rate: 8); asked only of an agent whose
    // window ends now (the second pass's test, on memory it has not yet changed)
    nearest_progressing.resize(n);
    parallel_for(n, [&](std::size_t i) {
      const std::size_t j = in.neighborhood.nearest[i];
      bool gives_way = false;
      if (window_ends(i, memory[i]) && j < n && !in.state.arrived[j]) {
        const Memory& mj = memory[j];
        const bool counting = mj.check_leg == in.state.leg[j] && t > mj.check_time;
        const double rate = counting ? (mj.check_error - error(j)) / (t - mj.check_time) : 0.0;
        gives_way = rate * o_.deadlock_window >= need_for(s.speed_limit(i, o_.v_max));
      }
      nearest_progressing[i] = gives_way;
    });
    for (std::size_t i = 0; i < n; ++i) {
      Memory& m = memory[i];
      const double err = error(i);
      // a ghost's memory moves on as its own process's does; its counts are that process's
      ControlStats ghost_stats;
      ControlStats& counts = in.is_ghost(i) ? ghost_stats : stats;
      if (in.state.arrived[i]) {
        if (m.detoured) {
          ++counts.deadlocks_resolved;
          m.detoured = false;
        }
        continue;
      }
      if (std::isnan(m.check_time) || m.check_leg != in.state.leg[i]) {  // distances to another target
        m.check_time = t;
        m.check_error = err;
        m.check_leg = in.state.leg[i];
        continue;
      }
      m.detouring = m.detour_until - t > 0.0;
      if (!window_ends(i, m)) continue;
      const double limit = s.speed_limit(i, o_.v_max);
      const double need = need_for(limit);
      const bool progressed = m.check_error - err >= need;
      const std::size_t j = in.neighborhood.nearest[i];
      const bool yielding = !progressed && nearest_progressing[i];
      if (!yielding) m.yield_windows = 0;
      if (limit > 0.0 && m.detoured && !m.detouring && !(err < m.detour_error - need) &&
          m.detour_windows < detour_windows_most(s, limit)) {
        // Bug's rule: the detour goes on until the agent is closer to its goal than where it
        // began (a window's push round a pocket of arrived agents left it where the barrier
        // row led it back in: dense-400-5 at 5 m/s, stop 17); not counted again
        ++m.detour_windows;
        m.detour_until = t + o_.deadlock_window;
        m.detouring = true;  // deadlock_window > 0
      } else if (progressed && m.detoured && !m.detouring) {
        ++counts.deadlocks_resolved;
        m.detoured = false;
      } else if (yielding && !m.detouring && m.yield_windows < kYieldWindows) {
        ++m.yield_windows;
      } else if (!progressed && !m.detouring) {
        // the last detour ran out without freeing it: the next goes round the other way; so
        // does one detected again beside an arrived agent no closer to its goal than at the
        // last detection (a detour that ended 1.1 m closer, in a dead end of a pocket of
        // arrived agents, shuttled agent 296 of dense-400-5 at 1 m/s between it and the
        // pocket's middle for 600 s). Beside moving agents, which free the way in their time,
        // it turned agents of a doorway's queue to and fro: doorway-40 at 2 m/s, 40 -> 31 home
        const bool still = j >= n || in.state.arrived[j];
        if (m.detoured || (still && err >= m.detection_error - need)) m.sense = static_cast<std::int8_t>(-m.sense);
        m.detection_error = err;
        ++counts.deadlocks_detected;
        m.detoured = true;
        m.detour_until = t + o_.deadlock_window;
        m.detouring = true;  // deadlock_window > 0
        m.detour_error = err;
        m.detour_windows = 1;
        m.yield_windows = 0;
      }
      m.check_time = t;
      m.check_error = err;
    }
  }

  LbfOptions o_;
  double excess_ = 0.0;   ///< the scenario's largest r_j - r [m]
  bool uniform_ = true;   ///< every agent has radius r (crowd rows ordered by distance alone)
};

}  // namespace

ControllerInfo controller_lbf() {
  using O = OptionSpec;
  return {
      "lbf",
      "well-posed: the paper's barrier and rate as constraints, exact neighbour velocities",
      {O::choice("neighbor_velocity", {"simultaneous", "previous"},
                 "v_j: the neighbours' velocities at the same instant (a mutual pair solved jointly), or the last step's"),
       O::number("kappa", "5", 1e-9, 1e9, "clearance gain [1/s]: d/dt d >= -kappa (d - d_c)"),
       O::number("v_max", "0 (none)", 0.0, 1e12, "speed limit [m/s] of agents that give none of their own; 0: none"),
       O::number("max_speed", "0 (none)", 0.0, 1e12, "the same limit under the name the baselines give it"),
       O::number("deadlock_window", "1", 1e-9, 1e9, "[s] window of the progress check"),
       O::number("deadlock_progress", "0.1", 0.0, 1e9, "[m] an agent that gets less closer to its goal in a window is deadlocked"),
       O::choice("nominal", {"goal", "barrier", "external"},
                 "v_nom: the finite-time law towards the goal, the paper's gradient -k1 ||g||^(alpha-1) g, or the "
                 "caller's own each step (Simulation::set_nominal; then only the clearance rows are kept)"),
       O::number("sidestep", "35 (0 among obstacles)", 0.0, 1e12,
                 "[m] under a limit: a moving nearest agent on a collision course, closing at v_max within this gap, turns the nominal to the left of "
                 "the way to the goal (closing slower: a gap as much shorter); 0: none"),
       O::number("clearance_radius", "2 d_c", 0.0, 1e12, "[m] agents closer than this get a clearance row")
           .at_least("d_c", [](const Scenario& s) { return s.params.d_c; })},
      [](const Scenario& s, const OptionReader& o) {
        LbfOptions opt;
        opt.simultaneous = o.choice("neighbor_velocity") == "simultaneous";
        opt.kappa = o.number("kappa", opt.kappa);
        // max_speed: the name orca, cbf-qp and apf give their limit (a suite can set one for all)
        if (o.has("v_max") && o.has("max_speed"))
          o.fail("max_speed", "the same limit as options.v_max: give one of them");
        opt.v_max = o.number("max_speed", o.number("v_max", opt.v_max));
        opt.deadlock_window = o.number("deadlock_window", opt.deadlock_window);
        opt.deadlock_progress = o.number("deadlock_progress", opt.deadlock_progress);
        opt.clearance_radius = o.number("clearance_radius", 2.0 * s.params.d_c);
        // the sidestep by default in open space only: among obstacles it lost agents between
        // pillars (pillars-100 at 2 m/s 1750 -> 1713 of 2000 home, pillars-20 18 of 20), stop 25
        opt.sidestep = o.number("sidestep", s.has_obstacles() ? 0.0 : opt.sidestep);
        opt.goal_nominal = o.choice("nominal") == "goal";
        opt.external_nominal = o.choice("nominal") == "external";
        return std::make_unique<Lbf>(s, opt);
      }};
}

}  // namespace ftnav
