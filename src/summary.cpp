#include "ftnav/summary.hpp"

#include <algorithm>
#include <cmath>

#include "ftnav/output.hpp"

namespace ftnav {

using json = nlohmann::ordered_json;

namespace {
// NaN and infinity have no JSON form: they are written as null ("did not happen").
json number_or_null(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }
json text_or_null(const std::string& s) { return s.empty() ? json(nullptr) : json(s); }

// per_agent[i]
json agent_json(const Summary& s, std::size_t i) {
  const AgentOutcome& a = s.per_agent[i];
  json out{{"agent", a.id},
           {"arrival_time", number_or_null(a.arrival_time)},
           {"path_length", a.path_length},
           {"final_error", a.final_error},
           {"radius", a.radius},
           {"settling_bound", a.settling_bound}};
  // the ids' lives only in a run whose events added or removed agents (else every agent
  // lived from 0 to the end, and the summary reads as before)
  if (s.agents_changed) {
    out["added_at"] = a.added_at;
    out["removed_at"] = number_or_null(a.removed_at);
  }
  if (a.goal_set_at != 0.0) out["goal_set_at"] = a.goal_set_at;
  if (!a.route.empty()) {
    const std::size_t dim = static_cast<std::size_t>(s.dimension);
    json r = json::array();
    for (std::size_t q = 0; q < a.route.size(); q += dim)
      r.push_back(std::vector<double>(a.route.begin() + static_cast<long>(q), a.route.begin() + static_cast<long>(q + dim)));
    out["route"] = r;
  }
  return out;
}

// the document with null in place of per_agent
json head(const Summary& s) {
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
  out["arrival_over_bound"] = {{"median", number_or_null(s.arrival_over_bound.median)},
                               {"max", number_or_null(s.arrival_over_bound.max)}};
  out["per_agent"] = nullptr;
  return out;
}
}  // namespace

json to_json(const Summary& s) {
  json out = head(s);
  json& per_agent = out["per_agent"] = json::array();
  for (std::size_t i = 0; i < s.per_agent.size(); ++i) per_agent.push_back(agent_json(s, i));
  return out;
}

void write_summary_file(const std::filesystem::path& path, const Summary& s) {
  write_json_file(path, head(s), {{"per_agent", {s.per_agent.size(), [&](std::size_t i) { return agent_json(s, i); }}}});
}

double settling_time(double e0, double k1, double alpha, double v_max) {
  const double free = std::pow(e0, 1.0 - alpha) / (k1 * (1.0 - alpha));
  if (!(v_max > 0.0)) return free;
  const double e_star = std::pow(v_max / k1, 1.0 / alpha);  // below it the law is under its limit
  if (e0 <= e_star) return free;
  return (e0 - e_star) / v_max + std::pow(e_star, 1.0 - alpha) / (k1 * (1.0 - alpha));
}

BoundRatio arrival_over_bound(const std::vector<AgentOutcome>& agents) {
  std::vector<double> r;
  for (const AgentOutcome& a : agents)
    if (!std::isnan(a.arrival_time) && a.settling_bound > 0.0)
      r.push_back((a.arrival_time - a.goal_set_at) / a.settling_bound);
  BoundRatio out;
  if (r.empty()) return out;
  std::sort(r.begin(), r.end());
  const std::size_t m = r.size() / 2;
  out.median = r.size() % 2 ? r[m] : 0.5 * (r[m - 1] + r[m]);
  out.max = r.back();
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
