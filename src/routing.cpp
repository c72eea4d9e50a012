// Routes round obstacles: the visibility graph of the inflated obstacles and Dijkstra's
// shortest paths on it (src/routing.hpp).
#include "routing.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "ftnav/error.hpp"
#include "json_reader.hpp"

namespace ftnav {

namespace {

constexpr double kSlack = 1e-3;  ///< nodes stand (1 + kSlack) times the clearance off the shapes
constexpr double kQuantum = 0.05;  ///< [m] graphs are made for clearances rounded up to this
constexpr double kMaxTests = 2e6;  ///< node pairs over all graphs: beyond, routing is refused

// The nodes round the obstacles at distance off (the clearance with its slack), appended to out.
struct Nodes {
  std::vector<double>& out;
  double off;

  // the circumscribing polygon of the arc of radius off round p from angle a0 to a1 (a1 > a0):
  // the tangent points at a0 and a1 (distance off), between them the corners of the
  // circumscribed polygon (distance rho, halfway between k + 1 tangent lines)
  void arc(const double* p, double a0, double a1) {
    const int k = std::max(1, static_cast<int>(std::ceil((a1 - a0) / (std::numbers::pi / 4.0))));
    const double step = (a1 - a0) / k, rho = off / std::cos(0.5 * step);
    auto put = [&](double a, double radius) {
      out.push_back(p[0] + radius * std::cos(a));
      out.push_back(p[1] + radius * std::sin(a));
    };
    put(a0, off);
    for (int q = 0; q < k; ++q) put(a0 + (q + 0.5) * step, rho);
    put(a1, off);
  }

  // a polygon: an arc round each convex corner (no shortest path bends at a reflex one)
  void polygon(const std::vector<double>& q) {
    const std::size_t nv = q.size() / 2;
    double area2 = 0.0;
    for (std::size_t v = 0; v < nv; ++v) area2 += q[2 * v] * q[2 * ((v + 1) % nv) + 1] - q[2 * ((v + 1) % nv)] * q[2 * v + 1];
    const double sign = area2 >= 0.0 ? 1.0 : -1.0;  // +1: counter-clockwise
    for (std::size_t v = 0; v < nv; ++v) {
      const double* a = &q[2 * ((v + nv - 1) % nv)];
      const double* b = &q[2 * v];
      const double* d = &q[2 * ((v + 1) % nv)];
      const double turn = sign * ((b[0] - a[0]) * (d[1] - b[1]) - (b[1] - a[1]) * (d[0] - b[0]));
      if (turn <= 0.0) continue;
      // outward normals of the edges a->b and b->d (right of a counter-clockwise edge)
      const double n0 = std::atan2(-sign * (b[0] - a[0]), sign * (b[1] - a[1]));
      const double n1 = std::atan2(-sign * (d[0] - b[0]), sign * (d[1] - b[1]));
      // counter-clockwise the normal turns from n0 to n1 round a convex corner, clockwise
      // from n1 to n0: the arc is the exterior angle either way
      const double lo = sign > 0.0 ? n0 : n1;
      double hi = sign > 0.0 ? n1 : n0;
      while (hi < lo) hi += 2.0 * std::numbers::pi;
      arc(b, lo, hi);
    }
  }

  // a segment: a half turn round each end
  void segment(const std::vector<double>& q) {
    const double dir = std::atan2(q[3] - q[1], q[2] - q[0]);
    arc(&q[2], dir - 0.5 * std::numbers::pi, dir + 0.5 * std::numbers::pi);
    arc(&q[0], dir + 0.5 * std::numbers::pi, dir + 1.5 * std::numbers::pi);
  }

  // a circle: the 16-gon round it grown by off
  void circle(const double* centre, double radius) {
    constexpr int k = 16;
    const double rho = (radius + off) / std::cos(std::numbers::pi / k);
    for (int j = 0; j < k; ++j) {
      const double a = 2.0 * std::numbers::pi * j / k;
      out.push_back(centre[0] + rho * std::cos(a));
      out.push_back(centre[1] + rho * std::sin(a));
    }
  }

