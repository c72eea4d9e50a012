// Reading and checking scenario documents. Every check names the field path it failed on.
#include "ftnav/scenario_io.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "ftnav/controller_registry.hpp"
#include "ftnav/error.hpp"
#include "ftnav/generators.hpp"
#include "ftnav/memory.hpp"
#include "json_reader.hpp"
#include "events_io.hpp"
#include "routing.hpp"
#include "world_io.hpp"
#include "neighbors.hpp"

namespace ftnav {

using nlohmann::json;
using namespace json_reader;

namespace {

// Where a set of points is (for messages): "agents[3].start" or "static_agents[7] (fence)".
struct PointSet {
  const std::vector<double>* x;
  std::function<std::string(std::size_t)> name;
};

// Checks that starts (or goals) are inside the workspace, farther than their pair's safety
// distance (d_c for two agents of radius r) from each other and from every static agent. O(n)
// through the grid.
void check_separation(const Scenario& s, const PointSet& pts, const std::string& source) {
  const int dim = s.dimension;
  const std::size_t n = pts.x->size() / dim;
  for (std::size_t i = 0; i < n; ++i) {
    double r2 = 0.0;
    for (int k = 0; k < dim; ++k) r2 += (*pts.x)[i * dim + k] * (*pts.x)[i * dim + k];
    if (s.workspace != WorkspaceShape::disk) {
      if (!s.in_workspace(&(*pts.x)[i * dim])) throw InputError(source, pts.name(i), "outside the workspace box");
      continue;
    }
    if (std::sqrt(r2) >= s.R)
      throw InputError(source, pts.name(i), "outside the workspace (distance " +
                                                fmt(std::sqrt(r2)) + " from the centre, R = " +
                                                fmt(s.R) + ")");
  }
  UniformGrid grid;
  grid.build(dim, *pts.x, s.static_position);
  const double excess = s.largest_excess();
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t worst = grid.size();
    double worst_d2 = 0.0;
    const double reach = s.params.d_c + (s.radius_of(i) - s.params.r) + excess;
    grid.for_each_within(&(*pts.x)[i * dim], reach, [&](std::size_t j, double d2) {
      if (j == i || (j < n && j < i)) return;  // each kinetic pair once, reported at the lower index
      const double sd = s.safety_distance(i, j);
      if (d2 > sd * sd) return;
      if (worst == grid.size() || d2 < worst_d2 || (d2 == worst_d2 && j < worst)) {
        worst = j;
        worst_d2 = d2;
      }
    });
    if (worst == grid.size()) continue;
    const std::string other =
        worst < n ? pts.name(worst)
                  : "static_agents[" + std::to_string(worst - n) + "] (" + s.static_label[worst - n] + ")";
    const double sd = s.safety_distance(i, worst);
    throw InputError(source, pts.name(i),
                     fmt(std::sqrt(worst_d2)) + " m from " + other + ", not more than " +
                         (sd == s.params.d_c ? "d_c = " + fmt(sd) : "their safety distance " + fmt(sd)));
  }
}

// Waypoints and obstacles against the agents' points, then the routes (routing.hpp).
template <class NameOf>
void finish_world(Scenario& s, const std::vector<std::size_t>& waypoint_count, const NameOf& name_of) {
  const std::size_t n = s.N();
  const auto self = [](std::size_t i) { return i; };
  check_obstacle_clearance(s, s.start, self, name_of("start"));
  check_obstacle_clearance(s, s.goal, self, name_of("goal"));
  if (!s.waypoints.empty()) {
    s.waypoint_start.assign(n + 1, 0);
    for (std::size_t i = 0; i < n; ++i) s.waypoint_start[i + 1] = s.waypoint_start[i] + static_cast<std::uint32_t>(waypoint_count[i]);
    std::vector<std::size_t> owner;
    for (std::size_t i = 0; i < n; ++i) owner.insert(owner.end(), waypoint_count[i], i);
    const auto agent_of = [&](std::size_t q) { return owner[q]; };
    const auto name = [&](std::size_t q) {
      return "agents[" + std::to_string(owner[q]) + "].waypoints[" + std::to_string(q - s.waypoint_start[owner[q]]) + "]";
    };
    check_obstacle_clearance(s, s.waypoints, agent_of, name);
    for (std::size_t q = 0; q < owner.size(); ++q)
      if (!s.in_workspace(&s.waypoints[q * static_cast<std::size_t>(s.dimension)]))
        throw InputError(s.source, name(q), "outside the workspace");
  }
  plan_routes(s);
}

// Refuses, before the agents are made, a scenario whose run would need more memory than the
// process may allocate (memory.hpp), naming `field` and both sizes.
void check_memory(const ObjectReader& top, const std::string& field, std::size_t n, std::size_t m, const Scenario& s) {
  const std::size_t need = run_memory_estimate(n, m, s.dimension), have = memory_available();
  if (need > have)
    top.fail(field, "a run of " + std::to_string(n) + " agents and " + std::to_string(m) +
                        " static agents needs about " + std::to_string(need >> 20) + " MiB, more than the " +
                        std::to_string(have >> 20) + " MiB this process may allocate (memory, ulimit -v, --max-memory)");
}

const std::vector<std::string> kTopFields = {
    "name", "note", "dimension", "R", "seed", "r", "d_c", "eps", "alpha", "k1",
    "goal_tolerance", "dt", "t_end", "controller", "options", "fence", "agents", "generator",
    "static_agents", "certified", "integrator", "max_speed", "workspace", "obstacles", "routing",
    "waypoint_tolerance", "events"};

}  // namespace

