// lbf-paper: the paper's controller, eq. 5, literally.
//
//   v_i = -k1 ||g||^(alpha-1) g + gamma v_j,   gamma = 1 - 2 (e . v_j) / (x0 (g . v_j))
//   v_i = 0 at the goal
//
// j is the nearest agent (kinetic or static, ties to the lowest index) and v_j its velocity
// as sensed: by default the velocity it applied over the previous step (0 for static agents
// and at t = 0); with neighbor_velocity = "simultaneous", the velocity j gets at this very
// instant (docs/theory.md, Fact 6): agents are solved in the order of neighbor_order (a follower after
// the agent it looks at), and a mutual nearest pair, whose two equations are rational in
// (v_i, v_j), by fixed-point iteration v_i <- f_i(v_j), v_j <- f_j(v_i) from the gradient
// terms, up to 100 rounds or a relative change of 1e-12; a pair that does not converge keeps
// its last iterate and counts one singular event per agent. Where g . v_j is numerically zero (|g . v_j| <= 1e-12 ||g|| ||v_j||) the division
// is not done: the compensation term is dropped for that agent in that step and a singular
// event is counted. Nothing else guards it: near-zero divisors give the huge speeds that
// docs/theory.md, Fact 1 describes, and that is what this controller is for.
#include <cmath>

#include "ftnav/barrier.hpp"
#include "solvers/neighbor_order.hpp"
#include "controller_impl.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/error.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {

// scratch of one run
struct LbfPaperWorkspace final : ControllerWorkspaceOf<LbfPaperWorkspace> {
  explicit LbfPaperWorkspace(const Scenario&) {}
  ThreadStats thread_stats;  ///< counters of each thread during compute()
  TaskOrder order;                           ///< the step's tasks (no levels: solved in order)
  std::vector<std::size_t> barrier_nearest;  ///< (N) with obstacles: each agent's B neighbour
  std::size_t memory_bytes() const override { return order.memory_bytes() + capacity_bytes(barrier_nearest); }
};

class LbfPaper final : public ControllerImpl<LbfPaper, LbfPaperWorkspace> {
 public:
  explicit LbfPaper(bool simultaneous) : simultaneous_(simultaneous) {}
  std::string_view name() const override { return "lbf-paper"; }
  bool splits_across_ranks() const override { return !simultaneous_; }
  bool uses_barrier() const override { return true; }
  // ControllerImpl calls it with the scenario's dimension
  template <int D>
  void run(const ControlInput& in, LbfPaperWorkspace& w, std::span<double> v, ControlStats& stats) const {
    const Scenario& s = in.scenario;
    const Params& p = s.params;
    const std::size_t n = s.N();
    if (simultaneous_) {
      run_simultaneous<D>(in, w, v, stats);
      return;
    }
    // every agent from the state at t alone: independent, split over the threads
    ThreadStats& thread_stats_ = w.thread_stats;
    thread_stats_.reset();
    parallel_for(n, [&](std::size_t i) {
      if (in.is_ghost(i)) {
        row<D>(v.data(), i).setZero();
        return;
      }
      const BarrierNeighbor nb = barrier_neighbor(s, in.state, in.neighborhood, i);
      const Vec<D> v_j = nb.j < n ? Vec<D>(row<D>(in.state.v.data(), nb.j)) : Vec<D>::Zero();
      const BarrierTerms<D> b = barrier_terms<D>(row<D>(in.state.x.data(), i), row<D>(in.state.target.data(), i),
                                                 row<D>(nb.position, 0), nb.safety_distance, p.eps);
      row<D>(v.data(), i) = velocity<D>(p, b, v_j, thread_stats_.mine());
    });
    thread_stats_.sum_into(stats);
  }

 private:

  template <int D>
  BarrierTerms<D> terms(const ControlInput& in, std::size_t i, std::size_t j) const {
    if (j == BarrierNeighbor::kObstacle) {  // its nearest obstacle point
      const BarrierNeighbor nb = barrier_neighbor(in.scenario, in.state, in.neighborhood, i);
      return barrier_terms<D>(row<D>(in.state.x.data(), i), row<D>(in.state.target.data(), i), row<D>(nb.position, 0),
                              nb.safety_distance, in.scenario.params.eps);
    }
    const Vec<D> x_j = row<D>(agent_position(in.scenario, in.state, j), 0);
    return barrier_terms<D>(row<D>(in.state.x.data(), i), row<D>(in.state.target.data(), i), x_j,
                            in.scenario.safety_distance(i, j), in.scenario.params.eps);
  }

