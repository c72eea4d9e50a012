// Reading and checking the world of a scenario: workspace, obstacles, waypoints
// (docs/scenario-format.md). Every check names the field path it failed on.
#include "world_io.hpp"

#include <cmath>

namespace ftnav {

using nlohmann::json;
using namespace json_reader;

namespace {

// orientation of (a, b, c): > 0 counter-clockwise
double orient(const double* a, const double* b, const double* c) {
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

bool on_segment(const double* a, const double* b, const double* p) {
  return std::min(a[0], b[0]) <= p[0] && p[0] <= std::max(a[0], b[0]) && std::min(a[1], b[1]) <= p[1] &&
         p[1] <= std::max(a[1], b[1]);
}

// the closed segments [a, b] and [c, d] share a point
bool segments_meet(const double* a, const double* b, const double* c, const double* d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}

// a list of points [[x, y], ...] at `path`
// a polygon: at least 3 vertices, no zero-length edge, no two edges meeting except adjacent
// ones at their shared vertex (simple), a positive area. O(V^2).
void check_polygon(const std::vector<double>& q, const ObjectReader& r) {
  const std::size_t nv = q.size() / 2;
  if (nv < 3) r.fail(r.at("polygon"), "needs at least 3 vertices, got " + std::to_string(nv));
  if (nv > 20000) r.fail(r.at("polygon"), "at most 20000 vertices per polygon, got " + std::to_string(nv));
  double area2 = 0.0;
  for (std::size_t v = 0; v < nv; ++v) {
    const std::size_t u = (v + 1) % nv;
    if (q[2 * v] == q[2 * u] && q[2 * v + 1] == q[2 * u + 1])
      r.fail(r.at("polygon") + "[" + std::to_string(u) + "]", "repeats the vertex before it (a zero-length edge)");
    area2 += q[2 * v] * q[2 * u + 1] - q[2 * u] * q[2 * v + 1];
  }
  for (std::size_t v = 0; v < nv; ++v)
    for (std::size_t u = v + 1; u < nv; ++u) {
      const bool adjacent = u == v + 1 || (v == 0 && u == nv - 1);
      const double *a = &q[2 * v], *b = &q[2 * ((v + 1) % nv)], *c = &q[2 * u], *d = &q[2 * ((u + 1) % nv)];
      if (adjacent) {
        // adjacent edges share one vertex; they must not fold back over each other
        const double* shared = u == v + 1 ? b : a;
        const double* far1 = u == v + 1 ? a : b;
        const double* far2 = u == v + 1 ? d : c;
        if (orient(shared, far1, far2) == 0 &&
            (far1[0] - shared[0]) * (far2[0] - shared[0]) + (far1[1] - shared[1]) * (far2[1] - shared[1]) > 0)
          r.fail(r.at("polygon"), "edges " + std::to_string(v) + " and " + std::to_string(u) + " overlap (degenerate)");
        continue;
      }
      if (segments_meet(a, b, c, d))
        r.fail(r.at("polygon"), "not simple: edges " + std::to_string(v) + " and " + std::to_string(u) + " intersect");
    }
  if (!(std::abs(area2) > 0.0)) r.fail(r.at("polygon"), "has zero area (degenerate)");
}

// {"min": [...], "max": [...]} at parent.key: min then max, min < max in every coordinate
std::vector<double> read_box(const ObjectReader& parent, const std::string& key, int dim, const std::string& source) {
  ObjectReader b(parent.raw(key), parent.at(key), source, {"min", "max"});
  require(b.has("min"), b, "min", "missing");
  require(b.has("max"), b, "max", "missing");
  std::vector<double> out;
  read_point(b.raw("min"), dim, b.at("min"), source, out);
  read_point(b.raw("max"), dim, b.at("max"), source, out);
  for (int k = 0; k < dim; ++k)
    require(out[k] < out[dim + k], b, "min",
            "must be < max in every coordinate, got " + fmt(out[k]) + " >= " + fmt(out[dim + k]) + " in coordinate " +
                std::to_string(k));
  return out;
}

Obstacle read_obstacle(const json& j, const std::string& path, const Scenario& s, const std::string& source) {
  ObjectReader r(j, path, source, {"polygon", "segment", "circle", "box", "sphere", "label"});
  Obstacle ob;
  ob.label = r.string("label", "");
  int shapes = 0;
  for (const char* key : {"polygon", "segment", "circle", "box", "sphere"}) shapes += r.has(key) ? 1 : 0;
  if (shapes != 1)
    r.fail(path, shapes == 0 ? "expected one of polygon, segment, circle (2D), box, sphere (3D)"
                             : "give one shape per obstacle");
  const bool two = s.dimension == 2;
  auto need_2d = [&](const char* key) {
    if (!two) r.fail(r.at(key), std::string("a ") + key + " is a 2D shape; a 3D scenario takes box or sphere");
  };
  if (r.has("polygon")) {
    need_2d("polygon");
    ob.shape = Obstacle::Shape::polygon;
    ob.points = read_points(r.raw("polygon"), 2, r.at("polygon"), source);
    check_polygon(ob.points, r);
  } else if (r.has("segment")) {
    need_2d("segment");
    ob.shape = Obstacle::Shape::segment;
    ob.points = read_points(r.raw("segment"), 2, r.at("segment"), source);
    if (ob.points.size() != 4) r.fail(r.at("segment"), "expected its 2 ends, got " + std::to_string(ob.points.size() / 2));
    if (ob.points[0] == ob.points[2] && ob.points[1] == ob.points[3]) r.fail(r.at("segment"), "has zero length");
  } else if (r.has("circle") || r.has("sphere")) {
    const char* key = r.has("circle") ? "circle" : "sphere";
    if (r.has("circle")) need_2d("circle");
    if (r.has("sphere") && two) r.fail(r.at("sphere"), "a sphere is a 3D shape; a 2D scenario takes circle");
    ob.shape = r.has("circle") ? Obstacle::Shape::circle : Obstacle::Shape::sphere;
    ObjectReader c(r.raw(key), r.at(key), source, {"center", "radius"});
    require(c.has("center"), c, "center", "missing");
    read_point(c.raw("center"), s.dimension, c.at("center"), source, ob.points);
    require(c.has("radius"), c, "radius", "missing");
    ob.radius = c.number("radius", 0.0);
    require(ob.radius > 0.0, c, "radius", "must be > 0, got " + fmt(ob.radius));
  } else {
    ob.shape = Obstacle::Shape::box;
    ob.points = read_box(r, "box", s.dimension, source);
  }
  return ob;
}

}  // namespace

void read_world(const ObjectReader& top, Scenario& s) {
  const std::string& source = s.source;
  if (top.has("workspace")) {
    ObjectReader w(top.raw("workspace"), "workspace", source, {"disk", "box", "none"});
    int kinds = 0;
    for (const char* key : {"disk", "box", "none"}) kinds += w.has(key) ? 1 : 0;
    if (kinds != 1) w.fail("workspace", "expected one of {\"disk\": {}}, {\"box\": {min, max}}, {\"none\": {}}");
    if (w.has("disk")) {
      ObjectReader(w.raw("disk"), w.at("disk"), source, {});
    } else if (w.has("none")) {
      ObjectReader(w.raw("none"), w.at("none"), source, {});
      s.workspace = WorkspaceShape::none;
    } else {
      s.workspace = WorkspaceShape::box;
      const std::vector<double> corners = read_box(w, "box", s.dimension, source);
      s.box_min.assign(corners.begin(), corners.begin() + s.dimension);
      s.box_max.assign(corners.begin() + s.dimension, corners.end());
      // R: the smallest disk at the origin holding the box (its divergence bound is 10 R)
      double r2 = 0.0;
      for (int k = 0; k < s.dimension; ++k) r2 += std::max(s.box_min[k] * s.box_min[k], s.box_max[k] * s.box_max[k]);
      s.R = std::sqrt(r2);
    }
  }
  if (!top.has("obstacles")) return;
  const json& arr = top.raw("obstacles");
  require(arr.is_array(), top, "obstacles", "expected an array, got " + type_name(arr));
  require(arr.size() <= 1000000, top, "obstacles", "at most 10^6 obstacles");
  for (std::size_t k = 0; k < arr.size(); ++k)
    s.obstacles.push_back(read_obstacle(arr[k], "obstacles[" + std::to_string(k) + "]", s, source));
}

std::size_t read_waypoints(const ObjectReader& agent, Scenario& s) {
  if (!agent.has("waypoints")) return 0;
  const std::vector<double> q = read_points(agent.raw("waypoints"), s.dimension, agent.at("waypoints"), s.source);
  s.waypoints.insert(s.waypoints.end(), q.begin(), q.end());
  return q.size() / static_cast<std::size_t>(s.dimension);
}

std::string obstacle_name(const Scenario& s, std::uint32_t obstacle) {
  if (obstacle == ObstacleMap::kWall) return "a wall of the workspace box";
  const Obstacle& ob = s.obstacles[obstacle];
  return "obstacles[" + std::to_string(obstacle) + "] (" + shape_name(ob.shape) +
         (ob.label.empty() ? "" : " " + ob.label) + ")";
}

void check_obstacle_clearance(const Scenario& s, const std::vector<double>& x,
                              const std::function<std::size_t(std::size_t)>& agent_of,
                              const std::function<std::string(std::size_t)>& name) {
  if (!s.has_obstacles()) return;
  const ObstacleMap map(s);
  const std::size_t dim = static_cast<std::size_t>(s.dimension), count = x.size() / dim;
  for (std::size_t q = 0; q < count; ++q) {
    const double clearance = s.obstacle_clearance(agent_of(q));
    const ObstacleContact c = map.nearest(&x[q * dim], clearance);
    if (c.distance < clearance)
      throw InputError(s.source, name(q),
                       (c.distance < 0.0 ? "inside " + obstacle_name(s, map.part_obstacle(c.part))
                                         : fmt(c.distance) + " m from " + obstacle_name(s, map.part_obstacle(c.part))) +
                           ", closer than its obstacle clearance r_i + d_c - 2 r = " + fmt(clearance));
  }
}

}  // namespace ftnav
