// orca: Optimal Reciprocal Collision Avoidance (van den Berg, Guy, Lin, Manocha, "Reciprocal
// n-body collision avoidance", ISRR 2011), in 2D and 3D; the half-spaces and the linear
// programs are in orca_lp.{hpp,cpp}. RVO2 and RVO2-3D are the reference implementations.
//
// For every kinetic agent i that has not arrived, from the state at time t:
//   1. neighbours: kinetic agents within neighbor_dist of x_i, the max_neighbors nearest kept;
//      static agents whose disk can be reached within time_horizon_obst at max_speed (RVO2's
//      obstacle range), all kept, not counted in max_neighbors (as RVO2's obstacles). Both
//      nearest first, ties to the lowest index, so results are deterministic;
//   2. one ORCA half-space per neighbour j, from the current velocities (state.v, the velocity
//      applied over the last step, RVO2's v^opt = v):
//        kinetic j still moving:  responsibility 1/2 (j avoids too), horizon time_horizon
//        kinetic j arrived:       an obstacle (it holds its goal): responsibility 1, v_j = 0,
//                                 horizon time_horizon
//        static j:                a non-reciprocal agent (RVO2's obstacles are polygons; here
//                                 they are disks): responsibility 1, v_j = 0, horizon
//                                 time_horizon_obst
//      and before them the scenario's obstacles and a box workspace's walls
//      (solvers/orca_obstacles.{hpp,cpp}), every part within RVO2's obstacle range
//      time_horizon_obst max_speed + R_o of x_i (R_o below), horizon time_horizon_obst:
//        polygon, segment (2D): RVO2's obstacle lines (its Agent::computeNewVelocity): each edge
//                   seen from outside, nearest first, skipped when earlier lines already cover
//                   it; a line through 0 in a collision with a vertex or the edge, else v_i
//                   projected onto the edge's truncated velocity obstacle (cut-off at
//                   1 / time_horizon_obst, legs by RVO2's convexity rules). A segment is a loop
//                   of two vertices. Centre inside a polygon (RVO2 sees no edge from there):
//                   the line through 0 across its nearest edge's outward normal (no deeper);
//        circle (2D), sphere (3D): a static disk (ball) of the obstacle's radius, combined
//                   radius r_o + R_o, v = 0, responsibility 1;
//        box (2D, 3D), wall of a box workspace: its point nearest x_i (ObstacleContact) as a
//                   static agent of radius 0, combined radius R_o; centre inside the box or
//                   beyond the wall: the line through 0 across the outward normal;
//      in this order (each nearest first, ties to the lowest part). Obstacles come first and
//      stay hard when the program is infeasible (as RVO2's obstacle lines do); in an overlap
//      the half-space asks to separate within one step dt;
//   3. preferred velocity: towards tau_i at speed min(pref_speed, ||tau_i - x_i|| / dt), so it
//      never overshoots the goal within one step (pref_speed: max_speed unless given);
//   4. the program: the velocity nearest the preferred one in every half-space with speed
//      <= max_speed; if there is none, the one of least largest violation (orca_lp.hpp).
//
// Radii. ORCA plans with `radius` rho (default d_c / 2), not with the physical r: it then
// keeps centres 2 rho = d_c apart, the safety distance every ftnav controller is judged by
// (safety_violations counts centres closer than d_c, success needs none). Planning with r
// would let ORCA bring centres to 2r < d_c, every close pass a safety violation. It is ORCA
// for agents inflated by rho - r; a static agent of radius r_s is inflated by the same margin,
// so the centre distance ORCA keeps from it is max(rho, r_s + 2 rho - r). radius = r is RVO2's.
// Against an obstacle the safety distance is obstacle_clearance(i) = d_c + (r_i - r) - r (a
// static neighbour of radius 0), so by the same rule agent i plans with R_o = rho_i + (rho - r)
// (at least rho_i): `obstacle_radius`, default max(rho, 2 rho - r) for radius r, plus r_i - r.
// radius = obstacle_radius = r is RVO2's (tests/orca_test.cpp sets both to RVO2's radius).
// Without obstacles and walls nothing of this runs: results are as before bit for bit.
// Agent-steps whose program was infeasible count in ControlStats::infeasible_events.
#include <algorithm>
#include <cmath>
#include <vector>

#include "solvers/orca_lp.hpp"
#include "solvers/orca_obstacles.hpp"
#include "agent_key.hpp"
#include "controller_impl.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/error.hpp"
#include "neighbors.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {

