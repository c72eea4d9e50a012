// Obstacles and the workspace's shape (docs/scenario-format.md, "obstacles", "workspace").
//
// An obstacle is a fixed shape agents keep clear of: the clearance of agent i to an obstacle is
// the distance from its centre to the obstacle's nearest point, which must stay at least
// r_i + m (the margin m = d_c - 2 r; the obstacle is a static neighbour of radius 0). 2D
// shapes: polygon (closed, simple, either orientation; a solid), segment (a wall of no
// thickness), circle (a solid disk). 3D: box (axis-aligned, solid) and sphere (solid ball).
//
// ObstacleMap indexes the obstacles of a scenario once (a static grid of their parts: a
// polygon's edges and its area, each segment, circle, sphere and box; the walls of a box
// workspace apart, as half-spaces), so that a query near an agent reads only the parts in the
// cells it touches: thousands of edges cost an agent far from them one empty cell. Queries
// are const and may run concurrently.
#pragma once

#include <cstddef>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

namespace ftnav {

struct Scenario;

struct Obstacle {
  enum class Shape : std::uint8_t { polygon, segment, circle, box, sphere };
  Shape shape = Shape::polygon;
  /// polygon: (V x 2) vertices as given; segment: its 2 ends (2 x 2); circle and sphere: the
  /// centre (dimension); box: min then max corner (2 x dimension) [m]
  std::vector<double> points;
  double radius = 0.0;  ///< circle and sphere [m], > 0
  std::string label;    ///< for people only; may be empty
};

/// The workspace: a disk (ball) of radius R at the origin with its fence of static agents (the
/// paper's), an axis-aligned box whose walls are obstacles, or nothing (unbounded, no fence).
enum class WorkspaceShape : std::uint8_t { disk, box, none };

const char* shape_name(Obstacle::Shape shape);

/// Where an agent stands against one part of an obstacle.
struct ObstacleContact {
  double distance = std::numeric_limits<double>::infinity();  ///< signed: < 0 inside a solid [m]
  double point[3] = {0, 0, 0};   ///< the part's nearest point to the agent's centre [m]
  double normal[3] = {0, 0, 0};  ///< unit, from the obstacle into free space: d/dt distance = normal . v
  std::uint32_t part = 0;        ///< the part (ObstacleMap::part_obstacle names its obstacle)
};

class ObstacleMap {
 public:
  ObstacleMap() = default;
  /// Indexes s.obstacles and, for a box workspace, its walls. O(parts + cells they cover).
  explicit ObstacleMap(const Scenario& s);
  /// The map of a world without obstacles (every query answers nothing).
  static const ObstacleMap& none();

  bool empty() const { return parts_.empty(); }
  std::size_t parts() const { return parts_.size(); }
  /// The obstacle a part belongs to (index into Scenario::obstacles), or kWall for a wall of
  /// the workspace box.
  static constexpr std::uint32_t kWall = std::numeric_limits<std::uint32_t>::max();
  std::uint32_t part_obstacle(std::uint32_t part) const { return parts_[part].obstacle; }
  /// A polygon's edge: the index e of its first vertex in the polygon's counter-clockwise
  /// order (the vertices as given when their signed area is positive, else given vertex
  /// V - 1 - e), the edge running from vertex e to vertex (e + 1) mod V. A segment: 0. Other
  /// parts: 0.
  std::uint32_t part_edge(std::uint32_t part) const {
    const Part& p = parts_[part];
    return p.kind == Part::kSegment && p.polygon != kNone ? part - polygons_[p.polygon].first_part : 0;
  }
  /// The part is a segment (a polygon's edge or a segment obstacle): its ends.
  bool part_is_segment(std::uint32_t part) const { return parts_[part].kind == Part::kSegment; }

  /// Calls f(const ObstacleContact&) for every part whose nearest point to x is within
  /// `radius` of it (distance <= radius), each part once, in increasing part order, except that
  /// a polygon containing x reports only its nearest edge (a negative distance, the depth, and
  /// a normal out of it), at the place of the polygon's area part. f must not query this map
  /// again on the same thread: the candidates are held in one thread-local buffer.
  template <class F>
  void for_each_near(const double* x, double radius, F&& f) const;

  /// The part of least signed distance to x among those within `radius` (distance = infinity
  /// if none); ties to the lowest part.
  ObstacleContact nearest(const double* x, double radius) const;

  /// min over s in [0, 1] of the signed distance of x + s (y - x) to `part` [m] (an agent
  /// moving in a straight line over a step; exact for every kind of part).
  double closest_on_motion(std::uint32_t part, const double* x, const double* y) const;

  /// Calls f(part) for every part that may come within `radius` of a point of the segment
  /// [x, y] (a superset; each part once, increasing), for certifying a step.
  template <class F>
  void for_each_part_near_motion(const double* x, const double* y, double radius, F&& f) const;

  /// The signed distance of x to one part (a polygon's edge: negative inside its polygon).
  ObstacleContact contact(std::uint32_t part, const double* x) const;

  std::size_t memory_bytes() const;

