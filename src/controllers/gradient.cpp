// gradient: the first term of the paper's eq. 5 alone, v_i = -k1 ||g||^(alpha-1) g (ablation).
//
// Without the compensation term there is no division; the barrier still repels from the
// nearest agent. docs/theory.md, Fact 3: far from the goal the repulsion dominates the
// attraction.
#include <cmath>

#include "ftnav/barrier.hpp"
#include "ftnav/controller_registry.hpp"
#include "parallel.hpp"

namespace ftnav {

namespace {

class Gradient final : public Controller {
 public:
  std::string_view name() const override { return "gradient"; }
  bool uses_barrier() const override { return true; }

  void compute(const ControlInput& in, ControllerWorkspace*, std::span<double> v, ControlStats&) const override {
    with_dimension(in.scenario.dimension, [&](auto d) { run<decltype(d)::value>(in, v); });
  }

 private:
  template <int D>
  void run(const ControlInput& in, std::span<double> v) const {
    const Scenario& s = in.scenario;
    const Params& p = s.params;
    // every agent from the state at t alone: independent, split over the threads
    parallel_for(s.N(), [&](std::size_t i) {
      if (in.is_ghost(i)) {
        row<D>(v.data(), i).setZero();
        return;
      }
      const BarrierNeighbor nb = barrier_neighbor(s, in.state, in.neighborhood, i);
      const BarrierTerms<D> b = barrier_terms<D>(row<D>(in.state.x.data(), i), row<D>(in.state.target.data(), i),
                                                 row<D>(nb.position, 0), nb.safety_distance, p.eps);
      const double gn = b.g.norm();
      row<D>(v.data(), i) = gn > 0.0 ? Vec<D>(-p.k1 * std::pow(gn, p.alpha - 1.0) * b.g) : Vec<D>::Zero();
    });
  }
};

}  // namespace

ControllerInfo controller_gradient() {
  return {"gradient", "the paper's gradient term alone, -k1 ||g||^(alpha-1) g (ablation)", {},
          [](const Scenario&, const OptionReader&) { return std::make_unique<Gradient>(); }};
}

}  // namespace ftnav
