// to_json(Scenario) (scenario_io.hpp): the fully resolved document that scenario.json holds and
// that reads back to the same scenario (scenario_io.cpp reads it).
#include <vector>

#include "ftnav/scenario_io.hpp"

namespace ftnav {

nlohmann::ordered_json to_json(const Scenario& s) {
  const int dim = s.dimension;
  auto point = [dim](const std::vector<double>& a, std::size_t i) {
    return nlohmann::ordered_json(std::vector<double>(a.begin() + i * dim, a.begin() + (i + 1) * dim));
  };
  nlohmann::ordered_json agents = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < s.N(); ++i) {
    agents.push_back({{"start", point(s.start, i)}, {"goal", point(s.goal, i)}});
    // per-agent fields only where they differ from the defaults: a scenario without them
    // writes back as before
    if (!s.radius.empty() && s.radius[i] != s.params.r) agents.back()["radius"] = s.radius[i];
    if (!s.max_speed.empty() && s.max_speed[i] > 0.0) agents.back()["max_speed"] = s.max_speed[i];
  }
  nlohmann::ordered_json statics = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < s.M(); ++k)
    statics.push_back({{"position", point(s.static_position, k)},
                       {"radius", s.static_radius[k]},
                       {"label", s.static_label[k]}});
  const Params& p = s.params;
  return nlohmann::ordered_json{{"name", s.name},       {"note", s.note},
              {"dimension", dim},     {"R", s.R},
              {"seed", s.seed},       {"r", p.r},
              {"d_c", p.d_c},         {"eps", p.eps},
              {"alpha", p.alpha},     {"k1", p.k1},
              {"goal_tolerance", p.goal_tolerance},
              {"dt", p.dt},           {"t_end", p.t_end},
              {"controller", s.controller},
              {"certified", s.certified ? nlohmann::ordered_json(*s.certified) : nlohmann::ordered_json(nullptr)},
              {"integrator", s.integrator},
              {"options", s.options}, {"fence", false},
              {"agents", agents},     {"static_agents", statics}};
}

}  // namespace ftnav