 private:
  struct Part {
    enum Kind : std::uint8_t { kSegment, kBall, kBox, kWall, kArea };
    Kind kind = kSegment;
    std::uint32_t obstacle = 0;  ///< index into Scenario::obstacles, kWall for the workspace's
    std::uint32_t polygon = kNone;  ///< a polygon's edge or area: index into polygons_
    double a[3] = {0, 0, 0};     ///< segment: one end; ball: centre; box, area: min corner;
                                 ///< wall: a point of its plane [m]
    double b[3] = {0, 0, 0};     ///< segment: the other end; box, area: max corner; wall: its
                                 ///< unit normal into the workspace
    double radius = 0.0;         ///< ball [m]
  };
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  struct Polygon {
    std::uint32_t first = 0, count = 0;  ///< its vertices in vertices_ (2D)
    std::uint32_t first_part = 0;        ///< its edges: parts [first_part, first_part + count)
  };

  void add_obstacle(const Scenario& s, std::uint32_t index);
  void bin_parts(double widest);
  /// the cell edge (about one part per cell, at most `widest`) and the cells over every part
  void size_cells(double widest);
  /// calls f(cell) for every cell part is listed in
  template <class F>
  void for_each_cell_of(std::uint32_t part, F&& f) const;
  /// the bitmap of blocks that hold a listed cell
  void mark_blocks();
  void part_box(const Part& p, double* lo, double* hi) const;
  bool inside_polygon(std::uint32_t polygon, const double* x) const;
  /// the distance of x to a part, < 0 only inside a ball or box (a polygon's edge: unsigned)
  double unsigned_distance(std::uint32_t part, const double* x) const;
  /// the edge of `polygon` nearest to x, as a contact from inside (distance <= 0)
  ObstacleContact inside_contact(std::uint32_t polygon, const double* x) const;
  /// the parts listed in the cells that meet the box [lo, hi], sorted, each once, into out
  void candidates(const double* lo, const double* hi, std::vector<std::uint32_t>& out) const;

  int dim_ = 2;
  std::vector<Part> parts_;
  std::vector<Polygon> polygons_;
  std::vector<double> vertices_;          ///< (V x 2) every polygon's vertices, counter-clockwise
  std::vector<std::uint32_t> walls_;      ///< parts that are walls (never binned: always checked)
  // the grid of the binned parts: cell c lists cell_parts_[cell_start_[c], cell_start_[c + 1])
  double lo_[3] = {0, 0, 0};              ///< lower corner [m]
  double h_ = 1.0;                        ///< cell edge [m]
  std::int64_t cells_[3] = {0, 1, 1};     ///< cells per axis (0: no binned part)
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> cell_parts_;
  // blocks of kBlock^dim cells, one bit each: set if a cell of the block lists a part. A query
  // in a world of sparse obstacles mostly meets empty blocks, and this small bitmap (in cache)
  // answers it without reading the cells
  static constexpr int kBlockShift = 3;  ///< a block is 2^3 = 8 cells along each axis
  std::int64_t blocks_[3] = {0, 1, 1};
  std::vector<std::uint64_t> block_bits_;
};

// --- template implementation ---------------------------------------------------------------

template <class F>
void ObstacleMap::for_each_near(const double* x, double radius, F&& f) const {
  if (parts_.empty() || !(radius >= 0.0)) return;
  thread_local std::vector<std::uint32_t> found;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int k = 0; k < dim_; ++k) {
    lo[k] = x[k] - radius;
    hi[k] = x[k] + radius;
  }
  candidates(lo, hi, found);
  // a polygon that contains x reports its nearest edge (from inside) and no other; a
  // polygon's area comes after its edges
  std::uint32_t inside[8];
  int n_inside = 0;
  for (const std::uint32_t p : found)
    if (parts_[p].kind == Part::kArea && n_inside < 8 && inside_polygon(parts_[p].polygon, x))
      inside[n_inside++] = parts_[p].polygon;
  for (const std::uint32_t p : found) {
    const Part& part = parts_[p];
    if (part.kind == Part::kArea) {
      for (int q = 0; q < n_inside; ++q)
        if (inside[q] == part.polygon) f(inside_contact(part.polygon, x));
      continue;
    }
    if (part.polygon != kNone && n_inside > 0 && std::find(inside, inside + n_inside, part.polygon) != inside + n_inside)
      continue;
    if (unsigned_distance(p, x) > radius) continue;
    f(contact(p, x));
  }
}

template <class F>
void ObstacleMap::for_each_part_near_motion(const double* x, const double* y, double radius, F&& f) const {
  if (parts_.empty()) return;
  thread_local std::vector<std::uint32_t> found;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (int k = 0; k < dim_; ++k) {
    lo[k] = (x[k] < y[k] ? x[k] : y[k]) - radius;
    hi[k] = (x[k] < y[k] ? y[k] : x[k]) + radius;
  }
  candidates(lo, hi, found);
  for (const std::uint32_t p : found)
    if (parts_[p].kind != Part::kArea) f(p);
}

}  // namespace ftnav