  // Serial: a follower needs the velocity of the agent it looks at, computed before it.
  template <int D>
  void run_simultaneous(const ControlInput& in, LbfPaperWorkspace& w, std::span<double> v,
                        ControlStats& stats) const {
    const std::size_t n = in.scenario.N();
    const Params& p = in.scenario.params;
    const std::vector<std::size_t>* nearest = &in.neighborhood.nearest;
    if (!in.neighborhood.obstacle.empty()) {
      w.barrier_nearest.resize(n);
      for (std::size_t i = 0; i < n; ++i) w.barrier_nearest[i] = barrier_neighbor(in.scenario, in.state, in.neighborhood, i).j;
      nearest = &w.barrier_nearest;
    }
    neighbor_order(n, *nearest, in.state.arrived, w.order, in.state.id);
    for (std::size_t k = 0; k < n * D; ++k) v[k] = 0.0;  // arrived agents
    for (const NeighborTask& t : w.order.tasks) {
      const std::size_t i = t.i(), j = t.j();
      const BarrierTerms<D> bi = terms<D>(in, i, j);
      if (t.kind != NeighborTask::kPair) {
        const Vec<D> v_j = t.kind == NeighborTask::kFollower ? Vec<D>(row<D>(v.data(), j)) : Vec<D>::Zero();
        row<D>(v.data(), i) = velocity<D>(p, bi, v_j, stats);
        continue;
      }
      const BarrierTerms<D> bj = terms<D>(in, j, i);
      ControlStats scratch;  // the iterations' own singular events are not the result's
      Vec<D> vi = velocity<D>(p, bi, Vec<D>::Zero(), scratch), vj = velocity<D>(p, bj, vi, scratch);
      bool converged = false;
      for (int round = 0; round < 100 && !converged; ++round) {
        const Vec<D> vi_new = velocity<D>(p, bi, vj, scratch);
        const Vec<D> vj_new = velocity<D>(p, bj, vi_new, scratch);
        const double change = (vi_new - vi).norm() + (vj_new - vj).norm();
        converged = std::isfinite(change) && change <= 1e-12 * (vi_new.norm() + vj_new.norm());
        vi = vi_new;
        vj = vj_new;
      }
      // the counted events of the final evaluation
      velocity<D>(p, bi, vj, stats);
      velocity<D>(p, bj, vi, stats);
      if (!converged) stats.singular_events += 2;
      row<D>(v.data(), i) = vi;
      row<D>(v.data(), j) = vj;
    }
  }

  template <int D>
  static Vec<D> velocity(const Params& p, const BarrierTerms<D>& b, const Vec<D>& v_j, ControlStats& stats) {
    if (b.e2 == 0.0) return Vec<D>::Zero();  // at the goal
    const double gn = b.g.norm();
    // the gradient term; 0 where g = 0 (Lemma 4's critical point)
    const Vec<D> nominal = gn > 0.0 ? Vec<D>(-p.k1 * std::pow(gn, p.alpha - 1.0) * b.g) : Vec<D>::Zero();
    const double vn = v_j.norm();
    if (vn == 0.0) return nominal;  // gamma v_j = 0 whatever gamma is
    const double gv = b.g.dot(v_j);
    if (std::abs(gv) <= 1e-12 * gn * vn) {
      ++stats.singular_events;
      return nominal;
    }
    const double gamma = 1.0 - 2.0 * b.e.dot(v_j) / (b.x0 * gv);
    return nominal + gamma * v_j;
  }

  bool simultaneous_ = false;  ///< neighbour velocities at the same instant (else the last step's)
};

}  // namespace

ControllerInfo controller_lbf_paper() {
  return {"lbf-paper",
          "the paper's controller (eq. 5), literally: gradient term + gamma v_j",
          {OptionSpec::choice("neighbor_velocity", {"previous", "simultaneous"},
                              "v_j sensed: the velocity applied over the last step (the paper's model), or the "
                              "neighbours' velocities at the same instant")},
          [](const Scenario&, const OptionReader& o) {
            return std::make_unique<LbfPaper>(o.choice("neighbor_velocity") == "simultaneous");
          }};
}

}  // namespace ftnav
