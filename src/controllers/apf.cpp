// apf: artificial potential field (Khatib, "Real-time obstacle avoidance for manipulators and
// mobile robots", IJRR 5(1), 1986), for single integrators: the velocity is the negative
// gradient of the potential, u_i = -grad U_att - sum_j grad U_rep,j, then limited.
//
// Attraction (the quadratic/conic blend of Latombe's "Robot Motion Planning", ch. 7), m/s:
//   e = x_i - tau_i
//   F_att = -k_att e                          if ||e|| <= d*   (quadratic well near the goal)
//         = -k_att d* e / ||e||               otherwise        (conic far away: bounded pull)
// with d* = attractive_radius; the default d* = max_speed / k_att makes the far pull exactly
// max_speed, so attraction and the speed limit share one scale. F_att is also capped at
// ||e|| / dt, so the pull alone never carries an agent past its goal in one step.
//
// Repulsion from every agent j (kinetic or static) whose clearance rho is below rho0 (Khatib's
// FIRAS potential, with rho the distance to the obstacle's surface), m/s:
//   rho = max(||x_i - x_j|| - d_c, rho_floor)   [m], clearance to the safety distance
//   F_rep = k_rep (1/rho - 1/rho0) (1/rho^2) grad rho,   grad rho = (x_i - x_j) / ||x_i - x_j||
// The floor keeps F_rep finite at and inside the safety distance (at rho_floor = 1e-3 m it is
// about 1e9 k_rep, which the speed limit turns into "straight away at max_speed"). Coincident
// centres (no direction) contribute nothing and count as a singular event.
//
//   u_i = F_att + sum_j F_rep,j,  scaled down to ||u_i|| <= max_speed.
//
// Defaults (Khatib gives no numbers; chosen once, in the units of ftnav's scenarios):
//   k_att = 1 1/s (as cbf-qp's nominal gain), max_speed = 5 m/s (as cbf-qp), rho0 = d_c = 2 m
//   (influence out to a centre distance of 2 d_c), k_rep = 1 m^4/s (a head-on pair balances
//   the 5 m/s pull at a clearance of about 0.53 m), rho_floor = 1e-3 m.
// A potential field has local minima (a symmetric head-on pair stops facing each other); this
// baseline keeps them: it is the method as published.
#include <algorithm>
#include <cmath>
#include <vector>

#include "agent_key.hpp"
#include "controller_impl.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/vec.hpp"
#include "neighbors.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {

struct ApfOptions {
  double k_att = 1.0;              ///< attractive gain [1/s], > 0
  double attractive_radius = 5.0;  ///< d*: quadratic inside, conic outside [m], > 0
  bool attractive_given = false;   ///< d* given; else each agent's max_speed / k_att
  double k_rep = 1.0;              ///< repulsive gain [m^4/s], >= 0
  double rho0 = 2.0;               ///< influence clearance [m], > rho_floor
  double rho_floor = 1e-3;         ///< smallest clearance used in F_rep [m], > 0
  double max_speed = 5.0;          ///< speed limit [m/s], > 0
};

// scratch of one run
struct ApfWorkspace final : ControllerWorkspaceOf<ApfWorkspace> {
  explicit ApfWorkspace(const Scenario&) {}
  PerThread<std::vector<std::size_t>> neighbours;  ///< per thread: agents within d_c + rho0
  ThreadStats thread_stats;                         ///< counters of each thread during compute()
};

