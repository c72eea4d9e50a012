// The model of a run (MuJoCo's mjModel): the scenario and the controller made from it, both
// constant. One model serves any number of runs (states, step.hpp), at once if they like.
//
// The controller is made here, from the model's own scenario, so it cannot disagree with it:
// it reads k1, d_c, dt and the rest from the scenario at every call and keeps only its own
// options, resolved once (their defaults may depend on the scenario: lbf's clearance radius
// is 2 d_c).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "ftnav/controller.hpp"
#include "ftnav/scenario.hpp"

namespace ftnav {

class Model {
 public:
  /// The scenario run by the controller called `controller` (empty: the scenario's own);
  /// scenario.controller becomes the name run. Throws InputError naming `source` (empty: the
  /// scenario's own source) for an unknown controller or a bad option.
  explicit Model(Scenario scenario, const std::string& controller = {}, const std::string& source = {});

  const Scenario& scenario() const { return scenario_; }
  const Controller& controller() const { return *controller_; }
  /// Steps are certified (no pair closer than d_c at any instant of a step): the scenario's
  /// "certified", else the controller's default.
  bool certified() const { return certified_; }
  /// The number of steps a run may take: ceil(t_end / dt).
  std::int64_t max_steps() const { return max_steps_; }
  /// Scenario::largest_excess(), found once [m].
  double largest_excess() const { return largest_excess_; }
  /// The largest radius minus the smallest, over every agent, kinetic and static [m]; 0 when
  /// they are all alike (then each agent's nearest is also its pair of least clearance).
  double radius_spread() const { return radius_spread_; }
  /// The scenario's obstacles and workspace walls, indexed once.
  const ObstacleMap& obstacles() const { return *obstacles_; }

 private:
  friend struct ModelEdit;  // src/model_edit.hpp: edits between steps (edit.hpp), renumbering
  /// After the agents changed: the controller made again (its options as before) and what is
  /// derived from the agents found again.
  void agents_changed();

  Scenario scenario_;
  std::shared_ptr<const Controller> controller_;  ///< shared by copies: it is immutable
  std::shared_ptr<const ObstacleMap> obstacles_;  ///< the same
  bool certified_ = false;
  std::int64_t max_steps_ = 0;
  double largest_excess_ = 0.0, radius_spread_ = 0.0;
};

/// The number of steps a run with these parameters may take: ceil(t_end / dt).
std::int64_t step_budget(const Params& p);

}  // namespace ftnav
