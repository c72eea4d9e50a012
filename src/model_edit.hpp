// Private to the library: Model's friend, the only code that changes a model after it was made
// (edits between steps, src/edit.cpp; the agents' slots renumbered, src/renumber.cpp).
#pragma once

#include "ftnav/model.hpp"

namespace ftnav {

struct ModelEdit {
  static Scenario& scenario(Model& m) { return m.scenario_; }
  static void agents_changed(Model& m) { m.agents_changed(); }
};

}  // namespace ftnav
