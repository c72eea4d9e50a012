// ObstacleMap's static grid (include/ftnav/obstacles.hpp): each part is listed in every cell
// it comes within half a cell's diagonal of the cell's centre (so in every cell it meets), a
// polygon's area in every cell of its bounding box; a query lists the parts of the cells that
// meet its box.
#include <algorithm>
#include <cmath>

#include "ftnav/obstacles.hpp"

namespace ftnav {

void ObstacleMap::part_box(const Part& p, double* lo, double* hi) const {
  for (int k = 0; k < dim_; ++k) {
    lo[k] = p.kind == Part::kBall ? p.a[k] - p.radius : std::min(p.a[k], p.b[k]);
    hi[k] = p.kind == Part::kBall ? p.a[k] + p.radius : std::max(p.a[k], p.b[k]);
  }
}

void ObstacleMap::size_cells(double widest) {
  // the bounding box of every part
  double lo[3], hi[3];
  for (int k = 0; k < dim_; ++k) {
    lo[k] = std::numeric_limits<double>::infinity();
    hi[k] = -lo[k];
  }
  for (const Part& p : parts_) {
    double plo[3], phi[3];
    part_box(p, plo, phi);
    for (int k = 0; k < dim_; ++k) {
      lo[k] = std::min(lo[k], plo[k]);
      hi[k] = std::max(hi[k], phi[k]);
    }
  }
  // about one part per cell over the box, but no cell wider than `widest` (a query round an
  // agent, of a few d_c, then reads a few cells, most of them empty in a world of sparse
  // obstacles), at most 2^22 cells. The box's sides count as at least `widest`: a flat box
  // (one straight wall along an axis, 100 m by 0) once gave cells of 0.3 mm, the wall listed
  // in 300,000 of them, and a step of two agents beside it took 3.5 ms sorting them.
  double volume = 1.0;
  for (int k = 0; k < dim_; ++k) volume *= std::max(hi[k] - lo[k], widest);
  h_ = std::clamp(std::pow(volume / static_cast<double>(parts_.size()), 1.0 / dim_), 1e-6, widest);
  for (;;) {
    double cells = 1.0;
    for (int k = 0; k < dim_; ++k) cells *= std::floor((hi[k] - lo[k]) / h_) + 1.0;
    if (cells <= double(1 << 22)) break;
    h_ *= 2.0;
  }
  for (int k = 0; k < 3; ++k) {
    lo_[k] = k < dim_ ? lo[k] : 0.0;
    cells_[k] = k < dim_ ? static_cast<std::int64_t>(std::floor((hi[k] - lo[k]) / h_)) + 1 : 1;
  }
}

template <class F>
void ObstacleMap::for_each_cell_of(std::uint32_t part, F&& f) const {
  const Part& p = parts_[part];
  const double half_diagonal = 0.5 * h_ * std::sqrt(static_cast<double>(dim_)) * (1.0 + 1e-9);
  double plo[3], phi[3];
  part_box(p, plo, phi);
  std::int64_t c0[3] = {0, 0, 0}, c1[3] = {0, 0, 0};
  for (int k = 0; k < dim_; ++k) {
    c0[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((plo[k] - lo_[k]) / h_)), 0, cells_[k] - 1);
    c1[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((phi[k] - lo_[k]) / h_)), 0, cells_[k] - 1);
  }
  std::int64_t c[3];
  for (c[2] = c0[2]; c[2] <= c1[2]; ++c[2])
    for (c[1] = c0[1]; c[1] <= c1[1]; ++c[1])
      for (c[0] = c0[0]; c[0] <= c1[0]; ++c[0]) {
        // a box or an area fills its bounding box; another part only the cells it comes near
        if (p.kind != Part::kArea && p.kind != Part::kBox) {
          double centre[3] = {0, 0, 0};
          for (int k = 0; k < dim_; ++k) centre[k] = lo_[k] + (static_cast<double>(c[k]) + 0.5) * h_;
          if (unsigned_distance(part, centre) > half_diagonal) continue;
        }
        f(static_cast<std::size_t>((c[2] * cells_[1] + c[1]) * cells_[0] + c[0]));
      }
}

