// to_json(Scenario) (scenario_io.hpp): the fully resolved document that scenario.json holds and
// that reads back to the same scenario (scenario_io.cpp reads it).
#include <vector>

#include "events_io.hpp"
#include "ftnav/output.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {

namespace {
using json = nlohmann::ordered_json;

json point(const std::vector<double>& a, std::size_t i, int dim) {
  const auto d = static_cast<std::size_t>(dim);
  return json(std::vector<double>(a.begin() + static_cast<long>(i * d), a.begin() + static_cast<long>((i + 1) * d)));
}

// agents[i]: per-agent fields only where they differ from the defaults (a scenario without
// them writes back as before)
json agent_json(const Scenario& s, std::size_t i) {
  json a{{"start", point(s.start, i, s.dimension)}, {"goal", point(s.goal, i, s.dimension)}};
  if (!s.radius.empty() && s.radius[i] != s.params.r) a["radius"] = s.radius[i];
  if (!s.max_speed.empty() && s.max_speed[i] > 0.0) a["max_speed"] = s.max_speed[i];
  if (!s.waypoint_start.empty() && s.waypoint_start[i + 1] > s.waypoint_start[i]) {
    json w = json::array();
    for (std::size_t q = s.waypoint_start[i]; q < s.waypoint_start[i + 1]; ++q) w.push_back(point(s.waypoints, q, s.dimension));
    a["waypoints"] = w;
  }
  return a;
}

json static_json(const Scenario& s, std::size_t k) {
  return {{"position", point(s.static_position, k, s.dimension)}, {"radius", s.static_radius[k]}, {"label", s.static_label[k]}};
}

// the document with null in place of its two per-agent arrays
json head(const Scenario& s) {
  const Params& p = s.params;
  json doc{{"name", s.name},       {"note", s.note},
           {"dimension", s.dimension}, {"R", s.R},
           {"seed", s.seed},       {"r", p.r},
           {"d_c", p.d_c},         {"eps", p.eps},
           {"alpha", p.alpha},     {"k1", p.k1},
           {"goal_tolerance", p.goal_tolerance},
           {"dt", p.dt},           {"t_end", p.t_end},
           {"controller", s.controller},
           {"certified", s.certified ? json(*s.certified) : json(nullptr)},
           {"integrator", s.integrator},
           {"options", s.options}, {"fence", false},
           {"agents", nullptr},    {"static_agents", nullptr}};
  // the world's fields only where they differ from the defaults (a scenario without them
  // writes back as before); obstacles as given
  if (s.workspace == WorkspaceShape::box)
    doc["workspace"] = {{"box", {{"min", s.box_min}, {"max", s.box_max}}}};
  if (s.workspace == WorkspaceShape::none) doc["workspace"] = {{"none", json::object()}};
  if (!s.obstacles.empty()) {
    json obs = json::array();
    for (const Obstacle& ob : s.obstacles) obs.push_back(to_json(ob, s.dimension));
    doc["obstacles"] = obs;
  }
  if (s.routing != "none") doc["routing"] = s.routing;
  if (p.waypoint_tolerance != Params{}.waypoint_tolerance || !s.waypoints.empty())
    doc["waypoint_tolerance"] = p.waypoint_tolerance;
  if (!s.events.empty()) doc["events"] = events_to_json(s.events, s.dimension);
  return doc;
}
}  // namespace

json to_json(const Scenario& s) {
  json doc = head(s);
  json& agents = doc["agents"] = json::array();
  for (std::size_t i = 0; i < s.N(); ++i) agents.push_back(agent_json(s, i));
  json& statics = doc["static_agents"] = json::array();
  for (std::size_t k = 0; k < s.M(); ++k) statics.push_back(static_json(s, k));
  return doc;
}

void write_scenario_file(const std::filesystem::path& path, const Scenario& s) {
  write_json_file(path, head(s),
                  {{"agents", {s.N(), [&](std::size_t i) { return agent_json(s, i); }}},
                   {"static_agents", {s.M(), [&](std::size_t k) { return static_json(s, k); }}}});
}

nlohmann::ordered_json to_json(const Obstacle& ob, int dim) {
  auto points = [&](std::size_t per) {
    nlohmann::ordered_json a = nlohmann::ordered_json::array();
    for (std::size_t q = 0; q + per <= ob.points.size(); q += per)
      a.push_back(std::vector<double>(ob.points.begin() + static_cast<long>(q), ob.points.begin() + static_cast<long>(q + per)));
    return a;
  };
  const std::size_t d = static_cast<std::size_t>(dim);
  nlohmann::ordered_json j;
  switch (ob.shape) {
    case Obstacle::Shape::polygon: j["polygon"] = points(2); break;
    case Obstacle::Shape::segment: j["segment"] = points(2); break;
    case Obstacle::Shape::circle:
    case Obstacle::Shape::sphere:
      j[shape_name(ob.shape)] = {{"center", points(d)[0]}, {"radius", ob.radius}};
      break;
    case Obstacle::Shape::box: j["box"] = {{"min", points(d)[0]}, {"max", points(d)[1]}}; break;
  }
  if (!ob.label.empty()) j["label"] = ob.label;
  return j;
}

}  // namespace ftnav
