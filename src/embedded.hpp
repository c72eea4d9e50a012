// Private to the library: the scenario files of scenarios/*.json, embedded at build time
// (cmake/embed_scenarios.cmake writes their definition).
#pragma once

#include <vector>

namespace ftnav::detail {

struct EmbeddedScenario {
  const char* name;
  const char* json;
};

const std::vector<EmbeddedScenario>& embedded_scenarios();

}  // namespace ftnav::detail
