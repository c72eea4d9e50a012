// A scenario's "events": read and checked (their ids replayed in the order they apply), and
// written back.
#include "events_io.hpp"

#include <algorithm>
#include <set>

#include "ftnav/error.hpp"
#include "world_io.hpp"

namespace ftnav {

using nlohmann::json;
using namespace json_reader;

namespace {

std::uint64_t read_id(const json& j, const std::string& path, const std::string& source) {
  if (!j.is_number_integer() && !(j.is_number() && j.get<double>() == std::floor(j.get<double>())))
    throw InputError(source, path, "expected an agent id (an integer >= 0), got " + type_name(j));
  const double x = j.get<double>();
  if (x < 0.0 || x > 9e15) throw InputError(source, path, "expected an agent id >= 0, got " + fmt(x));
  return static_cast<std::uint64_t>(x);
}

Event read_one(const json& j, const std::string& path, const Scenario& s) {
  const std::string& src = s.source;
  ObjectReader r(j, path, src, {"t", "set_goal", "set_max_speed", "add", "remove"});
  Event e;
  require(r.has("t"), r, "t", "missing: the time it applies [s]");
  e.t = r.number("t", 0.0);
  require(e.t >= 0.0, r, "t", "must be >= 0, got " + fmt(e.t));
  const int kinds = r.has("set_goal") + r.has("set_max_speed") + r.has("add") + r.has("remove");
  if (kinds != 1)
    r.fail(path, kinds == 0 ? "missing: give one of set_goal, set_max_speed, add, remove"
                            : "give one of set_goal, set_max_speed, add, remove, not several");
  if (r.has("set_goal")) {
    e.kind = Event::Kind::set_goal;
    ObjectReader g(r.raw("set_goal"), r.at("set_goal"), src, {"agent", "goal", "waypoints"});
    require(g.has("agent"), g, "agent", "missing");
    require(g.has("goal"), g, "goal", "missing");
    e.agent = read_id(g.raw("agent"), g.at("agent"), src);
    read_point(g.raw("goal"), s.dimension, g.at("goal"), src, e.goal);
    if (g.has("waypoints")) e.waypoints = read_points(g.raw("waypoints"), s.dimension, g.at("waypoints"), src);
  } else if (r.has("set_max_speed")) {
    e.kind = Event::Kind::set_max_speed;
    ObjectReader g(r.raw("set_max_speed"), r.at("set_max_speed"), src, {"agent", "max_speed"});
    require(g.has("agent"), g, "agent", "missing");
    require(g.has("max_speed"), g, "max_speed", "missing");
    e.agent = read_id(g.raw("agent"), g.at("agent"), src);
    e.max_speed = g.number("max_speed", 0.0);
    require(e.max_speed >= 0.0, g, "max_speed", "must be > 0 (or 0: none of its own), got " + fmt(e.max_speed));
    if (e.max_speed == 0.0) e.max_speed = s.default_max_speed;  // the document's limit for all
  } else if (r.has("add")) {
    e.kind = Event::Kind::add;
    ObjectReader a(r.raw("add"), r.at("add"), src, {"start", "goal", "radius", "max_speed", "waypoints"});
    require(a.has("start"), a, "start", "missing");
    require(a.has("goal"), a, "goal", "missing");
    read_point(a.raw("start"), s.dimension, a.at("start"), src, e.added.start);
    read_point(a.raw("goal"), s.dimension, a.at("goal"), src, e.added.goal);
    e.added.radius = a.number("radius", s.params.r);
    require(e.added.radius > 0.0, a, "radius", "must be > 0, got " + fmt(e.added.radius));
    e.added.max_speed = a.number("max_speed", s.default_max_speed);  // the document's limit for all
    require(!a.has("max_speed") || e.added.max_speed > 0.0, a, "max_speed", "must be > 0, got " + fmt(e.added.max_speed));
    if (a.has("waypoints")) e.added.waypoints = read_points(a.raw("waypoints"), s.dimension, a.at("waypoints"), src);
  } else {
    e.kind = Event::Kind::remove;
    e.agent = read_id(r.raw("remove"), r.at("remove"), src);
  }
  return e;
}

}  // namespace

std::vector<Event> read_events(const ObjectReader& top, const Scenario& s) {
  if (!top.has("events")) return {};
  const json& arr = top.raw("events");
  require(arr.is_array(), top, "events", "expected an array, got " + type_name(arr));
  std::vector<Event> events;
  for (std::size_t k = 0; k < arr.size(); ++k) events.push_back(read_one(arr[k], "events[" + std::to_string(k) + "]", s));
  // the ids, replayed in the order the events apply
  std::vector<std::size_t> order(events.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return events[a].t < events[b].t; });
  std::uint64_t next = s.N();
  std::set<std::uint64_t> removed;
  for (const std::size_t k : order) {
    const Event& e = events[k];
    if (e.kind == Event::Kind::add) {
      ++next;
      continue;
    }
    const char* kind = e.kind == Event::Kind::remove ? "remove" : e.kind == Event::Kind::set_goal ? "set_goal.agent" : "set_max_speed.agent";
    const std::string path = "events[" + std::to_string(k) + "]." + kind;
    if (e.agent >= next)
      throw InputError(s.source, path,
                       "no agent " + std::to_string(e.agent) + " at t = " + fmt(e.t) + " (ids then: 0 to " +
                           std::to_string(next - 1) + "; added agents take the next ids in the order they apply)");
    if (removed.count(e.agent))
      throw InputError(s.source, path, "agent " + std::to_string(e.agent) + " was removed before t = " + fmt(e.t));
    if (e.kind == Event::Kind::remove) removed.insert(e.agent);
  }
  return events;
}

nlohmann::ordered_json events_to_json(const std::vector<Event>& events, int dimension) {
  using ojson = nlohmann::ordered_json;
  const std::size_t dim = static_cast<std::size_t>(dimension);
  auto points = [dim](const std::vector<double>& p) {
    ojson a = ojson::array();
    for (std::size_t q = 0; q + dim <= p.size(); q += dim)
      a.push_back(std::vector<double>(p.begin() + static_cast<long>(q), p.begin() + static_cast<long>(q + dim)));
    return a;
  };
  ojson out = ojson::array();
  for (const Event& e : events) {
    ojson j{{"t", e.t}};
    switch (e.kind) {
      case Event::Kind::set_goal:
        j["set_goal"] = {{"agent", e.agent}, {"goal", e.goal}};
        if (!e.waypoints.empty()) j["set_goal"]["waypoints"] = points(e.waypoints);
        break;
      case Event::Kind::set_max_speed: j["set_max_speed"] = {{"agent", e.agent}, {"max_speed", e.max_speed}}; break;
      case Event::Kind::add:
        j["add"] = {{"start", e.added.start}, {"goal", e.added.goal}};
        if (e.added.radius > 0.0) j["add"]["radius"] = e.added.radius;
        if (e.added.max_speed > 0.0) j["add"]["max_speed"] = e.added.max_speed;
        if (!e.added.waypoints.empty()) j["add"]["waypoints"] = points(e.added.waypoints);
        break;
      case Event::Kind::remove: j["remove"] = e.agent; break;
    }
    out.push_back(j);
  }
  return out;
}

}  // namespace ftnav