const std::vector<std::string>& scenario_fields() { return kTopFields; }

// Over 80 lines: every top-level field read and checked once, in the order of
// docs/scenario-format.md; each reading is two lines, and they read best in one place.
Scenario scenario_from_json(const json& doc, const std::string& source) {
  ObjectReader top(doc, "", source, kTopFields);
  Scenario s;
  s.source = source;
  s.name = top.string("name", "scenario");
  require(!s.name.empty() && s.name.find('/') == std::string::npos, top, "name",
          "must be a non-empty name without '/'");
  s.note = top.string("note", "");
  const long dimension = top.integer("dimension", 2);  // checked before the cast: 2^32 + 2 is not 2
  require(dimension == 2 || dimension == 3, top, "dimension", "must be 2 or 3");
  s.dimension = static_cast<int>(dimension);
  s.R = top.number("R", s.R);
  require(s.R > 0.0, top, "R", "must be > 0");
  const long seed = top.integer("seed", 1);
  require(seed >= 0, top, "seed", "must be >= 0");
  s.seed = static_cast<std::uint64_t>(seed);

  Params& p = s.params;
  p.r = top.number("r", p.r);
  require(p.r > 0.0, top, "r", "must be > 0");
  p.d_c = top.number("d_c", p.d_c);
  require(p.d_c > 2.0 * p.r, top, "d_c", "must be > 2 r = " + fmt(2.0 * p.r) + ", got " + fmt(p.d_c));
  p.eps = top.number("eps", p.eps);
  // x0 = d - d_c + 1/eps: below 1e-300, 1/eps overflows (or all but: B = ||e||^2 / x0 is 0 and
  // no agent moves)
  require(p.eps >= 1e-300, top, "eps", "must be >= 1e-300 (1/eps must be finite), got " + fmt(p.eps));
  p.alpha = top.number("alpha", p.alpha);
  require(p.alpha > 0.0 && p.alpha < 1.0, top, "alpha", "must be in (0, 1), got " + fmt(p.alpha));
  p.k1 = top.number("k1", p.k1);
  require(p.k1 > 0.0, top, "k1", "must be > 0, got " + fmt(p.k1));
  p.goal_tolerance = top.number("goal_tolerance", p.goal_tolerance);
  require(p.goal_tolerance > 0.0, top, "goal_tolerance", "must be > 0");
  p.dt = top.number("dt", p.dt);
  require(p.dt > 0.0, top, "dt", "must be > 0, got " + fmt(p.dt));
  p.t_end = top.number("t_end", p.t_end);
  require(p.t_end > 0.0, top, "t_end", "must be > 0, got " + fmt(p.t_end));
  require(p.t_end / p.dt <= 1e12, top, "t_end", "more than 10^12 steps of dt");
  p.waypoint_tolerance = top.number("waypoint_tolerance", p.waypoint_tolerance);
  require(p.waypoint_tolerance > 0.0, top, "waypoint_tolerance", "must be > 0, got " + fmt(p.waypoint_tolerance));
  s.controller = top.string("controller", s.controller);
  if (top.has("certified")) {
    require(top.raw("certified").is_boolean(), top, "certified",
            "expected true or false, got " + type_name(top.raw("certified")));
    s.certified = top.raw("certified").get<bool>();
  }
  s.integrator = top.string("integrator", s.integrator);
  require(s.integrator == "euler" || s.integrator == "rk45", top, "integrator",
          "\"" + s.integrator + "\" is not one of \"euler\", \"rk45\"");
  if (top.has("options")) {
    require(top.raw("options").is_object(), top, "options",
            "expected an object, got " + type_name(top.raw("options")));
    s.options = top.raw("options");
  }

  read_world(top, s);
  s.routing = top.string("routing", s.routing);
  require(s.routing == "none" || s.routing == "visibility", top, "routing",
          "\"" + s.routing + "\" is not one of \"none\", \"visibility\"");

  // static agents given by the user
  if (top.has("static_agents")) {
    const json& arr = top.raw("static_agents");
    require(arr.is_array(), top, "static_agents", "expected an array, got " + type_name(arr));
    for (std::size_t k = 0; k < arr.size(); ++k) {
      const std::string path = "static_agents[" + std::to_string(k) + "]";
      ObjectReader a(arr[k], path, source, {"position", "radius", "label"});
      require(a.has("position"), a, "position", "missing");
      read_point(a.raw("position"), s.dimension, a.at("position"), source, s.static_position);
      const double radius = a.number("radius", p.r);
      require(radius > 0.0, a, "radius", "must be > 0");
      s.static_radius.push_back(radius);
      s.static_label.push_back(a.string("label", "static"));
    }
  }

  // the fence: false, or {count, radius}
  bool fence = s.workspace == WorkspaceShape::disk;  // only the disk has a fence
  long fence_count = -1;
  double fence_radius = p.r;
  if (top.has("fence")) {
    const json& f = top.raw("fence");
    if (f.is_boolean()) {
      fence = f.get<bool>();
      require(!fence || s.workspace == WorkspaceShape::disk, top, "fence",
              "only a disk workspace has a fence (a box's walls are obstacles)");
    } else {
      require(s.workspace == WorkspaceShape::disk, top, "fence",
              "only a disk workspace has a fence (a box's walls are obstacles)");
      ObjectReader fr(f, "fence", source, {"count", "radius"});
      fence_count = fr.integer("count", -1);
      require(fence_count >= 0 || !fr.has("count"), fr, "count", "must be >= 0");
      require(fence_count <= 100000000, fr, "count", "at most 10^8 fence agents");
      fence_radius = fr.number("radius", p.r);
      require(fence_radius > 0.0, fr, "radius", "must be > 0");
    }
  }
  if (fence && fence_count < 0) {
    // the automatic fence (src/fence.cpp) has about 2 pi R / w agents in 2D and
    // 4 pi R^2 / (0.63 w^2) in 3D, w = d_c + 2 radius: refuse more than 10^8 before making them
    const double w = p.d_c + 2.0 * fence_radius, ratio = s.R / w;
    const double estimate = s.dimension == 2 ? 2.0 * std::numbers::pi * ratio
                                             : 4.0 * std::numbers::pi * ratio * ratio / 0.63;
    require(estimate <= 1e8, top, "R", "the fence would need about " + fmt(estimate) +
                                           " agents, more than 10^8: give fence.count, or fence: false");
  }
  if (fence) {
    const double w = p.d_c + 2.0 * fence_radius, ratio = s.R / w;
    const double count = fence_count >= 0 ? static_cast<double>(fence_count)
                         : s.dimension == 2 ? 2.0 * std::numbers::pi * ratio
                                            : 4.0 * std::numbers::pi * ratio * ratio / 0.63;
    check_memory(top, fence_count >= 0 ? "fence.count" : "R", 0, static_cast<std::size_t>(count), s);
    const std::vector<double> fp =
        fence_positions(s.dimension, s.R, fence_radius, p.d_c, fence_count);
    s.static_position.insert(s.static_position.end(), fp.begin(), fp.end());
    const std::size_t m = fp.size() / s.dimension;
    s.static_radius.insert(s.static_radius.end(), m, fence_radius);
    s.static_label.insert(s.static_label.end(), m, "fence");
  }

  // the speed limit of every agent that gives none [m/s]; 0: none (each controller's own)
  const double max_speed = top.number("max_speed", 0.0);
  require(max_speed > 0.0 || !top.has("max_speed"), top, "max_speed", "must be > 0, got " + fmt(max_speed));
  s.default_max_speed = max_speed;

  // kinetic agents: explicit, or from a generator
  std::vector<double> radius, speed;  // as given per agent (explicit agents)
  std::vector<std::size_t> waypoint_count;
  const bool has_agents = top.has("agents"), has_generator = top.has("generator");
  if (has_agents == has_generator)
    top.fail(has_agents ? "generator" : "agents",
             has_agents ? "give either agents or generator, not both"
                        : "missing: give agents, or a generator");
  if (has_agents) {
    const json& arr = top.raw("agents");
    require(arr.is_array(), top, "agents", "expected an array, got " + type_name(arr));
    require(!arr.empty(), top, "agents", "needs at least one agent");
    for (std::size_t i = 0; i < arr.size(); ++i) {
      const std::string path = "agents[" + std::to_string(i) + "]";
      ObjectReader a(arr[i], path, source, {"start", "goal", "radius", "max_speed", "waypoints"});
      require(a.has("start"), a, "start", "missing");
      require(a.has("goal"), a, "goal", "missing");
      read_point(a.raw("start"), s.dimension, a.at("start"), source, s.start);
      read_point(a.raw("goal"), s.dimension, a.at("goal"), source, s.goal);
      radius.push_back(a.number("radius", p.r));
      require(radius.back() > 0.0, a, "radius", "must be > 0, got " + fmt(radius.back()));
      require(p.d_c - 2.0 * p.r + 2.0 * radius.back() > 0.0, a, "radius",
              "with the margin d_c - 2 r = " + fmt(p.d_c - 2.0 * p.r) + " it leaves no safety distance");
      speed.push_back(a.number("max_speed", max_speed));
      require(!a.has("max_speed") || speed.back() > 0.0, a, "max_speed", "must be > 0, got " + fmt(speed.back()));
      waypoint_count.push_back(read_waypoints(a, s));
    }
  } else {
    ObjectReader g(top.raw("generator"), "generator", source, {"type", "count", "radius"});
    const std::string type = g.string("type", "");
    const long count = g.integer("count", 0);
    require(count >= 1, g, "count", "must be >= 1");
    require(count <= 100000000, g, "count", "at most 10^8 agents");
    check_memory(top, "generator.count", static_cast<std::size_t>(count), s.M(), s);
    require(type != "random" || s.workspace == WorkspaceShape::disk, g, "type",
            "the random generator places agents in a disk workspace; give agents for a box or none");
    if (type == "circle") {
      const double radius = g.number("radius", 0.5 * s.R);
      require(radius > 0.0 && radius < s.R, g, "radius", "must be in (0, R)");
      generate_circle(s, static_cast<std::size_t>(count), radius);
    } else if (type == "random") {
      // radius: [lo, hi], each agent's radius uniform in it (the circle's radius is the circle's)
      double lo = p.r, hi = p.r;
      if (g.has("radius")) {
        const json& rr = g.raw("radius");
        require(rr.is_array() && rr.size() == 2 && rr[0].is_number() && rr[1].is_number(), g, "radius",
                "expected [lo, hi], the range of the agents' radii [m]");
        lo = rr[0].get<double>();
        hi = rr[1].get<double>();
        require(std::isfinite(lo) && std::isfinite(hi) && lo > 0.0 && lo <= hi, g, "radius",
                "expected 0 < lo <= hi, got [" + fmt(lo) + ", " + fmt(hi) + "]");
        require(p.d_c - 2.0 * p.r + 2.0 * lo > 0.0, g, "radius",
                "lo = " + fmt(lo) + " leaves no safety distance with the margin d_c - 2 r = " +
                    fmt(p.d_c - 2.0 * p.r));
      }
      if (!generate_random(s, static_cast<std::size_t>(count), lo, hi))
        g.fail(g.at("count"), "cannot place " + std::to_string(count) +
                                  " starts and goals farther apart than their safety distances in the workspace");
    } else {
      const std::string hint = nearest_name(type, {"circle", "random"});
      g.fail(g.at("type"), "unknown generator \"" + type + "\" (expected \"circle\" or \"random\")" +
                               (hint.empty() ? "" : ", did you mean \"" + hint + "\"?"));
    }
  }

  // radii and speed limits are stored only where some agent differs from the default (the
  // random generator stores the radii it drew itself)
  if (has_agents) {
    if (std::any_of(radius.begin(), radius.end(), [&](double x) { return x != p.r; })) s.radius = radius;
    if (std::any_of(speed.begin(), speed.end(), [](double x) { return x > 0.0; })) s.max_speed = speed;
  } else if (max_speed > 0.0) {
    s.max_speed.assign(s.N(), max_speed);
  }

  auto name_of = [&](const char* field) {
    return [field, has_agents](std::size_t i) {
      return has_agents ? "agents[" + std::to_string(i) + "]." + field
                        : "generator: agent " + std::to_string(i) + " " + field;
    };
  };
  if (s.N() + s.M() < 2)
    top.fail("agents", "one agent and no static agent: the barrier needs a nearest agent "
                       "(keep the fence, or add a static agent)");
  check_separation(s, {&s.start, name_of("start")}, source);
  check_separation(s, {&s.goal, name_of("goal")}, source);
  finish_world(s, waypoint_count, name_of);
  s.events = read_events(top, s);
  return s;
}


