// ObstacleMap (include/ftnav/obstacles.hpp): the parts of the obstacles, their signed
// distances, the closest approach of a straight-line motion, and the static grid that bins them.
#include <algorithm>
#include <cmath>

#include "ftnav/scenario.hpp"

namespace ftnav {

const char* shape_name(Obstacle::Shape shape) {
  switch (shape) {
    case Obstacle::Shape::polygon: return "polygon";
    case Obstacle::Shape::segment: return "segment";
    case Obstacle::Shape::circle: return "circle";
    case Obstacle::Shape::box: return "box";
    case Obstacle::Shape::sphere: return "sphere";
  }
  return "?";
}

bool Scenario::in_workspace(const double* x) const {
  const auto dim = static_cast<std::size_t>(dimension);
  if (workspace == WorkspaceShape::none) return true;
  if (workspace == WorkspaceShape::box) {
    for (std::size_t k = 0; k < dim; ++k)
      if (!(x[k] >= box_min[k] && x[k] <= box_max[k])) return false;
    return true;
  }
  double r2 = 0.0;
  for (std::size_t k = 0; k < dim; ++k) r2 += x[k] * x[k];
  return r2 < R * R;  // as starts and goals are checked: at R is outside
}

namespace {

// the point of the segment [a, b] nearest to x, as its parameter in [0, 1]
double segment_parameter(const double* a, const double* b, const double* x, int dim) {
  double ab2 = 0.0, ax_ab = 0.0;
  for (int k = 0; k < dim; ++k) {
    ab2 += (b[k] - a[k]) * (b[k] - a[k]);
    ax_ab += (x[k] - a[k]) * (b[k] - a[k]);
  }
  return ab2 > 0.0 ? std::clamp(ax_ab / ab2, 0.0, 1.0) : 0.0;
}

double point_segment_distance(const double* x, const double* a, const double* b, int dim) {
  const double s = segment_parameter(a, b, x, dim);
  double d2 = 0.0;
  for (int k = 0; k < dim; ++k) {
    const double d = x[k] - (a[k] + s * (b[k] - a[k]));
    d2 += d * d;
  }
  return std::sqrt(d2);
}

double cross2(const double* o, const double* a, const double* b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

// the distance between the segments [p, q] and [a, b] in the plane: 0 if they meet, else the
// least of the four end-to-segment distances
double segment_segment_distance_2d(const double* p, const double* q, const double* a, const double* b) {
  const double d1 = cross2(a, b, p), d2 = cross2(a, b, q), d3 = cross2(p, q, a), d4 = cross2(p, q, b);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0.0;
  return std::min({point_segment_distance(p, a, b, 2), point_segment_distance(q, a, b, 2),
                   point_segment_distance(a, p, q, 2), point_segment_distance(b, p, q, 2)});
}

// min over s in [0, 1] of the squared distance from x + s w to the box [lo, hi]: a convex
// piecewise quadratic in s, whose pieces end where a coordinate enters or leaves its slab;
// each piece's minimum is in closed form
double motion_box_distance2(const double* x, const double* w, const double* lo, const double* hi, int dim) {
  double cut[8] = {0.0, 1.0};
  int n = 2;
  for (int k = 0; k < dim; ++k) {
    if (w[k] == 0.0) continue;
    for (const double edge : {lo[k], hi[k]}) {
      const double s = (edge - x[k]) / w[k];
      if (s > 0.0 && s < 1.0) cut[n++] = s;
    }
  }
  for (int a = 1; a < n; ++a)  // insertion sort of at most 8 (std::sort drew a false -Warray-bounds)
    for (int b = a; b > 0 && cut[b] < cut[b - 1]; --b) std::swap(cut[b], cut[b - 1]);
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c + 1 < n; ++c) {
    // on [s0, s1] each coordinate is below, in or above its slab throughout: the squared
    // distance is sum over the outside coordinates of (x_k + s w_k - edge_k)^2 = A s^2 + B s + C
    const double s0 = cut[c], s1 = cut[c + 1], mid = 0.5 * (s0 + s1);
    double A = 0.0, B = 0.0, C = 0.0;
    for (int k = 0; k < dim; ++k) {
      const double at = x[k] + mid * w[k];
      const double edge = at < lo[k] ? lo[k] : at > hi[k] ? hi[k] : std::numeric_limits<double>::quiet_NaN();
      if (std::isnan(edge)) continue;
      const double o = x[k] - edge;
      A += w[k] * w[k];
      B += 2.0 * o * w[k];
      C += o * o;
    }
    const double s = A > 0.0 ? std::clamp(-B / (2.0 * A), s0, s1) : s0;
    best = std::min({best, std::max(0.0, (A * s + B) * s + C), std::max(0.0, (A * s1 + B) * s1 + C)});
  }
  return best;
}

}  // namespace

const ObstacleMap& ObstacleMap::none() {
  static const ObstacleMap empty;
  return empty;
}

ObstacleMap::ObstacleMap(const Scenario& s) : dim_(s.dimension) {
  for (std::size_t o = 0; o < s.obstacles.size(); ++o) add_obstacle(s, static_cast<std::uint32_t>(o));
  bin_parts(2.0 * s.params.d_c);
  if (s.workspace != WorkspaceShape::box) return;
  // the box's walls: one half-space per face, normal into the box, after every binned part
  for (int k = 0; k < dim_; ++k)
    for (const int side : {0, 1}) {
      Part w;
      w.kind = Part::kWall;
      w.obstacle = kWall;
      w.a[k] = side == 0 ? s.box_min[k] : s.box_max[k];
      w.b[k] = side == 0 ? 1.0 : -1.0;
      walls_.push_back(static_cast<std::uint32_t>(parts_.size()));
      parts_.push_back(w);
    }
}

void ObstacleMap::add_obstacle(const Scenario& s, std::uint32_t index) {
  const Obstacle& ob = s.obstacles[index];
  Part p;
  p.obstacle = index;
  const auto& q = ob.points;
  switch (ob.shape) {
    case Obstacle::Shape::polygon: {
      // counter-clockwise (positive area), so that inside tests and normals agree
      const std::size_t nv = q.size() / 2;
      double area2 = 0.0;
      for (std::size_t v = 0; v < nv; ++v) {
        const std::size_t u = (v + 1) % nv;
        area2 += q[2 * v] * q[2 * u + 1] - q[2 * u] * q[2 * v + 1];
      }
      Polygon poly{static_cast<std::uint32_t>(vertices_.size() / 2), static_cast<std::uint32_t>(nv),
                   static_cast<std::uint32_t>(parts_.size())};
      for (std::size_t v = 0; v < nv; ++v) {
        const std::size_t src = area2 >= 0.0 ? v : nv - 1 - v;
        vertices_.push_back(q[2 * src]);
        vertices_.push_back(q[2 * src + 1]);
      }
      const std::uint32_t pi = static_cast<std::uint32_t>(polygons_.size());
      polygons_.push_back(poly);
      Part area = p;
      area.kind = Part::kArea;
      area.polygon = pi;
      area.a[0] = area.a[1] = std::numeric_limits<double>::infinity();
      area.b[0] = area.b[1] = -std::numeric_limits<double>::infinity();
      for (std::size_t v = 0; v < nv; ++v) {
        const double* a = &vertices_[2 * (poly.first + v)];
        const double* b = &vertices_[2 * (poly.first + (v + 1) % nv)];
        Part e = p;
        e.kind = Part::kSegment;
        e.polygon = pi;
        for (int k = 0; k < 2; ++k) {
          e.a[k] = a[k];
          e.b[k] = b[k];
          area.a[k] = std::min(area.a[k], a[k]);
          area.b[k] = std::max(area.b[k], a[k]);
        }
        parts_.push_back(e);
      }
      parts_.push_back(area);
      return;
    }
    case Obstacle::Shape::segment:
      p.kind = Part::kSegment;
      for (int k = 0; k < 2; ++k) {
        p.a[k] = q[k];
        p.b[k] = q[2 + k];
      }
      break;
    case Obstacle::Shape::circle:
    case Obstacle::Shape::sphere:
      p.kind = Part::kBall;
      for (int k = 0; k < dim_; ++k) p.a[k] = q[k];
      p.radius = ob.radius;
      break;
    case Obstacle::Shape::box:
      p.kind = Part::kBox;
      for (int k = 0; k < dim_; ++k) {
        p.a[k] = q[k];
        p.b[k] = q[dim_ + k];
      }
      break;
  }
  parts_.push_back(p);
}

bool ObstacleMap::inside_polygon(std::uint32_t polygon, const double* x) const {
  // crossing number of the ray from x along +axis 0
  const Polygon& poly = polygons_[polygon];
  bool in = false;
  for (std::uint32_t v = 0; v < poly.count; ++v) {
    const double* a = &vertices_[2 * (poly.first + v)];
    const double* b = &vertices_[2 * (poly.first + (v + 1) % poly.count)];
    if ((a[1] > x[1]) != (b[1] > x[1])) {
      const double at = a[0] + (x[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
      if (x[0] < at) in = !in;
    }
  }
  return in;
}

ObstacleContact ObstacleMap::contact(std::uint32_t part, const double* x) const {
  const Part& p = parts_[part];
  ObstacleContact c;
  c.part = part;
  double d2 = 0.0;
  switch (p.kind) {
    case Part::kSegment: {
      const double s = segment_parameter(p.a, p.b, x, dim_);
      for (int k = 0; k < dim_; ++k) {
        c.point[k] = p.a[k] + s * (p.b[k] - p.a[k]);
        d2 += (x[k] - c.point[k]) * (x[k] - c.point[k]);
      }
      c.distance = std::sqrt(d2);
      const bool in = p.polygon != kNone && inside_polygon(p.polygon, x);
      if (c.distance > 0.0) {
        for (int k = 0; k < dim_; ++k) c.normal[k] = (in ? -1.0 : 1.0) * (x[k] - c.point[k]) / c.distance;
      } else {  // on the segment: the left of a -> b (out of a counter-clockwise polygon: right)
        const double ex = p.b[0] - p.a[0], ey = p.b[1] - p.a[1], len = std::hypot(ex, ey);
        c.normal[0] = len > 0.0 ? ey / len : 1.0;
        c.normal[1] = len > 0.0 ? -ex / len : 0.0;
      }
      if (in) c.distance = -c.distance;
      return c;
    }
    case Part::kBall: {
      for (int k = 0; k < dim_; ++k) d2 += (x[k] - p.a[k]) * (x[k] - p.a[k]);
      const double L = std::sqrt(d2);
      for (int k = 0; k < dim_; ++k) c.normal[k] = L > 0.0 ? (x[k] - p.a[k]) / L : (k == 0 ? 1.0 : 0.0);
      for (int k = 0; k < dim_; ++k) c.point[k] = p.a[k] + p.radius * c.normal[k];
      c.distance = L - p.radius;
      return c;
    }
    case Part::kBox: {
      bool outside = false;
      for (int k = 0; k < dim_; ++k) {
        c.point[k] = std::clamp(x[k], p.a[k], p.b[k]);
        outside = outside || c.point[k] != x[k];
        d2 += (x[k] - c.point[k]) * (x[k] - c.point[k]);
      }
      if (outside) {
        c.distance = std::sqrt(d2);
        for (int k = 0; k < dim_; ++k) c.normal[k] = (x[k] - c.point[k]) / c.distance;
        return c;
      }
      // inside: the nearest face
      double depth = std::numeric_limits<double>::infinity();
      int axis = 0, side = 0;
      for (int k = 0; k < dim_; ++k)
        for (const int sd : {0, 1}) {
          const double dk = sd == 0 ? x[k] - p.a[k] : p.b[k] - x[k];
          if (dk < depth) {
            depth = dk;
            axis = k;
            side = sd;
          }
        }
      for (int k = 0; k < dim_; ++k) c.point[k] = x[k];
      c.point[axis] = side == 0 ? p.a[axis] : p.b[axis];
      c.normal[axis] = side == 0 ? -1.0 : 1.0;
      c.distance = -depth;
      return c;
    }
    case Part::kWall: {
      double d = 0.0;
      for (int k = 0; k < dim_; ++k) d += (x[k] - p.a[k]) * p.b[k];
      for (int k = 0; k < dim_; ++k) {
        c.point[k] = x[k] - d * p.b[k];
        c.normal[k] = p.b[k];
      }
      c.distance = d;
      return c;
    }
    case Part::kArea: break;
  }
  return c;
}

double ObstacleMap::unsigned_distance(std::uint32_t part, const double* x) const {
  const Part& p = parts_[part];
  if (p.kind == Part::kSegment) return point_segment_distance(x, p.a, p.b, dim_);
  return contact(part, x).distance;
}

ObstacleContact ObstacleMap::inside_contact(std::uint32_t polygon, const double* x) const {
  ObstacleContact best;
  double least = std::numeric_limits<double>::infinity();
  const Polygon& poly = polygons_[polygon];
  for (std::uint32_t q = poly.first_part; q < poly.first_part + poly.count; ++q) {
    const double d = point_segment_distance(x, parts_[q].a, parts_[q].b, dim_);
    if (d < least) {
      least = d;
      best = contact(q, x);
    }
  }
  return best;
}

ObstacleContact ObstacleMap::nearest(const double* x, double radius) const {
  ObstacleContact best;
  for_each_near(x, radius, [&](const ObstacleContact& c) {
    if (c.distance < best.distance) best = c;  // parts come in increasing order: ties to the lowest
  });
  return best;
}

double ObstacleMap::closest_on_motion(std::uint32_t part, const double* x, const double* y) const {
  const Part& p = parts_[part];
  double w[3] = {0, 0, 0};
  for (int k = 0; k < dim_; ++k) w[k] = y[k] - x[k];
  switch (p.kind) {
    // segments are 2D; unsigned: a step that starts outside a polygon enters it only through
    // an edge, where this is 0
    case Part::kSegment: return segment_segment_distance_2d(x, y, p.a, p.b);
    case Part::kBall: return point_segment_distance(p.a, x, y, dim_) - p.radius;
    case Part::kBox: {
      const double d2 = motion_box_distance2(x, w, p.a, p.b, dim_);
      return d2 > 0.0 ? std::sqrt(d2) : std::min({0.0, contact(part, x).distance, contact(part, y).distance});
    }
    case Part::kWall: return std::min(contact(part, x).distance, contact(part, y).distance);
    case Part::kArea: break;
  }
  return std::numeric_limits<double>::infinity();
}

std::size_t ObstacleMap::memory_bytes() const {
  return parts_.capacity() * sizeof(Part) + polygons_.capacity() * sizeof(Polygon) +
         (vertices_.capacity() + 0) * sizeof(double) +
         (walls_.capacity() + cell_start_.capacity() + cell_parts_.capacity()) * sizeof(std::uint32_t) +
         block_bits_.capacity() * sizeof(std::uint64_t);
}

}  // namespace ftnav