/// ORCA's parameters, as in RVO2 (its Circle example's values are the defaults).
struct OrcaOptions {
  double neighbor_dist = 15.0;      ///< neighbours are searched this far from x_i [m], >= 0;
                                    ///< the larger, the longer the running time
  std::size_t max_neighbors = 10;   ///< at most this many nearest neighbours are used, >= 0;
                                    ///< the larger, the longer the running time
  double time_horizon = 10.0;       ///< tau against kinetic agents [s], > 0: velocities are
                                    ///< safe for this long; the larger, the earlier agents react
  double time_horizon_obst = 10.0;  ///< tau against static agents and obstacles [s], > 0
  double max_speed = 2.0;           ///< speed limit [m/s], >= 0
  double pref_speed = 2.0;          ///< preferred speed [m/s], in [0, max_speed]; max_speed
                                    ///< unless given (RVO2's Circle example uses 1)
  bool pref_given = false;          ///< pref_speed was given (else each agent prefers its limit)
  double radius = 0.0;              ///< radius ORCA plans with [m], > 0; d_c / 2 unless given;
                                    ///< an agent of its own radius r_i plans with radius + r_i - r
  double obstacle_radius = 0.0;     ///< radius ORCA plans with against obstacles [m], > 0;
                                    ///< max(radius, 2 radius - r) unless given; an agent of its
                                    ///< own radius r_i plans with obstacle_radius + r_i - r
};

struct Candidate {
  double d2;          ///< squared distance [m^2]
  std::size_t j;      ///< agent index: kinetic j < N, static j - N
  std::uint64_t key;  ///< the order of ties: agent_key (by id, then static agents by index)
  bool operator<(const Candidate& o) const { return d2 < o.d2 || (d2 == o.d2 && key < o.key); }
};

// scratch of one run: a slot per thread, reused across agents and steps
struct OrcaWorkspace final : ControllerWorkspaceOf<OrcaWorkspace> {
  explicit OrcaWorkspace(const Scenario&) {}
  struct Scratch {
    std::vector<Candidate> near, statics;
    std::vector<orca::HalfSpace<2>> h2;
    std::vector<orca::HalfSpace<3>> h3;
    orca::ObstacleScratch<2> o2;
    orca::ObstacleScratch<3> o3;
    template <int D>
    std::vector<orca::HalfSpace<D>>& half_spaces() {
      if constexpr (D == 2) return h2; else return h3;
    }
    template <int D>
    orca::ObstacleScratch<D>& obstacles() {
      if constexpr (D == 2) return o2; else return o3;
    }
  };
  PerThread<Scratch> scratch;
  ThreadStats thread_stats;  ///< counters of each thread during compute()
};

class Orca final : public ControllerImpl<Orca, OrcaWorkspace> {
 public:
  Orca(const Scenario& s, const OrcaOptions& o) : o_(o), loops_(s.obstacles) {
    // one grid query per agent reaches every kinetic and static neighbour it may use: the
    // fastest agent of the largest radius (an over-estimate for the others)
    double fastest = o_.max_speed, largest = s.params.r;
    for (std::size_t i = 0; i < s.N(); ++i) {
      fastest = std::max(fastest, s.speed_limit(i, o_.max_speed));
      largest = std::max(largest, s.radius_of(i));
    }
    query_radius_ = o_.neighbor_dist;
    for (std::size_t k = 0; k < s.M(); ++k)
      query_radius_ = std::max(query_radius_, o_.time_horizon_obst * fastest + static_combined_radius(s, largest, k));
  }
  std::string_view name() const override { return "orca"; }
  // kinetic neighbours, arrived ones too, within neighbor_dist (the static ones, farther, are
  // the model's)
  double interaction_range(const Scenario&) const override { return o_.neighbor_dist; }
  bool uses_barrier() const override { return false; }

