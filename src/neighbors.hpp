// Nearest-neighbour and fixed-radius queries through a uniform grid.
//
// The grid indexes two point sets as one: a (na x dim) set numbered [0, na) and a
// (nb x dim) set numbered [na, na + nb): kinetic agents first, then static agents, as
// everywhere in ftnav. Each set has its own layer of cells, so that update() re-sorts the
// moving set alone, once per step, and the static one (a 3D fence has 12177 agents for
// R = 98) once per run. It copies the coordinates in cell order (the caller's arrays are not
// kept), so a built grid stays valid when the caller's arrays change. Queries are const and
// may run concurrently; build() and update() may not run concurrently with anything. A layer
// is a counting sort, O(n + cells) with about one cell per point (a sparse layer, for points
// crowded on a ring or in clusters, adds a sort of each row of cells), its per-point loops
// split over the calling thread's OpenMP threads; the layout is the same for any thread
// count. It allocates only when the point count (or the number of cells) grows.
//
// Ties are broken by the lowest index (docs/theory.md, Fact 5), so results never depend on the grid
// layout or the order of a search: the brute-force reference gives the same answer bit for bit.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace ftnav {

struct Nearest {
  std::size_t index = std::numeric_limits<std::size_t>::max();  ///< none if the set is empty
  double distance = std::numeric_limits<double>::infinity();    ///< [m]
};

namespace detail {
/// (d2, index) ordered lexicographically: the nearest, ties to the lowest index; with keys
/// (UniformGrid::set_keys), ties between points of the first set to the lowest key.
inline bool closer(double d2, std::size_t i, double best_d2, std::size_t best_i, const std::uint64_t* key = nullptr,
                   std::size_t keyed = 0) {
  if (d2 != best_d2) return d2 < best_d2;
  if (key && i < keyed && best_i < keyed) return key[i] < key[best_i];
  return i < best_i;
}
}  // namespace detail

class UniformGrid {
 public:
  /// Indexes a (then b). dim is 2 or 3. Each set gets its own layer of cells, with an edge
  /// chosen for about one point per cell of that set.
  void build(int dim, std::span<const double> a, std::span<const double> b);

  /// Re-indexes a only, keeping the layer of b from the last build(): the step's kinetic
  /// agents move, the static ones never do, so their layer is sorted once per run. The same
  /// answers as build(dim, a, b) with the old b.
  void update(std::span<const double> a);

  std::size_t size() const { return na_ + fixed_.index.size(); }

  /// Ties of distance between points of a go to the lowest key[i] instead of the lowest i
  /// (the agents' ids: State::id), so that a nearest agent does not depend on how the agents
  /// are numbered (src/renumber.hpp). key has one entry per point of a, and must outlive the
  /// queries; an empty span: ties by index. Set after build() or update().
  void set_keys(std::span<const std::uint64_t> key) { kinetic_.key = key.empty() ? nullptr : key.data(); }

  /// The points of a (indices [0, na)) in cell order: row by row of cells, so that points
  /// listed next to each other lie close in space. A loop over agents that queries the grid
  /// runs faster in this order than in index order (its cells and their coordinates stay in
  /// cache from one agent to the next: with the nearest stage in this order an lbf step on
  /// random-1000000 took 15 % less, docs/performance.md); when what each index computes does
  /// not depend on the order, the bits are the same.
  std::span<const std::uint32_t> order() const { return kinetic_.index; }

  /// Bytes of the arrays the grid holds (their capacities).
  std::size_t memory_bytes() const;

  /// The point nearest to point `self` other than itself; ties: lowest index.
  Nearest nearest(std::size_t self) const;

  /// The same answer, found faster when `hint` (any point index other than self, e.g. the
  /// nearest of the step before) is close: only the cells within the hint's distance are
  /// searched, which hold every point at least as close. An invalid hint (>= size() or self)
  /// falls back to nearest(self).
  Nearest nearest(std::size_t self, std::size_t hint) const;

  /// Calls f(index, squared distance) for every point with squared distance to p at most
  /// radius^2, in no particular order. p has dim coordinates.
  template <class F>
  void for_each_within(const double* p, double radius, F&& f) const;

  /// The same search, f(index, squared distance, slot) with the point's slot in its own set's
  /// cell order, so that a caller can keep per-point data in that order and read it where the
  /// grid reads (a in order(), b in its own order; coordinates(set) holds them).
  template <class F>
  void for_each_within_slot(const double* p, double radius, F&& f) const;

  /// The coordinates of set a (kinetic = true) or b in their slot order: slot s at [s * dim].
  std::span<const double> coordinates(bool kinetic) const { return kinetic ? kinetic_.coord : fixed_.coord; }

