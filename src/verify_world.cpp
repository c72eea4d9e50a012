#include "verify_world.hpp"

#include <algorithm>
#include <cmath>

namespace ftnav::verify_world {

namespace {

// the point of [a, b] nearest to x (2D), and its distance
double to_segment(const double* x, const double* a, const double* b, double* at) {
  const double ex = b[0] - a[0], ey = b[1] - a[1];
  const double len2 = ex * ex + ey * ey;
  const double s = len2 > 0.0 ? std::clamp(((x[0] - a[0]) * ex + (x[1] - a[1]) * ey) / len2, 0.0, 1.0) : 0.0;
  at[0] = a[0] + s * ex;
  at[1] = a[1] + s * ey;
  return std::hypot(x[0] - at[0], x[1] - at[1]);
}

// even-odd rule: a ray from x towards +x crosses the boundary an odd number of times
bool inside(const std::vector<double>& q, const double* x) {
  const std::size_t nv = q.size() / 2;
  bool in = false;
  for (std::size_t v = 0, u = nv - 1; v < nv; u = v++) {
    const double *a = &q[2 * v], *b = &q[2 * u];
    if ((a[1] > x[1]) != (b[1] > x[1]) && x[0] < a[0] + (x[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])) in = !in;
  }
  return in;
}

void offer(Nearest& best, double d, const double* p, int dim, std::uint32_t o) {
  if (!(d < best.distance)) return;
  best.distance = d;
  best.obstacle = o;
  for (int k = 0; k < dim; ++k) best.point[k] = p[k];
}

}  // namespace

Nearest nearest_obstacle(const Scenario& s, const double* x) {
  const int dim = s.dimension;
  Nearest best;
  for (std::uint32_t o = 0; o < s.obstacles.size(); ++o) {
    const Obstacle& ob = s.obstacles[o];
    const std::vector<double>& q = ob.points;
    double p[3] = {0, 0, 0};
    switch (ob.shape) {
      case Obstacle::Shape::polygon: {
        const std::size_t nv = q.size() / 2;
        double d = std::numeric_limits<double>::infinity(), at[2], pt[2] = {0, 0};
        for (std::size_t v = 0; v < nv; ++v) {
          const double e = to_segment(x, &q[2 * v], &q[2 * ((v + 1) % nv)], at);
          if (e < d) {
            d = e;
            pt[0] = at[0];
            pt[1] = at[1];
          }
        }
        offer(best, inside(q, x) ? -d : d, pt, 2, o);
        break;
      }
      case Obstacle::Shape::segment: {
        const double d = to_segment(x, &q[0], &q[2], p);
        offer(best, d, p, 2, o);
        break;
      }
      case Obstacle::Shape::circle:
      case Obstacle::Shape::sphere: {
        double L2 = 0.0;
        for (int k = 0; k < dim; ++k) L2 += (x[k] - q[k]) * (x[k] - q[k]);
        const double L = std::sqrt(L2);
        for (int k = 0; k < dim; ++k) p[k] = q[k] + (L > 0.0 ? ob.radius * (x[k] - q[k]) / L : (k == 0 ? ob.radius : 0.0));
        offer(best, L - ob.radius, p, dim, o);
        break;
      }
      case Obstacle::Shape::box: {
        // outside: the clamped point; inside: the nearest face
        double out2 = 0.0, depth = std::numeric_limits<double>::infinity();
        int face = 0;
        for (int k = 0; k < dim; ++k) {
          p[k] = std::clamp(x[k], q[k], q[dim + k]);
          out2 += (x[k] - p[k]) * (x[k] - p[k]);
          for (int side = 0; side < 2; ++side) {
            const double dk = side == 0 ? x[k] - q[k] : q[dim + k] - x[k];
            if (dk < depth) {
              depth = dk;
              face = 2 * k + side;
            }
          }
        }
        if (out2 > 0.0) {
          offer(best, std::sqrt(out2), p, dim, o);
        } else {
          p[face / 2] = face % 2 == 0 ? q[face / 2] : q[dim + face / 2];
          offer(best, -depth, p, dim, o);
        }
        break;
      }
    }
  }
  if (s.workspace == WorkspaceShape::box)
    for (int k = 0; k < dim; ++k)
      for (int side = 0; side < 2; ++side) {
        double p[3] = {x[0], x[1], dim == 3 ? x[2] : 0.0};
        p[k] = side == 0 ? s.box_min[k] : s.box_max[k];
        offer(best, side == 0 ? x[k] - s.box_min[k] : s.box_max[k] - x[k], p, dim, kWall);
      }
  return best;
}

}  // namespace ftnav::verify_world
