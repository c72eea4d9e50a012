// to_json(Scenario) (scenario_io.hpp): the fully resolved document that scenario.json holds and
// that reads back to the same scenario (scenario_io.cpp reads it).
#include <vector>

#include "events_io.hpp"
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
    if (!s.waypoint_start.empty() && s.waypoint_start[i + 1] > s.waypoint_start[i]) {
      nlohmann::ordered_json w = nlohmann::ordered_json::array();
      for (std::size_t q = s.waypoint_start[i]; q < s.waypoint_start[i + 1]; ++q) w.push_back(point(s.waypoints, q));
      agents.back()["waypoints"] = w;
    }
  }
  nlohmann::ordered_json statics = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < s.M(); ++k)
    statics.push_back({{"position", point(s.static_position, k)},
                       {"radius", s.static_radius[k]},
                       {"label", s.static_label[k]}});
  const Params& p = s.params;
  nlohmann::ordered_json doc{{"name", s.name},       {"note", s.note},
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
  // the world's fields only where they differ from the defaults (a scenario without them
  // writes back as before); obstacles as given
  if (s.workspace == WorkspaceShape::box)
    doc["workspace"] = {{"box", {{"min", s.box_min}, {"max", s.box_max}}}};
  if (s.workspace == WorkspaceShape::none) doc["workspace"] = {{"none", nlohmann::ordered_json::object()}};
  if (!s.obstacles.empty()) {
    nlohmann::ordered_json obs = nlohmann::ordered_json::array();
    for (const Obstacle& ob : s.obstacles) obs.push_back(to_json(ob, dim));
    doc["obstacles"] = obs;
  }
  if (s.routing != "none") doc["routing"] = s.routing;
  if (p.waypoint_tolerance != Params{}.waypoint_tolerance || !s.waypoints.empty())
    doc["waypoint_tolerance"] = p.waypoint_tolerance;
  if (!s.events.empty()) doc["events"] = events_to_json(s.events, dim);
  return doc;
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