  /// Whether set a (kinetic = true) or b is indexed in a sparse layer (crowded points: a ring,
  /// clusters; see Layer). Only a may be: b stays dense (build()). The answers are the same
  /// either way.
  bool sparse(bool kinetic) const { return kinetic ? kinetic_.sparse : fixed_.sparse; }

 private:
  /// One point set in cells: a counting sort of its points by cell, the coordinates copied in
  /// cell order. Indices are the set's own, [0, n).
  ///
  /// Dense: every cell of the bounding box has its entry, the edge chosen for about one point
  /// per cell. Points crowded into a few of those cells (agents on a ring or in clusters: at
  /// least kCrowded per occupied cell) make a sparse layer instead (the kinetic set only): a
  /// finer edge, for about four points per occupied cell, and only the occupied cells stored,
  /// row by row (a row: the cells along axis 0 at one (c1, c2)). Both list the cells of a row
  /// consecutively, so a row of cells is one run of slots either way, and both enumerate the
  /// same cells in the same order for the same edge.
  struct Layer {
    static constexpr std::size_t kCrowded = 8;     ///< points per occupied cell that make a layer sparse
    static constexpr std::size_t kSparseMin = 256;  ///< fewer points stay dense
    static constexpr std::int64_t kMaxSparseRing = 32;  ///< rings searched before a full scan

    int dim = 2;
    double h = 1.0;                          ///< cell edge [m]
    double lo[3] = {0, 0, 0};                ///< lower corner [m]
    std::int64_t cells[3] = {1, 1, 1};       ///< cells per axis
    bool allow_sparse = true;                ///< may be sparse (the kinetic set's layer)
    const std::uint64_t* key = nullptr;      ///< (n) the points' order for ties, or none (set_keys)
    bool sparse = false;                     ///< only the occupied cells are stored
    std::vector<std::uint32_t> cell_start;   ///< dense: (cells + 1) first slot of each cell;
                                             ///< sparse: (rows + 1) first slot of each row
    std::vector<std::uint32_t> row_run;      ///< sparse: (rows + 1) first occupied cell of each row
    std::vector<std::uint32_t> run_c0;       ///< sparse: (occupied) axis-0 cell, ascending in a row
    std::vector<std::uint32_t> run_start;    ///< sparse: (occupied + 1) first slot of each
    std::vector<std::uint64_t> slot_key;     ///< sparse, build scratch: (n) c0 << 32 | index by slot
    std::vector<std::uint8_t> coarse;        ///< build scratch: cells of edge 2h that hold a point
    std::vector<std::uint32_t> index;        ///< (n) point index in each slot, by cell
    std::vector<double> coord;               ///< (n x dim) coordinates in slot order
    std::vector<std::uint32_t> slot_of;      ///< (n) slot of each point (during build: its cell or row)
    struct Box {
      double lo[3], hi[3];  ///< [m]
    };
    std::vector<Box> box_partials;           ///< scratch: bounding box of each block of points

