#include "ftnav/summary.hpp"

#include <cmath>

namespace ftnav {

using json = nlohmann::ordered_json;

namespace {
// NaN and infinity have no JSON form: they are written as null ("did not happen").
json number_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json text_or_null(const std::string& s) { return s.empty() ? json(nullptr) : json(s); }
}  // namespace

json to_json(const Summary& s) {
  json per_agent = json::array();
  for (std::size_t i = 0; i < s.per_agent.size(); ++i) {
    const AgentOutcome& a = s.per_agent[i];
    per_agent.push_back({{"agent", i},
                         {"arrival_time", number_or_null(a.arrival_time)},
                         {"path_length", a.path_length},
                         {"final_error", a.final_error},
                         {"radius", a.radius}});
  }
  json out = {
      {"scenario", s.scenario},
      {"controller", s.controller},
      {"dimension", s.dimension},
      {"agents", s.agents},
      {"static_agents", s.static_agents},
      {"steps", s.steps},
      {"dt", s.dt},
      {"t_final", s.t_final},
      {"stop_reason", s.stop_reason},
      {"interrupted", s.interrupted},
      {"all_arrived", s.all_arrived},
      {"arrived", s.arrived},
      {"makespan", number_or_null(s.makespan)},
      {"min_distance", number_or_null(s.min_distance)},
      {"min_clearance", number_or_null(s.min_clearance)},
      {"d_c", s.d_c},
      {"max_speed", s.max_speed},
      {"certified", s.certified},
      {"integrator", s.integrator},
      {"dt_min", s.dt_min},
  };
  // the counters, as their tables list them (counters.hpp)
  for (const auto& c : kRunCounters) out[c.name] = s.counters.*c.member;
  for (const auto& c : kControlCounters) out[c.name] = s.control.*c.member;
  out["diverged"] = s.diverged;
  out["divergence_reason"] = s.diverged ? json(s.divergence_reason) : json(nullptr);
  out["uncertifiable_reason"] = text_or_null(s.uncertifiable_reason);
  out["wall_seconds"] = s.wall_seconds;
  out["agent_steps_per_second"] = s.agent_steps_per_second;
  out["per_agent"] = per_agent;
  return out;
}

std::string counters_markdown() {
  std::string md = "| counter | unit | meaning |\n|---|---|---|\n";
  auto row = [&](const auto& c) { md += std::string("| `") + c.name + "` | " + c.unit + " | " + c.meaning + " |\n"; };
  for (const auto& c : kRunCounters) row(c);
  for (const auto& c : kControlCounters) row(c);
  return md;
}

}  // namespace ftnav
