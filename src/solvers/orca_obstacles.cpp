// ORCA against obstacles; see orca_obstacles.hpp for what each shape becomes.
//
// RVO2's edge lines, restated. Notation: the agent at x with velocity v [m/s], planning radius
// R [m] against obstacles, horizon tau = time_horizon_obst [s]; an edge from vertex A to its
// next vertex B of a counter-clockwise loop (the obstacle on the left of A -> B), p1 = A - x,
// p2 = B - x [m]. A directed line (point q, direction d) allows the velocities on its left:
// the half-plane n . v >= n . q with n = d turned by +90 degrees.
//
//   seen:      only from outside, det(A - x, B - A) < 0 (x right of the line A -> B), and
//              only within range: dist^2(x, [A, B]) < (tau max_speed + R)^2 [m^2];
//   order:     nearest edge first (dist^2), ties to the lowest part, then the lowest vertex;
//   covered:   skipped if an earlier obstacle line already leaves out both cut-off disks,
//              i.e. violation(line, p_k / tau) >= R / tau - 1e-5 for k = 1, 2 [m/s];
//   collision: with s = -p1 . (B - A) / |B - A|^2 the parameter of x's foot on the edge's line:
//              A within R (s < 0): the line through 0 away from A, if A is convex;
//              B within R (s > 1): the same for B, if B is convex and the next edge does not
//              take care of it (det(p2, dir_B) >= 0); the interior within R (0 <= s < 1): the
//              line through 0 along the edge, v away from it;
//   legs:      the sides of the velocity obstacle, from p1 (left) and p2 (right) rotated by
//              the angle whose sine is R / |p| (tangents to the disk of radius R at the
//              vertex); both from A (or B) when the edge is seen end-on, the disk of A (B)
//              then its whole obstacle (none if that vertex is non-convex); at a non-convex
//              vertex the leg is the edge's own line; a leg that points into the neighbouring
//              edge is replaced by that edge's direction and marked foreign;
//   project:   v onto the velocity obstacle truncated at tau, whose cut-off is the segment
//              [p1 / tau, p2 / tau] with disks of radius R / tau at its ends: onto the left
//              or right cut-off disk when v lies behind that end and outside its leg, else
//              onto the nearest of the cut-off segment, the left leg and the right leg; a
//              projection onto a foreign leg adds no line (the neighbouring edge adds it).
#include "solvers/orca_obstacles.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "ftnav/scenario.hpp"

