#include "neighbors.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "parallel.hpp"

namespace ftnav {

namespace {

// Squared distance between two points, summed in axis order: the grid and the brute-force
// reference must compute it the same way so that ties compare equal in both.
inline double squared_distance(const double* p, const double* q, int dim) {
  double s = 0.0;
  for (int k = 0; k < dim; ++k) {
    const double d = p[k] - q[k];
    s += d * d;
  }
  return s;
}

// A counting sort of n points into buckets (cells, or rows of cells), O(n + buckets):
// count_buckets leaves in start[b + 1] the number of points of bucket b; place_by_bucket then
// makes start[b] the first slot of bucket b and index[slot] the point in it, each bucket
// listing its points by increasing index (a serial pass: the same for any thread count).
void count_buckets(std::span<const std::uint32_t> bucket, std::size_t buckets, std::vector<std::uint32_t>& start) {
  start.assign(buckets + 1, 0);
  for (const std::uint32_t b : bucket) ++start[b + 1];
}

void place_by_bucket(std::span<const std::uint32_t> bucket, std::vector<std::uint32_t>& start,
                     std::vector<std::uint32_t>& index) {
  const std::size_t buckets = start.size() - 1, n = bucket.size();
  for (std::size_t b = 0; b < buckets; ++b) start[b + 1] += start[b];
  index.resize(n);
  // start[b] serves as the next free slot of bucket b while filling
  for (std::size_t i = 0; i < n; ++i) index[start[bucket[i]]++] = static_cast<std::uint32_t>(i);
  // start[b] now holds the end of bucket b, i.e. the start of bucket b + 1: shift back
  for (std::size_t b = buckets; b > 0; --b) start[b] = start[b - 1];
  start[0] = 0;
}

}  // namespace

void UniformGrid::Layer::copy_in_slot_order(std::span<const double> points) {
  coord.resize(index.size() * dim);
  parallel_for(index.size(), [&](std::size_t s) {
    const std::size_t i = index[s];
    slot_of[i] = static_cast<std::uint32_t>(s);
    for (int k = 0; k < dim; ++k) coord[s * dim + k] = points[i * dim + k];
  });
}

void UniformGrid::Layer::build(int dim_in, std::span<const double> points) {
  dim = dim_in;
  const std::size_t n = points.size() / dim;
  if (n >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("UniformGrid: too many points");
  auto point_in = [&](std::size_t i) { return &points[i * dim]; };

  // bounding box (min and max are exact: the same in any order)
  Box init;
  for (int k = 0; k < 3; ++k) {
    init.lo[k] = std::numeric_limits<double>::infinity();
    init.hi[k] = -std::numeric_limits<double>::infinity();
  }
  const Box box = reduce_blocks(
      n, init,
      [&](std::size_t begin, std::size_t end, Box& part) {
        for (std::size_t i = begin; i < end; ++i)
          for (int k = 0; k < dim; ++k) {
            part.lo[k] = std::min(part.lo[k], point_in(i)[k]);
            part.hi[k] = std::max(part.hi[k], point_in(i)[k]);
          }
      },
      [&](Box& acc, const Box& part) {
        for (int k = 0; k < dim; ++k) {
          acc.lo[k] = std::min(acc.lo[k], part.lo[k]);
          acc.hi[k] = std::max(acc.hi[k], part.hi[k]);
        }
      },
      box_partials);
  double bl[3] = {0, 0, 0}, bh[3] = {0, 0, 0};
  for (int k = 0; k < dim; ++k) {
    bl[k] = box.lo[k];
    bh[k] = box.hi[k];
  }
  // cell edge: about one point per cell over the bounding box, never degenerate
  double volume = 1.0, longest = 0.0;
  for (int k = 0; k < dim; ++k) {
    const double ext = n ? bh[k] - bl[k] : 0.0;
    longest = std::max(longest, ext);
    volume *= std::max(ext, 1e-12);
  }
  h = n ? std::pow(volume / static_cast<double>(n), 1.0 / dim) : 1.0;
  if (!(h > 0.0) || !std::isfinite(h)) h = 1.0;
  h = std::max(h, longest * 1e-6);  // at most 10^6 cells along an axis
  if (!(h > 0.0)) h = 1.0;
  std::size_t total = 1;
  for (int k = 0; k < 3; ++k) {
    lo[k] = k < dim && n ? bl[k] : 0.0;
    cells[k] = k < dim && n ? static_cast<std::int64_t>((bh[k] - bl[k]) / h) + 1 : 1;
    total *= static_cast<std::size_t>(cells[k]);
  }
  // a pathological spread (points in a thin line) could ask for many empty cells: cap them
  while (total > 4 * n + 64) {
    h *= 2.0;
    total = 1;
    for (int k = 0; k < dim; ++k) {
      cells[k] = static_cast<std::int64_t>((bh[k] - bl[k]) / h) + 1;
      total *= static_cast<std::size_t>(cells[k]);
    }
  }

  // counting sort of the points by cell: the cell of each point (in parallel; slot_of holds
  // it until the slots are known), then count_buckets / place_by_bucket
  std::vector<std::uint32_t>& point_cell = slot_of;
  point_cell.resize(n);
  parallel_for(n, [&](std::size_t i) {
    std::int64_t c[3] = {0, 0, 0};
    for (int k = 0; k < dim; ++k) c[k] = cell_of(point_in(i)[k], k);
    point_cell[i] = static_cast<std::uint32_t>(flat_cell(c));
  });
  count_buckets(point_cell, total, cell_start);
  sparse = false;
  if (allow_sparse && n >= kSparseMin) {
    std::size_t occupied = 0;
    for (std::size_t c = 0; c < total; ++c) occupied += cell_start[c + 1] != 0;
    if (occupied * kCrowded <= n) return build_sparse(points, bl, bh, occupied);
  }
  place_by_bucket(point_cell, cell_start, index);
  copy_in_slot_order(points);
}

// Over 80 lines: the sparse layer's build is one counting sort of rows, then of cells within
// each row, then the run tables; split, its steps would pass half a dozen arrays around.
void UniformGrid::Layer::build_sparse(std::span<const double> points, const double* bl, const double* bh,
                                      std::size_t occupied) {
  const std::size_t n = points.size() / dim;
  auto point_in = [&](std::size_t i) { return &points[i * dim]; };
  sparse = true;
  // the set's dimension as the cells see it (1: a ring, 2: a blob or a sphere's shell): from
  // how many cells it occupies at edge h and at 2h (x 2^d_eff cells at half the edge)
  std::int64_t coarse_cells[3] = {1, 1, 1};
  std::size_t coarse_total = 1;
  for (int k = 0; k < dim; ++k) {
    coarse_cells[k] = cells[k] / 2 + 1;
    coarse_total *= static_cast<std::size_t>(coarse_cells[k]);
  }
  coarse.assign(coarse_total, 0);
  std::size_t coarse_occupied = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t flat = 0;
    for (int k = dim - 1; k >= 0; --k)
      flat = flat * static_cast<std::size_t>(coarse_cells[k]) + static_cast<std::size_t>(cell_of(point_in(i)[k], k) / 2);
    coarse_occupied += coarse[flat] == 0;
    coarse[flat] = 1;
  }
  const double d_eff = std::clamp(std::log2(static_cast<double>(occupied) / static_cast<double>(coarse_occupied)),
                                  1.0, static_cast<double>(dim));
  // about four points per occupied cell (occupancy n / occupied scales as h^d_eff): finer
  // cells cost a row lookup each, coarser ones points scanned for nothing; orca on circle-100000
  // ran equally fast at four and eight, 20 % slower at two
  h *= std::pow(4.0 * static_cast<double>(occupied) / static_cast<double>(n), 1.0 / d_eff);
  // rows (c1, c2) at most 4 n + 64 and 2^31 cells along axis 0 (run_c0 is 32 bits)
  auto size_cells = [&] {
    std::size_t rows = 1;
    for (int k = 0; k < 3; ++k) {
      cells[k] = k < dim ? static_cast<std::int64_t>((bh[k] - bl[k]) / h) + 1 : 1;
      if (k > 0) rows *= static_cast<std::size_t>(cells[k]);
    }
    return rows;
  };
  std::size_t rows = size_cells();
  while (rows > 4 * n + 64 || rows >= (std::size_t{1} << 32) || cells[0] > (std::int64_t{1} << 31)) {
    h *= 2.0;
    rows = size_cells();
  }

  // counting sort by row (slot_of holds each point's row until the slots are known), then
  // each row's slots sorted by (c0, index)
  std::vector<std::uint32_t>& point_row = slot_of;
  parallel_for(n, [&](std::size_t i) {
    std::int64_t c[3] = {0, 0, 0};
    for (int k = 0; k < dim; ++k) c[k] = cell_of(point_in(i)[k], k);
    point_row[i] = static_cast<std::uint32_t>(row_of(c));
  });
  count_buckets(point_row, rows, cell_start);
  place_by_bucket(point_row, cell_start, index);
  slot_key.resize(n);
  parallel_for(n, [&](std::size_t s) {
    const auto c0 = static_cast<std::uint64_t>(cell_of(point_in(index[s])[0], 0));
    slot_key[s] = (c0 << 32) | static_cast<std::uint64_t>(index[s]);
  });
  // occupied cells of each row, counted into row_run[r + 1]
  row_run.assign(rows + 1, 0);
  parallel_for(rows, [&](std::size_t r) {
    std::uint64_t* first = slot_key.data() + cell_start[r];
    std::uint64_t* last = slot_key.data() + cell_start[r + 1];
    std::sort(first, last);  // keys are distinct: the order is unique
    std::uint32_t count = 0;
    for (std::uint64_t* k = first; k < last; ++k) {
      count += k == first || (*k >> 32) != (k[-1] >> 32);
      index[static_cast<std::size_t>(k - slot_key.data())] = static_cast<std::uint32_t>(*k & 0xffffffffu);
    }
    row_run[r + 1] = count;
  });
  for (std::size_t r = 0; r < rows; ++r) row_run[r + 1] += row_run[r];
  run_c0.resize(row_run[rows]);
  run_start.resize(row_run[rows] + 1);
  run_start[row_run[rows]] = static_cast<std::uint32_t>(n);
  parallel_for(rows, [&](std::size_t r) {
    std::uint32_t run = row_run[r];
    for (std::uint32_t s = cell_start[r]; s < cell_start[r + 1]; ++s) {
      const std::uint32_t c0 = static_cast<std::uint32_t>(slot_key[s] >> 32);
      if (s == cell_start[r] || c0 != static_cast<std::uint32_t>(slot_key[s - 1] >> 32)) {
        run_c0[run] = c0;
        run_start[run] = s;
        ++run;
      }
    }
  });
  copy_in_slot_order(points);
}

std::size_t UniformGrid::Layer::memory_bytes() const {
  auto b = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  return b(cell_start) + b(row_run) + b(run_c0) + b(run_start) + b(slot_key) + b(coarse) + b(index) +
         b(coord) + b(slot_of) + b(box_partials);
}

void UniformGrid::Layer::ring_search(const double* p, std::size_t self, std::size_t offset, double& best_d2,
                                     std::size_t& best_i) const {
  if (index.empty()) return;
  std::int64_t home[3] = {0, 0, 0};
  for (int k = 0; k < dim; ++k) home[k] = cell_of(p[k], k);
  std::int64_t max_ring = 0;
  for (int k = 0; k < dim; ++k) max_ring = std::max({max_ring, home[k], cells[k] - 1 - home[k]});
  for (std::int64_t ring = 0; ring <= max_ring; ++ring) {
    // every point not yet visited lies at least `ring - 1` cells away (p may lie anywhere in
    // its home cell); a small margin covers the rounding of the cell assignment, so an exact
    // tie beyond it is never missed
    const double bound = (static_cast<double>(ring) - 1.0 - 1e-6) * h;
    if (bound > 0.0 && best_d2 < bound * bound) break;
    // a sparse layer has fine cells: a point far from the rest would ask for many rings of
    // (empty) rows; past a few the whole layer is scanned (points seen twice change nothing)
    if (sparse && ring > kMaxSparseRing) {
      scan_slots(0, static_cast<std::uint32_t>(index.size()), p, self, offset, best_d2, best_i);
      break;
    }
    // visit the cells at Chebyshev distance exactly `ring` from home
    std::int64_t c[3] = {0, 0, 0}, lo_c[3] = {0, 0, 0}, hi_c[3] = {0, 0, 0};
    for (int k = 0; k < dim; ++k) {
      lo_c[k] = std::max<std::int64_t>(home[k] - ring, 0);
      hi_c[k] = std::min<std::int64_t>(home[k] + ring, cells[k] - 1);
    }
    for (c[2] = lo_c[2]; c[2] <= hi_c[2]; ++c[2])
      for (c[1] = lo_c[1]; c[1] <= hi_c[1]; ++c[1]) {
        const bool edge_yz = (dim == 3 && std::abs(c[2] - home[2]) == ring) || std::abs(c[1] - home[1]) == ring;
        const std::size_t row = row_of(c);
        auto scan = [&](std::int64_t a, std::int64_t b) {
          std::uint32_t s0 = 0, s1 = 0;
          row_slots(row, a, b, s0, s1);
          scan_slots(s0, s1, p, self, offset, best_d2, best_i);
        };
        if (edge_yz) {  // the whole row is on the shell: one run of slots
          scan(lo_c[0], hi_c[0]);
          continue;
        }
        // inside the shell only the cells with |c0 - home0| == ring are on it
        if (home[0] - ring >= 0) scan(home[0] - ring, home[0] - ring);
        if (ring > 0 && home[0] + ring < cells[0]) scan(home[0] + ring, home[0] + ring);
      }
  }
}

void UniformGrid::Layer::box_search(const double* p, double r, std::size_t self, std::size_t offset,
                                    double& best_d2, std::size_t& best_i) const {
  if (index.empty()) return;
  std::int64_t lo_c[3] = {0, 0, 0}, hi_c[3] = {0, 0, 0};
  for (int k = 0; k < dim; ++k) {
    lo_c[k] = cell_of(p[k] - r, k);
    hi_c[k] = cell_of(p[k] + r, k);
  }
  // a row of cells along axis 0 is one run of slots
  std::int64_t c[3] = {lo_c[0], 0, 0};
  for (c[2] = lo_c[2]; c[2] <= hi_c[2]; ++c[2])
    for (c[1] = lo_c[1]; c[1] <= hi_c[1]; ++c[1]) {
      std::uint32_t s0 = 0, s1 = 0;
      row_slots(row_of(c), lo_c[0], hi_c[0], s0, s1);
      scan_slots(s0, s1, p, self, offset, best_d2, best_i);
    }
}

void UniformGrid::build(int dim, std::span<const double> a, std::span<const double> b) {
  if (dim != 2 && dim != 3) throw std::invalid_argument("UniformGrid: dimension must be 2 or 3");
  dim_ = dim;
  // the static set stays dense: every kinetic agent queries it, most of them far from it (a
  // fence round a crowd), and a sparse layer's fine cells would make those queries walk many
  // empty rows (lbf on 3D random-10000 ran 2.6x slower with a sparse fence)
  fixed_.allow_sparse = false;
  fixed_.build(dim, b);
  update(a);
}

void UniformGrid::update(std::span<const double> a) {
  kinetic_.build(dim_, a);
  na_ = a.size() / dim_;
  if (na_ + fixed_.index.size() >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("UniformGrid: too many points");
}

std::size_t UniformGrid::memory_bytes() const { return kinetic_.memory_bytes() + fixed_.memory_bytes(); }

Nearest UniformGrid::nearest(std::size_t self) const {
  if (size() < 2 || self >= size()) return {};
  const bool moving = self < na_;
  const double* p = moving ? kinetic_.point(self) : fixed_.point(self - na_);
  constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  double best_d2 = std::numeric_limits<double>::infinity();
  std::size_t best_i = Nearest{}.index;
  // the nearest of the first layer bounds the search of the second
  kinetic_.ring_search(p, moving ? self : none, 0, best_d2, best_i);
  fixed_.ring_search(p, moving ? none : self - na_, na_, best_d2, best_i);
  return {best_i, std::sqrt(best_d2)};
}

Nearest UniformGrid::nearest(std::size_t self, std::size_t hint) const {
  if (hint >= size() || hint == self || self >= size()) return nearest(self);
  const bool moving = self < na_;
  const double* p = moving ? kinetic_.point(self) : fixed_.point(self - na_);
  const double* q = hint < na_ ? kinetic_.point(hint) : fixed_.point(hint - na_);
  const double hint_d2 = squared_distance(p, q, dim_);
  if (!std::isfinite(hint_d2)) return nearest(self);
  // every point with squared distance <= hint_d2 lies in the box p +- r; the margin covers
  // the rounding of the distance and of the box corners
  double scale = 0.0;
  for (int k = 0; k < dim_; ++k) scale = std::max(scale, std::abs(p[k]));
  const double r = std::sqrt(hint_d2) * (1.0 + 1e-9) + 1e-12 * scale;
  // a far hint (the first step's, say) would box in many cells: the ring search is cheaper
  if ((!kinetic_.index.empty() && r > 2.0 * kinetic_.h) || (!fixed_.index.empty() && r > 2.0 * fixed_.h))
    return nearest(self);
  constexpr std::size_t none = std::numeric_limits<std::size_t>::max();
  double best_d2 = std::numeric_limits<double>::infinity();
  std::size_t best_i = Nearest{}.index;
  kinetic_.box_search(p, r, moving ? self : none, 0, best_d2, best_i);
  fixed_.box_search(p, r, moving ? none : self - na_, na_, best_d2, best_i);
  return {best_i, std::sqrt(best_d2)};
}

Nearest nearest_brute_force(int dim, std::span<const double> a, std::span<const double> b,
                            std::size_t self) {
  const std::size_t na = a.size() / dim, n = na + b.size() / dim;
  auto point = [&](std::size_t i) { return i < na ? &a[i * dim] : &b[(i - na) * dim]; };
  double best_d2 = std::numeric_limits<double>::infinity();
  std::size_t best_i = Nearest{}.index;
  for (std::size_t i = 0; i < n; ++i) {
    if (i == self) continue;
    const double d2 = squared_distance(point(self), point(i), dim);
    if (detail::closer(d2, i, best_d2, best_i)) {
      best_d2 = d2;
      best_i = i;
    }
  }
  return {best_i, std::sqrt(best_d2)};
}

}  // namespace ftnav
