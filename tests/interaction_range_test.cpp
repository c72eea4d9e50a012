// Controller::interaction_range (controller.hpp): an agent's velocity depends on no kinetic
// agent beyond it. A run is stepped a while, copied, and in the copy every kinetic agent
// farther than the range from agent i is removed (edit.hpp's remove_agent, which keeps the
// others' order, memory and last velocities); the copy's velocity of i, evaluated anew, must
// have the bits of the original's (and without its neighbours within the range, some agent's
// velocity must change: the test can see a dependence). Two streams that have met in a corridor
// (corridor-40 after 2000 steps, 40 s) and agents of radii 0.3-1.5 m among pillars
// (pillars-100), at 2 m/s, for orca, cbf-qp and apf; lbf, lbf-paper and gradient read their
// nearest agent wherever it is (range infinite). What it cannot see: a range too short by a
// margin in which no row binds (a quarter of orca's or cbf-qp's passes here too); it holds the
// bits (no dependence on the grid's extent or on far agents' numbering) and the order of what
// is kept.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "ftnav/ftnav.hpp"

namespace ftnav {
namespace {

void expect_local(const std::string& scenario, const std::string& controller) {
  SCOPED_TRACE(scenario + " " + controller);
  Overrides o;
  o.settings = {"max_speed=2"};
  const Model model(resolve_scenario(scenario, o), controller);
  State st;
  Workspace ws(model);
  init(model, st, ws);
  for (int k = 0; k < 2000 && !st.stopped(); ++k) step(model, st, ws);
  const Scenario& s = model.scenario();
  const double range = model.controller().interaction_range(s);
  ASSERT_TRUE(std::isfinite(range));
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  auto distance = [&](std::size_t i, std::size_t j) {
    double d2 = 0.0;
    for (std::size_t c = 0; c < dim; ++c) d2 += (st.x[j * dim + c] - st.x[i * dim + c]) * (st.x[j * dim + c] - st.x[i * dim + c]);
    return std::sqrt(d2);
  };
  // the three agents closest to another one (the ones whose rows bind), and how many
  // neighbours each has within the range
  std::vector<std::pair<double, std::size_t>> closest;  // (nearest distance, agent)
  for (std::size_t i = 0; i < n; ++i) closest.push_back({st.neighborhood.distance[i], i});
  std::sort(closest.begin(), closest.end());
  std::vector<std::pair<std::size_t, std::size_t>> crowded;  // (neighbours, agent)
  for (std::size_t q = 0; q < 3; ++q) {
    const std::size_t i = closest[q].second;
    std::size_t near = 0;
    for (std::size_t j = 0; j < n; ++j) near += j != i && distance(i, j) <= range;
    crowded.push_back({near, i});
  }
  std::size_t removed_total = 0, near_total = 0, changed = 0;
  for (std::size_t q = 0; q < 3; ++q) {
    const std::size_t i = crowded[q].second;
    near_total += crowded[q].first;
    Model mb = model;
    State sb = st;
    Workspace wb(mb);
    // every agent beyond the range but one (a run keeps two agents at least)
    bool kept_one = false;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i || distance(i, j) <= range) continue;
      if (!kept_one && s.M() == 0) {
        kept_one = true;
        continue;
      }
      remove_agent(mb, sb, wb, st.id[j], "test");
      ++removed_total;
    }
    refresh(mb, sb, wb);  // evaluated anew without them
    const std::size_t bi = slot_of(sb, st.id[i]);
    for (std::size_t c = 0; c < dim; ++c)
      EXPECT_EQ(st.velocity[i * dim + c], sb.velocity[bi * dim + c])
          << "agent " << st.id[i] << " (" << crowded[q].first << " neighbours within " << range << " m kept)";
    // the control: without its neighbours within the range, some agent's velocity changes
    Model mc = model;
    State sc = st;
    Workspace wc(mc);
    for (std::size_t j = 0; j < n; ++j)
      if (j != i && distance(i, j) <= range) remove_agent(mc, sc, wc, st.id[j], "test");
    refresh(mc, sc, wc);
    const std::size_t ci = slot_of(sc, st.id[i]);
    for (std::size_t c = 0; c < dim; ++c) changed += st.velocity[i * dim + c] != sc.velocity[ci * dim + c];
  }
  EXPECT_GT(changed, 0u) << "no velocity depends on its neighbours: the test would see nothing";
  EXPECT_GT(removed_total, 0u);
  EXPECT_GT(near_total, 0u) << "no neighbour within the range: the test would see nothing";
}

TEST(InteractionRange, NoAgentBeyondItChangesAVelocity) {
  for (const char* scenario : {"corridor-40", "pillars-100"})
    for (const char* controller : {"orca", "cbf-qp", "apf"}) expect_local(scenario, controller);
}

TEST(InteractionRange, TheNearestAgentsLawsHaveNone) {
  const Scenario s = resolve_scenario("random-20");
  for (const char* controller : {"lbf", "lbf-paper", "gradient"})
    EXPECT_EQ(Model(s, controller).controller().interaction_range(s), std::numeric_limits<double>::infinity())
        << controller;
  // and the finite ones follow their options
  Overrides o;
  o.settings = {"options.neighbor_dist=25"};
  const Scenario wide = resolve_scenario("random-20", o);
  EXPECT_GE(Model(wide, "orca").controller().interaction_range(wide), 25.0);
  o.settings = {"options.sensing_radius=7"};
  const Scenario seven = resolve_scenario("random-20", o);
  EXPECT_EQ(Model(seven, "cbf-qp").controller().interaction_range(seven), 7.0);  // radii all r: no growth
}

}  // namespace
}  // namespace ftnav
