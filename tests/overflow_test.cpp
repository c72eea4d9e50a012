// Values that cannot be computed stop a run with a reason, never freeze it (issue 16, item 4):
// k1 = 1e200 gives velocities whose norm overflows (the goal cap used to turn the infinite
// step into no step at all, and the run ended at t_end with max speed inf and diverged false);
// eps below 1e-300 makes 1/eps overflow (B = 0, nobody moved) and is refused when read.
#include <gtest/gtest.h>

#include <cmath>

#include "ftnav/ftnav.hpp"

namespace ftnav {
namespace {

TEST(Overflow, AVelocityWhoseNormOverflowsIsADivergenceWithItsReason) {
  for (const char* controller : {"lbf-paper", "lbf", "gradient"})
    for (const double k1 : {1e200, 1e300}) {
      Scenario s = resolve_scenario("circle-4", {.dt = {}, .t_end = {}, .seed = {}, .settings = {"k1=" + std::to_string(k1), "t_end=1"}});
      Simulation sim(std::move(s), controller);
      sim.run();
      const Summary sum = sim.summary();
      EXPECT_TRUE(sum.diverged) << controller << " k1 = " << k1;
      EXPECT_NE(sum.divergence_reason.find("overflows"), std::string::npos) << sum.divergence_reason;
      EXPECT_TRUE(std::isfinite(sum.max_speed));
    }
}

TEST(Overflow, AnEpsWhoseInverseOverflowsIsRefused) {
  try {
    resolve_scenario("circle-4", {.dt = {}, .t_end = {}, .seed = {}, .settings = {"eps=1e-320"}});
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("eps: must be >= 1e-300"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(resolve_scenario("circle-4", {.dt = {}, .t_end = {}, .seed = {}, .settings = {"eps=1e-300"}}));
}

}  // namespace
}  // namespace ftnav
