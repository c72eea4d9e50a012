// Runs a built-in scenario through the installed library; exits 0 if all agents arrived.
#include <ftnav/ftnav.hpp>
#include <iostream>

int main() {
  const ftnav::Model model(ftnav::resolve_scenario("circle-4"), "gradient");
  ftnav::Simulation sim(model);
  sim.run();
  std::cout << sim.summary().arrived << "/" << model.scenario().N() << " arrived\n";
  return sim.summary().all_arrived ? 0 : 1;
}