void ObstacleMap::bin_parts(double widest) {
  const std::size_t np = parts_.size();
  if (np == 0) return;
  size_cells(widest);
  const std::size_t total = static_cast<std::size_t>(cells_[0] * cells_[1] * cells_[2]);
  // two passes over each part's cells: count, then fill (a counting sort by cell)
  cell_start_.assign(total + 1, 0);
  for (std::uint32_t q = 0; q < np; ++q) for_each_cell_of(q, [&](std::size_t cell) { ++cell_start_[cell + 1]; });
  for (std::size_t c = 0; c < total; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_parts_.resize(cell_start_[total]);
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::uint32_t q = 0; q < np; ++q) for_each_cell_of(q, [&](std::size_t cell) { cell_parts_[fill[cell]++] = q; });
  mark_blocks();
}

void ObstacleMap::mark_blocks() {
  std::size_t nblocks = 1;
  for (int k = 0; k < 3; ++k) {
    blocks_[k] = ((cells_[k] - 1) >> kBlockShift) + 1;
    nblocks *= static_cast<std::size_t>(blocks_[k]);
  }
  block_bits_.assign((nblocks + 63) / 64, 0);
  std::int64_t c[3];
  for (c[2] = 0; c[2] < cells_[2]; ++c[2])
    for (c[1] = 0; c[1] < cells_[1]; ++c[1])
      for (c[0] = 0; c[0] < cells_[0]; ++c[0]) {
        const std::size_t cell = static_cast<std::size_t>((c[2] * cells_[1] + c[1]) * cells_[0] + c[0]);
        if (cell_start_[cell + 1] == cell_start_[cell]) continue;
        const std::size_t b = static_cast<std::size_t>(
            ((c[2] >> kBlockShift) * blocks_[1] + (c[1] >> kBlockShift)) * blocks_[0] + (c[0] >> kBlockShift));
        block_bits_[b / 64] |= std::uint64_t{1} << (b % 64);
      }
}

void ObstacleMap::candidates(const double* lo, const double* hi, std::vector<std::uint32_t>& out) const {
  out.clear();
  if (cells_[0] > 0) {
    std::int64_t c0[3] = {0, 0, 0}, c1[3] = {0, 0, 0};
    bool meets = true;
    for (int k = 0; k < dim_; ++k) {
      const double a = std::floor((lo[k] - lo_[k]) / h_), b = std::floor((hi[k] - lo_[k]) / h_);
      if (!(b >= 0.0) || !(a < static_cast<double>(cells_[k]))) meets = false;  // also NaN
      c0[k] = a > 0.0 ? static_cast<std::int64_t>(a) : 0;
      c1[k] = b < static_cast<double>(cells_[k] - 1) ? static_cast<std::int64_t>(b) : cells_[k] - 1;
    }
    // any listed cell in the blocks the range meets?
    if (meets) {
      bool any = false;
      std::int64_t b[3];
      for (b[2] = c0[2] >> kBlockShift; !any && b[2] <= c1[2] >> kBlockShift; ++b[2])
        for (b[1] = c0[1] >> kBlockShift; !any && b[1] <= c1[1] >> kBlockShift; ++b[1])
          for (b[0] = c0[0] >> kBlockShift; !any && b[0] <= c1[0] >> kBlockShift; ++b[0]) {
            const std::size_t q = static_cast<std::size_t>((b[2] * blocks_[1] + b[1]) * blocks_[0] + b[0]);
            any = (block_bits_[q / 64] >> (q % 64)) & 1;
          }
      meets = any;
    }
    std::int64_t c[3];
    if (meets)
      for (c[2] = c0[2]; c[2] <= c1[2]; ++c[2])
        for (c[1] = c0[1]; c[1] <= c1[1]; ++c[1]) {
          const std::size_t row = static_cast<std::size_t>((c[2] * cells_[1] + c[1]) * cells_[0]);
          const std::uint32_t s0 = cell_start_[row + static_cast<std::size_t>(c0[0])];
          const std::uint32_t s1 = cell_start_[row + static_cast<std::size_t>(c1[0]) + 1];
          out.insert(out.end(), cell_parts_.begin() + s0, cell_parts_.begin() + s1);
        }
    if (out.size() > 1) {
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
    }
  }
  out.insert(out.end(), walls_.begin(), walls_.end());  // the walls are the last parts
}

}  // namespace ftnav