namespace ftnav::orca {

namespace {

// RVO2's RVO_EPSILON, the slack of its "already covered" test [m/s]
constexpr double kCovered = 1e-5;

double det(const Vec<2>& a, const Vec<2>& b) { return a.x() * b.y() - a.y() * b.x(); }

// the directed line (q, d) as the half-plane of its left side
HalfSpace<2> left_of(const Vec<2>& q, const Vec<2>& d) {
  const Vec<2> n(-d.y(), d.x());
  return {n, n.dot(q)};
}

// the tangents from the origin to the disk of radius R at p (|p| > R), as unit vectors:
// p rotated by +asin(R / |p|) (left) and by -asin(R / |p|) (right)
Vec<2> left_leg(const Vec<2>& p, double R) {
  const double p2 = p.squaredNorm(), leg = std::sqrt(std::max(0.0, p2 - R * R));
  return Vec<2>(p.x() * leg - p.y() * R, p.x() * R + p.y() * leg) / p2;
}
Vec<2> right_leg(const Vec<2>& p, double R) {
  const double p2 = p.squaredNorm(), leg = std::sqrt(std::max(0.0, p2 - R * R));
  return Vec<2>(p.x() * leg + p.y() * R, -p.x() * R + p.y() * leg) / p2;
}

// squared distance from x to the segment [a, b] [m^2]
double segment_distance2(const Vec<2>& a, const Vec<2>& b, const Vec<2>& x) {
  const Vec<2> e = b - a;
  const double t = (x - a).dot(e) / e.squaredNorm();
  if (t < 0.0) return (x - a).squaredNorm();
  if (t > 1.0) return (x - b).squaredNorm();
  return (x - (a + t * e)).squaredNorm();
}

// The sides of one edge's velocity obstacle (header: legs). a, b: the edge's vertices, made
// one when the edge is seen end-on.
struct Legs {
  std::uint32_t a, b;
  Vec<2> left, right;  ///< unit directions from the cut-off ends, away from the origin
  bool left_foreign = false, right_foreign = false;
};

// false: the edge adds nothing (seen end-on past a non-convex vertex)
bool edge_legs(const ObstacleLoops& loops, const Vec<2>& p1, const Vec<2>& p2, double s, double dist2_line,
               double R, Legs& g) {
  const LoopVertex *A = &loops.vertex(g.a), *B = &loops.vertex(g.b);
  if (s < 0.0 && dist2_line <= R * R) {  // seen end-on: A's disk is the whole obstacle
    if (!A->convex) return false;
    g.b = g.a;
    B = A;
    g.left = left_leg(p1, R);
    g.right = right_leg(p1, R);
  } else if (s > 1.0 && dist2_line <= R * R) {  // seen end-on: B's disk is
    if (!B->convex) return false;
    g.a = g.b;
    A = B;
    g.left = left_leg(p2, R);
    g.right = right_leg(p2, R);
  } else {  // the usual case; a non-convex vertex's leg continues the edge's line
    g.left = A->convex ? left_leg(p1, R) : Vec<2>(-A->unit_dir);
    g.right = B->convex ? right_leg(p2, R) : A->unit_dir;
  }
  // a leg of a convex vertex that points into the neighbouring edge: that edge's line instead
  const Vec<2> back = -loops.vertex(A->prev).unit_dir;
  if (A->convex && det(g.left, back) >= 0.0) {
    g.left = back;
    g.left_foreign = true;
  }
  if (B->convex && det(g.right, B->unit_dir) <= 0.0) {
    g.right = B->unit_dir;
    g.right_foreign = true;
  }
  return true;
}

// One edge's line (header: covered, collision, legs, project), or none. earlier: the obstacle
// lines so far.
std::optional<HalfSpace<2>> edge_half_space(const ObstacleLoops& loops, std::span<const HalfSpace<2>> earlier,
                                            std::uint32_t first, const Vec<2>& x, const Vec<2>& v,
                                            const ObstacleAgent& agent) {
  const double R = agent.radius, inv_tau = 1.0 / agent.time_horizon_obst, R2 = R * R;
  const LoopVertex& A = loops.vertex(first);
  const LoopVertex& B = loops.vertex(A.next);
  const Vec<2> p1 = A.point - x, p2 = B.point - x, c1 = inv_tau * p1, c2 = inv_tau * p2;
  for (const HalfSpace<2>& l : earlier)
    if (violation(l, c1) - inv_tau * R >= -kCovered && violation(l, c2) - inv_tau * R >= -kCovered)
      return std::nullopt;

  // collision: a line through the origin
  const Vec<2> edge = B.point - A.point;
  const double s = -p1.dot(edge) / edge.squaredNorm(), dist2_line = (-p1 - s * edge).squaredNorm();
  if (s < 0.0 && p1.squaredNorm() <= R2) {
    if (!A.convex) return std::nullopt;
    return HalfSpace<2>{Vec<2>(-p1.normalized()), 0.0};
  }
  if (s > 1.0 && p2.squaredNorm() <= R2) {
    if (!B.convex || det(p2, B.unit_dir) < 0.0) return std::nullopt;
    return HalfSpace<2>{Vec<2>(-p2.normalized()), 0.0};
  }
  if (s >= 0.0 && s < 1.0 && dist2_line <= R2) return left_of(Vec<2>::Zero(), -A.unit_dir);

  Legs g{first, A.next, {}, {}};
  if (!edge_legs(loops, p1, p2, s, dist2_line, R, g)) return std::nullopt;
  const LoopVertex& a = loops.vertex(g.a);
  const LoopVertex& b = loops.vertex(g.b);
  const bool end_on = g.a == g.b;
  const Vec<2> left_cut = inv_tau * (a.point - x), right_cut = inv_tau * (b.point - x);
  const Vec<2> cut = right_cut - left_cut;
  // v's foot on the cut-off segment (its parameter t) and on each leg (t_left, t_right) [m/s]
  const double t = end_on ? 0.5 : (v - left_cut).dot(cut) / cut.squaredNorm();
  const double t_left = (v - left_cut).dot(g.left), t_right = (v - right_cut).dot(g.right);
  if ((t < 0.0 && t_left < 0.0) || (end_on && t_left < 0.0 && t_right < 0.0)) {
    const Vec<2> w = (v - left_cut).normalized();  // onto the left cut-off disk
    return HalfSpace<2>{w, w.dot(left_cut) + R * inv_tau};
  }
  if (t > 1.0 && t_right < 0.0) {
    const Vec<2> w = (v - right_cut).normalized();  // onto the right cut-off disk
    return HalfSpace<2>{w, w.dot(right_cut) + R * inv_tau};
  }
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double d2_cut = t < 0.0 || t > 1.0 || end_on ? inf : (v - (left_cut + t * cut)).squaredNorm();
  const double d2_left = t_left < 0.0 ? inf : (v - (left_cut + t_left * g.left)).squaredNorm();
  const double d2_right = t_right < 0.0 ? inf : (v - (right_cut + t_right * g.right)).squaredNorm();
  // each line passes R / tau outside its side of the truncated obstacle
  auto shifted = [&](const Vec<2>& q, const Vec<2>& d) {
    return left_of(q + R * inv_tau * Vec<2>(-d.y(), d.x()), d);
  };
  if (d2_cut <= d2_left && d2_cut <= d2_right) return shifted(left_cut, -a.unit_dir);
  if (d2_left <= d2_right) {
    if (g.left_foreign) return std::nullopt;
    return shifted(left_cut, g.left);
  }
  if (g.right_foreign) return std::nullopt;
  return shifted(right_cut, -g.right);
}

// the edges of a polygon edge or segment part that x sees from outside within range (header)
void add_edges(const Scenario& s, const ObstacleMap& map, const ObstacleLoops& loops, std::uint32_t part,
               const Vec<2>& x, double range2, std::vector<PendingHalfSpace<2>>& edges) {
  const std::uint32_t o = map.part_obstacle(part), first = loops.first_vertex(o);
  // a polygon's edge is one edge of its loop; a segment is a loop of two, one edge a side
  const bool segment = s.obstacles[o].shape == Obstacle::Shape::segment;
  const std::uint32_t count = segment ? 2 : 1, start = segment ? first : first + map.part_edge(part);
  for (std::uint32_t k = start; k < start + count; ++k) {
    const LoopVertex& A = loops.vertex(k);
    const Vec<2>& b = loops.vertex(A.next).point;
    if (det(A.point - x, b - A.point) >= 0.0) continue;  // x on the line or on its obstacle side
    const double d2 = segment_distance2(A.point, b, x);
    if (d2 < range2) edges.push_back({d2, part, k, {Vec<2>::Zero(), 0.0}});
  }
}

}  // namespace

ObstacleLoops::ObstacleLoops(const std::vector<Obstacle>& obstacles) : first_(obstacles.size(), kNone) {
  for (std::size_t o = 0; o < obstacles.size(); ++o) {
    const Obstacle& ob = obstacles[o];
    if (ob.shape != Obstacle::Shape::polygon && ob.shape != Obstacle::Shape::segment) continue;
    const std::size_t nv = ob.points.size() / 2;
    double area2 = 0.0;  // twice the signed area: > 0 counter-clockwise (as ObstacleMap)
    for (std::size_t k = 0; k < nv; ++k) {
      const std::size_t u = (k + 1) % nv;
      area2 += ob.points[2 * k] * ob.points[2 * u + 1] - ob.points[2 * u] * ob.points[2 * k + 1];
    }
    const auto first = static_cast<std::uint32_t>(vertices_.size());
    first_[o] = first;
    for (std::size_t k = 0; k < nv; ++k) {
      const std::size_t src = ob.shape == Obstacle::Shape::segment || area2 >= 0.0 ? k : nv - 1 - k;
      LoopVertex w;
      w.point = Vec<2>(ob.points[2 * src], ob.points[2 * src + 1]);
      w.prev = first + static_cast<std::uint32_t>((k + nv - 1) % nv);
      w.next = first + static_cast<std::uint32_t>((k + 1) % nv);
      vertices_.push_back(w);
    }
    for (std::size_t k = 0; k < nv; ++k) {
      LoopVertex& w = vertices_[first + k];
      w.unit_dir = (vertices_[w.next].point - w.point).normalized();
      // convex: from the previous vertex through this one to the next is a left turn (or straight)
      if (nv > 2) w.convex = det(w.point - vertices_[w.prev].point, vertices_[w.next].point - w.point) >= 0.0;
    }
  }
}

template <int D>
std::size_t obstacle_half_spaces(const Scenario& s, const ObstacleMap& map, const ObstacleLoops& loops,
                                 const Vec<D>& x, const Vec<D>& v, const ObstacleAgent& agent,
                                 ObstacleScratch<D>& scratch, std::vector<HalfSpace<D>>& h) {
  const std::size_t begin = h.size();
  scratch.inside.clear();
  scratch.edges.clear();
  scratch.statics.clear();
  const double tau = agent.time_horizon_obst, range = tau * agent.max_speed + agent.radius;  // [m]
  map.for_each_near(x.data(), range, [&](const ObstacleContact& c) {
    const std::uint32_t o = map.part_obstacle(c.part);
    const Obstacle* ob = o == ObstacleMap::kWall ? nullptr : &s.obstacles[o];
    const Vec<D> normal = Eigen::Map<const Vec<D>>(c.normal);
    const bool loop = ob && (ob->shape == Obstacle::Shape::polygon || ob->shape == Obstacle::Shape::segment);
    if (ob && ob->shape == Obstacle::Shape::polygon && c.distance < 0.0) {
      // x inside a polygon (RVO2 sees none of its edges from there): do not go deeper, the
      // line through 0 across the outward normal of its nearest edge
      scratch.inside.push_back({c.distance, c.part, 0, {normal, 0.0}});
    } else if (loop) {
      if constexpr (D == 2) add_edges(s, map, loops, c.part, x, range * range, scratch.edges);
    } else if (ob && (ob->shape == Obstacle::Shape::circle || ob->shape == Obstacle::Shape::sphere)) {
      // a static disk (ball) of the obstacle's radius: combined radius r_o + R
      const Vec<D> centre = Eigen::Map<const Vec<D>>(ob->points.data());
      scratch.statics.push_back({c.distance, c.part, 0,
                                 orca_half_space<D>(Vec<D>(centre - x), v, ob->radius + agent.radius, tau,
                                                    agent.time_step, 1.0, v)});
    } else if (c.distance > 0.0) {
      // a box or a wall: its nearest point, a static agent of radius 0
      const Vec<D> point = Eigen::Map<const Vec<D>>(c.point);
      scratch.statics.push_back({c.distance, c.part, 0,
                                 orca_half_space<D>(Vec<D>(point - x), v, agent.radius, tau, agent.time_step, 1.0, v)});
    } else {
      // inside a box or beyond a wall: do not go deeper, as inside a polygon
      scratch.statics.push_back({c.distance, c.part, 0, {normal, 0.0}});
    }
  });
  for (auto* list : {&scratch.inside, &scratch.edges, &scratch.statics}) std::sort(list->begin(), list->end());
  for (const PendingHalfSpace<D>& p : scratch.inside) h.push_back(p.h);
  if constexpr (D == 2) {
    for (const PendingHalfSpace<2>& e : scratch.edges) {
      const std::span<const HalfSpace<2>> earlier(h.data() + begin, h.size() - begin);
      if (const auto line = edge_half_space(loops, earlier, e.vertex, x, v, agent)) h.push_back(*line);
    }
  }
  for (const PendingHalfSpace<D>& p : scratch.statics) h.push_back(p.h);
  return h.size() - begin;
}

template std::size_t obstacle_half_spaces<2>(const Scenario&, const ObstacleMap&, const ObstacleLoops&, const Vec<2>&,
                                             const Vec<2>&, const ObstacleAgent&, ObstacleScratch<2>&,
                                             std::vector<HalfSpace<2>>&);
template std::size_t obstacle_half_spaces<3>(const Scenario&, const ObstacleMap&, const ObstacleLoops&, const Vec<3>&,
                                             const Vec<3>&, const ObstacleAgent&, ObstacleScratch<3>&,
                                             std::vector<HalfSpace<3>>&);

}  // namespace ftnav::orca
