// Private to the library: what every controller file with a workspace would otherwise write
// again. A controller derives from ControllerImpl<Self, W> with W its workspace type
// (constructible from the Scenario) and defines
//     template <int D> void run(const ControlInput&, W&, std::span<double> v, ControlStats&) const;
// ControllerImpl makes the workspace and calls run<2> or run<3> for the scenario's dimension.
#pragma once

#include <memory>
#include <span>

#include "ftnav/controller.hpp"
#include "ftnav/vec.hpp"

namespace ftnav {

template <class Self, class W>
class ControllerImpl : public Controller {
 public:
  std::unique_ptr<ControllerWorkspace> make_workspace(const Scenario& s) const override {
    return std::make_unique<W>(s);
  }
  void compute(const ControlInput& in, ControllerWorkspace* ws, std::span<double> v,
               ControlStats& stats) const override {
    W& w = static_cast<W&>(*ws);
    with_dimension(in.scenario.dimension, [&](auto d) {
      static_cast<const Self&>(*this).template run<decltype(d)::value>(in, w, v, stats);
    });
  }
};

}  // namespace ftnav