    void build(int dim, std::span<const double> points);
    /// the sparse layout (see above) of the points, whose dense cells (edge h) were counted
    /// into cell_start: `occupied` of them hold a point
    void build_sparse(std::span<const double> points, const double* bl, const double* bh, std::size_t occupied);
    /// coord and slot_of from index (the points' slots)
    void copy_in_slot_order(std::span<const double> points);
    std::size_t memory_bytes() const;
    /// cell index along `axis` of coordinate c, clamped to the grid (NaN: 0)
    std::int64_t cell_of(double c, int axis) const {
      const double f = std::floor((c - lo[axis]) / h);
      if (!(f >= 0.0)) return 0;  // also NaN
      return std::min<std::int64_t>(static_cast<std::int64_t>(std::min(f, 9e18)), cells[axis] - 1);
    }
    std::size_t flat_cell(const std::int64_t* c) const {
      return static_cast<std::size_t>((c[2] * cells[1] + c[1]) * cells[0] + c[0]);
    }
    std::size_t row_of(const std::int64_t* c) const { return static_cast<std::size_t>(c[2] * cells[1] + c[1]); }
    /// the slots [s0, s1) of the cells a..b along axis 0 of row `row` (one run of slots)
    void row_slots(std::size_t row, std::int64_t a, std::int64_t b, std::uint32_t& s0, std::uint32_t& s1) const {
      if (!sparse) {
        const std::size_t first = row * static_cast<std::size_t>(cells[0]) + static_cast<std::size_t>(a);
        s0 = cell_start[first];
        s1 = cell_start[first + static_cast<std::size_t>(b - a) + 1];
        return;
      }
      const std::uint32_t* begin = run_c0.data() + row_run[row];
      const std::uint32_t* end = run_c0.data() + row_run[row + 1];
      const std::uint32_t* r = begin;
      if (end - begin > 16) {
        r = std::lower_bound(begin, end, static_cast<std::uint32_t>(a));
      } else {
        while (r < end && *r < a) ++r;
      }
      const std::uint32_t* q = r;
      while (q < end && *q <= b) ++q;
      s0 = run_start[static_cast<std::size_t>(r - run_c0.data())];
      s1 = run_start[static_cast<std::size_t>(q - run_c0.data())];
    }
    const double* point(std::size_t i) const { return &coord[static_cast<std::size_t>(slot_of[i]) * dim]; }
    /// squared distance from p to the point in `slot`, summed in axis order (as the
    /// brute-force reference sums it, so that ties compare equal in both)
    double dist2(const double* p, std::size_t slot) const {
      const double* q = &coord[slot * static_cast<std::size_t>(dim)];
      double s = 0.0;
      for (int k = 0; k < dim; ++k) {
        const double d = p[k] - q[k];
        s += d * d;
      }
      return s;
    }
    /// Offers every point in the slots [s0, s1) (the cells a..b of a row: row_slots) except
    /// local index `self` to the running nearest (best_d2, best_i), best_i a global index
    /// (local + offset): closer by (squared distance, index), so ties go to the lowest index.
    void scan_slots(std::uint32_t s0, std::uint32_t s1, const double* p, std::size_t self, std::size_t offset,
                    double& best_d2, std::size_t& best_i) const {
      for (std::uint32_t s = s0; s < s1; ++s) {
        const std::size_t i = index[s];
        const double d2 = dist2(p, s);
        if (i != self && detail::closer(d2, i + offset, best_d2, best_i, key, index.size())) {
          best_d2 = d2;
          best_i = i + offset;
        }
      }
    }
    /// Rings of cells around p until no unvisited point can beat the running nearest.
    void ring_search(const double* p, std::size_t self, std::size_t offset, double& best_d2, std::size_t& best_i) const;
    /// Every cell that meets the box p +- r.
    void box_search(const double* p, double r, std::size_t self, std::size_t offset, double& best_d2,
                    std::size_t& best_i) const;
    template <class F>
    void for_each_within(const double* p, double radius, std::size_t offset, F& f) const;
  };

  Layer kinetic_;         ///< the set a, indices [0, na)
  Layer fixed_;           ///< the set b, indices [na, na + nb)
  std::size_t na_ = 0;
  int dim_ = 2;
};

/// The obvious O(n^2) reference for the same question as UniformGrid::nearest.
Nearest nearest_brute_force(int dim, std::span<const double> a, std::span<const double> b,
                            std::size_t self);

// --- template implementation ---------------------------------------------------------------

template <class F>
void UniformGrid::Layer::for_each_within(const double* p, double radius, std::size_t offset, F& f) const {
  if (index.empty()) return;
  std::int64_t lo_c[3] = {0, 0, 0}, hi_c[3] = {0, 0, 0};
  for (int k = 0; k < dim; ++k) {
    lo_c[k] = cell_of(p[k] - radius, k);
    hi_c[k] = cell_of(p[k] + radius, k);
  }
  const double r2 = radius * radius;
  // a row of cells along axis 0 is one run of slots
  std::int64_t c[3] = {lo_c[0], 0, 0};
  for (c[2] = lo_c[2]; c[2] <= hi_c[2]; ++c[2])
    for (c[1] = lo_c[1]; c[1] <= hi_c[1]; ++c[1]) {
      std::uint32_t s0 = 0, s1 = 0;
      row_slots(row_of(c), lo_c[0], hi_c[0], s0, s1);
      for (std::uint32_t s = s0; s < s1; ++s) {
        const double d2 = dist2(p, s);
        if (d2 <= r2) f(static_cast<std::size_t>(index[s]) + offset, d2, static_cast<std::size_t>(s));
      }
    }
}

template <class F>
void UniformGrid::for_each_within_slot(const double* p, double radius, F&& f) const {
  kinetic_.for_each_within(p, radius, 0, f);
  fixed_.for_each_within(p, radius, na_, f);
}

template <class F>
void UniformGrid::for_each_within(const double* p, double radius, F&& f) const {
  for_each_within_slot(p, radius, [&](std::size_t j, double d2, std::size_t) { f(j, d2); });
}

}  // namespace ftnav
