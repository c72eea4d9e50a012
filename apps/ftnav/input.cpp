#include "commands.hpp"

namespace ftnav::cli {

void add_set_option(CLI::App& cmd, std::vector<std::string>& settings) {
  cmd.add_option("--set", settings,
                 "KEY=VALUE: set a scenario field (k1=20, generator.count=8) or a controller "
                 "option (neighbor_velocity=previous); repeatable")
      ->type_name("KEY=VALUE");
}

void add_override_options(CLI::App& cmd, Overrides& o) {
  add_set_option(cmd, o.settings);
  // checked where the scenario is read (resolve_scenario), named as these flags
  cmd.add_option("--dt", o.dt, "time step [s], overrides the scenario's");
  cmd.add_option("--t-end", o.t_end, "end time [s], overrides the scenario's");
  cmd.add_option("--seed", o.seed, "seed of the scenario's random choices, overrides the scenario's");
}

}  // namespace ftnav::cli