class Apf final : public ControllerImpl<Apf, ApfWorkspace> {
 public:
  Apf(const Scenario& s, const ApfOptions& o) : o_(o), excess_(s.largest_excess()) {}
  std::string_view name() const override { return "apf"; }
  // repulsion from clearances below rho0: centres within d_c + rho0, grown by both radii over r
  double interaction_range(const Scenario& s) const override { return s.params.d_c + 2.0 * excess_ + o_.rho0; }
  bool uses_barrier() const override { return false; }
  // ControllerImpl calls it with the scenario's dimension
  template <int D>
  void run(const ControlInput& in, ApfWorkspace& w, std::span<double> v, ControlStats& stats) const {
    const Scenario& s = in.scenario;
    const Params& p = s.params;
    // every agent from the state at t alone: split over the threads, each with its own
    // scratch and counters
    w.neighbours.prepare();
    w.thread_stats.reset();
    parallel_for(s.N(), [&](std::size_t i) {
      std::vector<std::size_t>& neighbours_ = w.neighbours.mine();
      ControlStats& stats = w.thread_stats.mine();
      auto out = row<D>(v.data(), i);
      if (in.state.arrived[i] || in.is_ghost(i)) {
        out.setZero();
        return;
      }
      const Vec<D> x_i = row<D>(in.state.x.data(), i);
      const Vec<D> e = x_i - row<D>(in.state.target.data(), i);
      const double dist = e.norm();

      // attraction: quadratic within d*, conic beyond, never past the goal in one step; d* is
      // the option, or (by default) the agent's limit / k_att
      const double max_speed = s.speed_limit(i, o_.max_speed);
      const double d_star = o_.attractive_given ? o_.attractive_radius : max_speed / o_.k_att;
      Vec<D> u = dist <= d_star ? Vec<D>(-o_.k_att * e) : Vec<D>(-o_.k_att * d_star / dist * e);
      const double pull = u.norm(), pull_cap = dist / p.dt;
      if (pull > pull_cap) u *= pull_cap / pull;

      // repulsion from every agent with clearance below rho0, summed in id order (src/agent_key.hpp)
      neighbours_.clear();
      // (the pair's clearance: its distance less its safety distance, d_c for radius r)
      const double excess_i = s.radius_of(i) - p.r;
      in.grid.for_each_within(x_i.data(), p.d_c + excess_i + excess_ + o_.rho0, [&](std::size_t j, double) {
        if (j != i) neighbours_.push_back(j);
      });
      std::sort(neighbours_.begin(), neighbours_.end(),
                [&](std::size_t a, std::size_t b) { return agent_before(in.state.id, a, b); });
      for (const std::size_t j : neighbours_) {
        const Vec<D> dx = x_i - row<D>(agent_position(s, in.state, j), 0);
        const double d = dx.norm();
        if (d == 0.0) {
          ++stats.singular_events;
          continue;
        }
        const double rho = std::max(d - s.safety_distance(i, j), o_.rho_floor);
        if (rho >= o_.rho0) continue;
        u += o_.k_rep * (1.0 / rho - 1.0 / o_.rho0) / (rho * rho) / d * dx;
      }

      // and from every obstacle part with clearance below rho0 (a static point of radius 0:
      // the clearance is its distance less the obstacle clearance), along its outward normal
      const double c_i = s.obstacle_clearance(i);
      in.obstacles.for_each_near(x_i.data(), c_i + o_.rho0, [&](const ObstacleContact& c) {
        const double rho = std::max(c.distance - c_i, o_.rho_floor);
        if (rho < o_.rho0) u += o_.k_rep * (1.0 / rho - 1.0 / o_.rho0) / (rho * rho) * Vec<D>(row<D>(c.normal, 0));
      });

      const double speed = u.norm();
      if (speed > max_speed) u *= max_speed / speed;
      out = u;
    });
    w.thread_stats.sum_into(stats);
  }

 private:

  ApfOptions o_;
  double excess_ = 0.0;  ///< the scenario's largest r_j - r [m]
};

}  // namespace

ControllerInfo controller_apf() {
  using O = OptionSpec;
  return {"apf",
          "artificial potential field (Khatib 1986): attraction to the goal, repulsion within rho0",
          {O::number("k_att", "1", 1e-9, 1e9, "[1/s] attractive gain"),
           O::number("attractive_radius", "max_speed / k_att", 1e-9, 1e12, "[m] d*: quadratic inside, conic outside"),
           O::number("k_rep", "1", 0.0, 1e12, "[m^4/s] repulsive gain"),
           O::number("rho0", "d_c", 0.0, 1e6, "[m] influence clearance")
               .at_least("rho_floor (1 + 1e-9)", [](const Scenario& s) {
                 // rho_floor as given, else its default (an out-of-range rho_floor fails on its own)
                 const nlohmann::json& opt = options_for(s, "apf");
                 const auto& f = opt.contains("rho_floor") ? opt["rho_floor"] : nlohmann::json(1e-3);
                 return (f.is_number() ? f.get<double>() : 1e-3) * (1.0 + 1e-9);
               }),
           O::number("rho_floor", "1e-3", 1e-12, 1e6, "[m] smallest clearance used in the repulsion")
               .at_most("rho0 / (1 + 1e-9)", [](const Scenario& s) {
                 const nlohmann::json& opt = options_for(s, "apf");
                 const auto& r = opt.contains("rho0") ? opt["rho0"] : nlohmann::json(s.params.d_c);
                 return (r.is_number() ? r.get<double>() : s.params.d_c) / (1.0 + 1e-9);
               }),
           O::number("max_speed", "5", 1e-9, 1e9, "[m/s] speed limit")},
          [](const Scenario& s, const OptionReader& options) {
            ApfOptions o;
            o.k_att = options.number("k_att", o.k_att);
            o.max_speed = options.number("max_speed", o.max_speed);
            o.attractive_given = options.has("attractive_radius");
            o.attractive_radius = options.number("attractive_radius", o.max_speed / o.k_att);
            o.k_rep = options.number("k_rep", o.k_rep);
            o.rho_floor = options.number("rho_floor", o.rho_floor);
            o.rho0 = options.number("rho0", s.params.d_c);  // > rho_floor: both specs say so
            return std::make_unique<Apf>(s, o);
          }};
}

}  // namespace ftnav