  // Over 80 lines: the per-agent stages of RVO2's computeNewVelocity (neighbours, half-spaces,
  // preferred velocity, program) in its order, in the one parallel loop.
  // ControllerImpl calls it with the scenario's dimension
  template <int D>
  void run(const ControlInput& in, OrcaWorkspace& w, std::span<double> v, ControlStats& stats) const {
    const Scenario& s = in.scenario;
    const State& st = in.state;
    const Params& p = s.params;
    const std::size_t n = s.N();
    // every agent from the state at t alone (RVO2's doStep): split over the threads, each
    // with its own scratch and counters
    w.scratch.prepare();
    w.thread_stats.reset();
    parallel_for(n, [&](std::size_t i) {
      OrcaWorkspace::Scratch& sc = w.scratch.mine();
      std::vector<Candidate>& near_ = sc.near;
      std::vector<Candidate>& statics_ = sc.statics;
      std::vector<orca::HalfSpace<D>>& h = sc.template half_spaces<D>();
      ControlStats& stats = w.thread_stats.mine();
      if (st.arrived[i] || in.is_ghost(i)) {
        row<D>(v.data(), i).setZero();
        return;
      }
      const Vec<D> x_i = row<D>(st.x.data(), i);
      const Vec<D> v_i = row<D>(st.v.data(), i);
      const double max_speed = s.speed_limit(i, o_.max_speed), rho_i = rho(s, i), r_i = s.radius_of(i);

      // stage: neighbours. Kinetic: the max_neighbors nearest within neighbor_dist. Static:
      // every one whose disk can be reached within time_horizon_obst at max_speed (RVO2's
      // obstacle range, not counted in max_neighbors, so a dense fence cannot crowd out agents).
      // Both nearest first, ties to the lowest id (src/agent_key.hpp).
      near_.clear();
      statics_.clear();
      in.grid.for_each_within(x_i.data(), query_radius_, [&](std::size_t j, double d2) {
        if (j == i) return;
        if (j < n) {
          if (o_.max_neighbors > 0 && d2 <= o_.neighbor_dist * o_.neighbor_dist) near_.push_back({d2, j, agent_key(in.state.id, j)});
        } else {
          const double reach = o_.time_horizon_obst * max_speed + static_combined_radius(s, r_i, j - n);
          if (d2 <= reach * reach) statics_.push_back({d2, j, agent_key(in.state.id, j)});
        }
      });
      if (near_.size() > o_.max_neighbors) {
        std::nth_element(near_.begin(), near_.begin() + static_cast<std::ptrdiff_t>(o_.max_neighbors),
                         near_.end());
        near_.resize(o_.max_neighbors);
      }
      std::sort(near_.begin(), near_.end());
      std::sort(statics_.begin(), statics_.end());
      near_.insert(near_.begin(), statics_.begin(), statics_.end());

      // stage: ORCA half-spaces, obstacles first (the scenario's, then static or arrived agents)
      h.clear();
      if (!in.obstacles.empty())
        orca::obstacle_half_spaces<D>(s, in.obstacles, loops_, x_i, v_i,
                                      {rho_obstacle(s, i), max_speed, o_.time_horizon_obst, p.dt},
                                      sc.template obstacles<D>(), h);
      std::size_t hard_count = 0;
      for (int pass = 0; pass < 2; ++pass) {
        for (const Candidate& c : near_) {
          const bool obstacle = c.j >= n || st.arrived[c.j];
          if (obstacle != (pass == 0)) continue;
          const Vec<D> rel_pos = Vec<D>(row<D>(agent_position(s, st, c.j), 0)) - x_i;
          if (!obstacle) {
            const Vec<D> v_j = row<D>(st.v.data(), c.j);
            h.push_back(orca::orca_half_space<D>(rel_pos, Vec<D>(v_i - v_j), rho_i + rho(s, c.j),
                                                 o_.time_horizon, p.dt, 0.5, v_i));
          } else {
            const bool is_static = c.j >= n;
            const double combined = is_static ? static_combined_radius(s, r_i, c.j - n) : rho_i + rho(s, c.j);
            h.push_back(orca::orca_half_space<D>(rel_pos, v_i, combined,
                                                 is_static ? o_.time_horizon_obst : o_.time_horizon,
                                                 p.dt, 1.0, v_i));
          }
        }
        if (pass == 0) hard_count = h.size();
      }

      // stage: preferred velocity, towards the goal, never past it within one step
      const Vec<D> to_goal = Vec<D>(row<D>(in.state.target.data(), i)) - x_i;
      const double dist = to_goal.norm();
      // the preferred speed: the option, or (by default) the agent's limit
      const double pref = o_.pref_given ? std::min(o_.pref_speed, max_speed) : max_speed;
      const Vec<D> v_pref = dist > 0.0 ? Vec<D>((std::min(pref, dist / p.dt) / dist) * to_goal) : Vec<D>::Zero();

      // stage: the linear program
      Vec<D> v_new;
      const orca::Outcome outcome = orca::orca_velocity<D>(
          std::span<const orca::HalfSpace<D>>(h), hard_count, max_speed, v_pref, v_new);
      if (outcome != orca::Outcome::feasible) ++stats.infeasible_events;
      row<D>(v.data(), i) = v_new;
    });
    w.thread_stats.sum_into(stats);
  }