json parse_json(const std::string& text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    // e.what() reads "[json.exception.parse_error.101] parse error at line 3, column 5: ..."
    // or, for a number beyond a double such as 1e999, "[json.exception.out_of_range.406] ..."
    std::string what = e.what();
    const auto at = what.find("] ");
    throw InputError(source, "", "malformed JSON: " + (at == std::string::npos ? what : what.substr(at + 2)));
  }
}

std::string apply_setting(json& doc, const std::string& setting) {
  const auto eq = setting.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set", "", "expected KEY=VALUE, got \"" + setting + "\"");
  const std::string key = setting.substr(0, eq), text = setting.substr(eq + 1);
  try {
    (void)json(setting).dump();  // JSON text is UTF-8: else scenario.json could not be written
  } catch (const json::type_error&) {
    throw InputError("--set", key, "not valid UTF-8");
  }
  json value;
  try {
    value = json::parse(text);
  } catch (const json::parse_error&) {
    value = text;  // a bare word: a string
  } catch (const json::out_of_range&) {  // 1e999: beyond a double
    throw InputError("--set", key, text + " is not a finite number");
  }
  if (!doc.is_object()) throw InputError("--set", key, "the scenario is not a JSON object");
  // a known top-level field or a dotted path into the document; else a controller option
  std::vector<std::string> parts;
  for (std::size_t a = 0;;) {
    const auto b = key.find('.', a);
    parts.push_back(key.substr(a, b == std::string::npos ? std::string::npos : b - a));
    if (b == std::string::npos) break;
    a = b + 1;
  }
  const bool top_field = std::find(kTopFields.begin(), kTopFields.end(), parts[0]) != kTopFields.end();
  // fields whose value is an array: their elements have no names to set
  for (const char* array_field : {"agents", "static_agents", "obstacles", "events"})
    if (parts.size() > 1 && parts[0] == array_field)
      throw InputError("--set", key, "\"" + parts[0] + "\" is an array: --set cannot address its elements "
                                     "(give them in a scenario file)");
  // options are flat (the running controller's) or blocks, one per controller (options_for). A
  // flat option set on blocks goes into every controller's block, and a block's option set on
  // flat options first copies them into every block: the controller that runs reads what it
  // would have read, whatever the order of the settings, and the document stays of one form
  if (!top_field && doc.contains("options")) {
    json& options = doc["options"];
    const bool block = is_controller(parts[0]) && (parts.size() > 1 || value.is_object());
    if (!block && options_are_blocks(options)) {
      for (const ControllerInfo& c : controllers()) options[c.name][key] = value;
      return "options." + key;
    }
    const bool flat = options.is_object() && !options.empty() &&
                      std::none_of(options.begin(), options.end(), [](const json& o) { return o.is_object(); });
    if (block && flat) {
      json blocks = json::object();
      for (const ControllerInfo& c : controllers()) blocks[c.name] = options;
      options = std::move(blocks);
    }
  }
  json* node = &doc;
  if (!top_field) node = &doc["options"];
  for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
    if (!node->is_object() && !node->is_null())  // "options": 5 and --set x.y=1
      throw InputError("--set", key, "cannot set a field inside a non-object");
    json& next = (*node)[parts[k]];
    if (next.is_null()) next = json::object();
    if (next.is_array())
      throw InputError("--set", key, "\"" + parts[k] + "\" is an array: --set cannot address its elements "
                                     "(give them in a scenario file)");
    if (!next.is_object())
      throw InputError("--set", key, "\"" + parts[k] + "\" is not an object in the scenario");
    node = &next;
  }
  if (!node->is_object() && !node->is_null())
    throw InputError("--set", key, "cannot set a field inside a non-object");
  (*node)[parts.back()] = value;
  return top_field ? key : "options." + key;
}


double Scenario::radius_spread() const {
  const std::size_t all = N() + M();
  if (all == 0) return 0.0;
  double lo = radius_of(0), hi = lo;
  for (std::size_t j = 1; j < all; ++j) {
    lo = std::min(lo, radius_of(j));
    hi = std::max(hi, radius_of(j));
  }
  return hi - lo;
}

bool Scenario::default_radii() const {
  for (std::size_t j = 0; j < N() + M(); ++j)
    if (radius_of(j) != params.r) return false;
  return true;
}

double Scenario::largest_excess() const {
  double e = 0.0;
  for (const double r_i : radius) e = std::max(e, r_i - params.r);
  for (const double r_s : static_radius) e = std::max(e, r_s - params.r);
  return e;
}

}  // namespace ftnav