  // a box: 2D, a quarter turn round each corner; 3D, the 8 corners moved off it by off along
  // every axis (distance off sqrt 3)
  void box(const std::vector<double>& q, int dim) {
    if (dim == 2) {
      const double corners[4][2] = {{q[2], q[1]}, {q[2], q[3]}, {q[0], q[3]}, {q[0], q[1]}};
      for (int j = 0; j < 4; ++j) arc(corners[j], -0.5 * std::numbers::pi + j * 0.5 * std::numbers::pi, j * 0.5 * std::numbers::pi);
      return;
    }
    for (int j = 0; j < 8; ++j)
      for (int k = 0; k < 3; ++k) out.push_back((j >> k) & 1 ? q[3 + k] + off : q[k] - off);
  }

  // a sphere: the 8 corners of the cube round it grown by off, and the 6 axis points at
  // sqrt 3 times that half side
  void sphere(const double* centre, double radius) {
    const double rho = radius + off;
    for (int j = 0; j < 8; ++j)
      for (int k = 0; k < 3; ++k) out.push_back(centre[k] + ((j >> k) & 1 ? rho : -rho));
    for (int k = 0; k < 3; ++k)
      for (const double sgn : {-1.0, 1.0})
        for (int m = 0; m < 3; ++m) out.push_back(centre[m] + (m == k ? sgn * rho * std::sqrt(3.0) : 0.0));
  }
};

// The nodes round the obstacles for clearance c, (count x dim).
std::vector<double> graph_nodes(const Scenario& s, double c) {
  std::vector<double> out;
  Nodes nodes{out, c * (1.0 + kSlack)};
  for (const Obstacle& ob : s.obstacles) {
    switch (ob.shape) {
      case Obstacle::Shape::polygon: nodes.polygon(ob.points); break;
      case Obstacle::Shape::segment: nodes.segment(ob.points); break;
      case Obstacle::Shape::circle: nodes.circle(ob.points.data(), ob.radius); break;
      case Obstacle::Shape::box: nodes.box(ob.points, s.dimension); break;
      case Obstacle::Shape::sphere: nodes.sphere(ob.points.data(), ob.radius); break;
    }
  }
  return out;
}

// The visibility graph for one clearance: its nodes (those clear of every shape and in the
// workspace) and which pairs see each other.
struct Graph {
  std::vector<double> nodes;          ///< (V x dim)
  std::vector<std::uint8_t> visible;  ///< (V x V)
};

bool sees(const ObstacleMap& map, const double* a, const double* b, double c) {
  bool clear = true;
  map.for_each_part_near_motion(a, b, c, [&](std::uint32_t part) {
    if (clear && map.closest_on_motion(part, a, b) < c) clear = false;
  });
  return clear;
}

Graph make_graph(const Scenario& s, const ObstacleMap& map, double c) {
  const std::size_t dim = static_cast<std::size_t>(s.dimension);
  const std::vector<double> all = graph_nodes(s, c);
  Graph g;
  for (std::size_t q = 0; q * dim < all.size(); ++q) {
    const double* p = &all[q * dim];
    if (!s.in_workspace(p) || map.nearest(p, c).distance < c) continue;
    g.nodes.insert(g.nodes.end(), p, p + dim);
  }
  const std::size_t v = g.nodes.size() / dim;
  g.visible.assign(v * v, 0);
  for (std::size_t a = 0; a < v; ++a)
    for (std::size_t b = a + 1; b < v; ++b)
      g.visible[a * v + b] = g.visible[b * v + a] = sees(map, &g.nodes[a * dim], &g.nodes[b * dim], c) ? 1 : 0;
  return g;
}

double distance(const double* a, const double* b, std::size_t dim) {
  double d2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) d2 += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(d2);
}

// The shortest path from `from` to `to` through g's nodes (Dijkstra, dense: O(V^2)); appends
// the nodes between them to out; false if there is none.
bool shortest_path(const Graph& g, const ObstacleMap& map, const double* from, const double* to, double c,
                   std::size_t dim, std::vector<double>& out) {
  if (sees(map, from, to, c)) return true;
  const std::size_t v = g.nodes.size() / dim;
  // nodes 0..v-1 of the graph, v = from, v + 1 = to
  auto at = [&](std::size_t q) { return q < v ? &g.nodes[q * dim] : q == v ? from : to; };
  std::vector<std::uint8_t> sees_from(v), sees_to(v);
  for (std::size_t q = 0; q < v; ++q) {
    sees_from[q] = sees(map, from, at(q), c) ? 1 : 0;
    sees_to[q] = sees(map, at(q), to, c) ? 1 : 0;
  }
  auto linked = [&](std::size_t a, std::size_t b) {
    if (a == v) return b < v ? sees_from[b] != 0 : false;
    if (b == v + 1) return a < v ? sees_to[a] != 0 : false;
    return a < v && b < v && g.visible[a * v + b] != 0;
  };
  std::vector<double> best(v + 2, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> prev(v + 2, v + 2);
  std::vector<std::uint8_t> done(v + 2, 0);
  best[v] = 0.0;
  for (;;) {
    std::size_t u = v + 2;
    for (std::size_t q = 0; q < v + 2; ++q)
      if (!done[q] && std::isfinite(best[q]) && (u == v + 2 || best[q] < best[u])) u = q;
    if (u == v + 2) return false;
    if (u == v + 1) break;
    done[u] = 1;
    for (std::size_t q = 0; q < v + 2; ++q) {
      if (done[q] || q == u || !linked(u, q)) continue;
      const double d = best[u] + distance(at(u), at(q), dim);
      if (d < best[q]) {
        best[q] = d;
        prev[q] = u;
      }
    }
  }
  std::vector<std::size_t> path;
  for (std::size_t q = prev[v + 1]; q != v; q = prev[q]) path.push_back(q);
  for (auto it = path.rbegin(); it != path.rend(); ++it) out.insert(out.end(), at(*it), at(*it) + dim);
  return true;
}

}  // namespace

void plan_routes(Scenario& s) {
  s.route = s.waypoints;
  s.route_start = s.waypoint_start;
  if (s.routing != "visibility" || !s.has_obstacles()) return;
  const std::size_t n = s.N(), dim = static_cast<std::size_t>(s.dimension);
  const ObstacleMap map(s);
  // one graph per clearance rounded up to kQuantum (agents of nearly one radius share it; its
  // nodes and edges keep at least their clearance), legs from and to an agent's own points are
  // checked at its own clearance
  std::map<double, Graph> graphs;
  double tests = 0.0;  // node pairs of the graphs made so far
  std::vector<double> route;
  std::vector<std::uint32_t> start(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double c = s.obstacle_clearance(i), graph_c = std::ceil(c / kQuantum) * kQuantum;
    auto it = graphs.find(graph_c);
    if (it == graphs.end()) {
      const double nodes = static_cast<double>(graph_nodes(s, graph_c).size() / dim);
      tests += 0.5 * nodes * nodes;
      if (tests > kMaxTests)
        throw InputError(s.source, "routing",
                         "the visibility graphs would need " + json_reader::fmt(tests) + " visibility tests (" +
                             json_reader::fmt(nodes) + " nodes round the obstacles, " + std::to_string(graphs.size() + 1) +
                             " clearances), more than " + json_reader::fmt(kMaxTests) +
                             ": too many obstacles or agent radii for routing \"visibility\"");
      it = graphs.emplace(graph_c, make_graph(s, map, graph_c)).first;
    }
    // the legs: start, each waypoint, goal
    std::vector<const double*> stops = {&s.start[i * dim]};
    const std::size_t w0 = s.waypoint_start.empty() ? 0 : s.waypoint_start[i];
    const std::size_t w1 = s.waypoint_start.empty() ? 0 : s.waypoint_start[i + 1];
    for (std::size_t w = w0; w < w1; ++w) stops.push_back(&s.waypoints[w * dim]);
    stops.push_back(&s.goal[i * dim]);
    for (std::size_t leg = 0; leg + 1 < stops.size(); ++leg) {
      if (!shortest_path(it->second, map, stops[leg], stops[leg + 1], c, dim, route))
        throw InputError(s.source, "routing",
                         "no path for agent " + std::to_string(i) + (leg + 2 < stops.size() ? " to its waypoint " +
                         std::to_string(leg) : std::string(" to its goal")) +
                             " that keeps its obstacle clearance of " + json_reader::fmt(c) + " m");
      if (leg + 2 < stops.size()) route.insert(route.end(), stops[leg + 1], stops[leg + 1] + dim);
    }
    start[i + 1] = static_cast<std::uint32_t>(route.size() / dim);
  }
  s.route = std::move(route);
  s.route_start = start[n] > 0 ? std::move(start) : std::vector<std::uint32_t>{};
}

}  // namespace ftnav