 private:

  /// The radius ORCA plans agent i with [m]: rho + (r_i - r), its own radius inflated by the
  /// margin rho - r, so that a pair keeps rho_i + rho_j = r_i + r_j + 2 rho - 2 r apart (its
  /// safety distance at the default rho = d_c / 2).
  double rho(const Scenario& s, std::size_t i) const { return o_.radius + (s.radius_of(i) - s.params.r); }

  /// The radius ORCA plans agent i with against obstacles [m]: obstacle_radius + (r_i - r); by
  /// default max(rho_i, rho_i + (rho - r)), i.e. r_i + m at rho = d_c / 2: its obstacle clearance.
  double rho_obstacle(const Scenario& s, std::size_t i) const {
    return o_.obstacle_radius + (s.radius_of(i) - s.params.r);
  }

  /// Centre distance ORCA keeps between an agent of radius r_i and static agent k [m]: rho_i
  /// plus r_s inflated by the same margin rho - r, i.e. r_s + 2 rho_i - r_i (at least rho_i).
  double static_combined_radius(const Scenario& s, double r_i, std::size_t k) const {
    const double rho_i = o_.radius + (r_i - s.params.r);
    return std::max(rho_i, s.static_radius[k] + 2.0 * rho_i - r_i);
  }

  OrcaOptions o_;
  orca::ObstacleLoops loops_;  ///< the polygons and segments as RVO2's vertex loops
  double query_radius_ = 0.0;  ///< [m] one grid query reaches every neighbour an agent may use
};

}  // namespace

ControllerInfo controller_orca() {
  using O = OptionSpec;
  return {"orca",
          "Optimal Reciprocal Collision Avoidance (van den Berg et al. 2011), as RVO2",
          {O::number("neighbor_dist", "15", 0.0, 1e6, "[m] kinetic neighbours are searched this far"),
           O::number("max_neighbors", "10", 0.0, 1e6, "at most this many nearest kinetic neighbours (whole number)"),
           O::number("time_horizon", "10", 1e-6, 1e6, "[s] tau against kinetic agents"),
           O::number("time_horizon_obst", "10", 1e-6, 1e6, "[s] tau against static agents and obstacles"),
           O::number("max_speed", "2", 0.0, 1e6, "[m/s] speed limit"),
           O::number("pref_speed", "max_speed", 0.0, 1e6, "[m/s] preferred speed")
               .at_most("max_speed", [](const Scenario& s) {
                 const nlohmann::json& opt = options_for(s, "orca");
                 const auto& m = opt.contains("max_speed") ? opt["max_speed"] : nlohmann::json(2.0);
                 return m.is_number() ? m.get<double>() : 2.0;
               }),
           O::number("radius", "d_c / 2", 1e-6, 1e6, "[m] the radius ORCA plans with"),
           O::number("obstacle_radius", "max(radius, 2 radius - r)", 1e-6, 1e6,
                     "[m] the radius ORCA plans with against obstacles")},
          [](const Scenario& s, const OptionReader& options) {
            OrcaOptions o;
            o.neighbor_dist = options.number("neighbor_dist", o.neighbor_dist);
            const double k = options.number("max_neighbors", static_cast<double>(o.max_neighbors));
            if (k != std::floor(k)) options.fail("max_neighbors", "must be a whole number");
            o.max_neighbors = static_cast<std::size_t>(k);
            o.time_horizon = options.number("time_horizon", o.time_horizon);
            o.time_horizon_obst = options.number("time_horizon_obst", o.time_horizon_obst);
            o.max_speed = options.number("max_speed", o.max_speed);
            o.pref_given = options.has("pref_speed");
            o.pref_speed = options.number("pref_speed", o.max_speed);
            o.radius = options.number("radius", 0.5 * s.params.d_c);
            o.obstacle_radius = options.number("obstacle_radius", std::max(o.radius, 2.0 * o.radius - s.params.r));
            return std::make_unique<Orca>(s, o);
          }};
}

}  // namespace ftnav
