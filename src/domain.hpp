// Private to the library: one run split across processes, the ranks of an MPI job
// (docs/scale-out.md). The library does not link MPI: the processes talk through Comm, which
// the tool implements on MPI (src/mpi/).
//
// The workspace is cut into K boxes of equal agent counts (recursive coordinate bisection of
// the starts). A process owns the agents in its box and steps them; it also holds ghosts:
// copies of the agents within the halo depth w of its box, owned by other processes, which its
// own agents read as neighbours. The stages of a step run on each process's agents and ghosts
// with the library's own code (src/step_stages.hpp), and between them the processes exchange:
//   - after the control stage, each ghost takes the velocity its owner computed;
//   - in the certification of a step, whether any process found a pair too close (all halve);
//   - after the commit, agents that left their box move to the owner of the box they are in,
//     with all they carry (model rows, state rows, controller memory), and ghosts are sent anew;
//   - the stop checks' counts, and the metrics of each state reduced at the end.
// Ghosts are exact copies, so every agent sees what it would see in one process. w covers the
// controller's interaction range, the largest safety distance and twice the longest step; a
// process whose agent's nearest could lie beyond its ghosts, or whose next step is longer than
// w allows, deepens w for every process and evaluates the state again. Results (summary,
// trajectory) are the single process's bit for bit: ties, orders and per-agent memory follow
// the agents' ids, not their slots (src/renumber.hpp), and reductions are min, max and integer
// sums.
#pragma once

#include <span>
#include <vector>

#include "ftnav/split.hpp"

namespace ftnav::split {

/// An axis-aligned box [lo, hi) of space; the outer ones reach to infinity.
struct Box {
  double lo[3], hi[3];
  bool contains(const double* x, int dim) const;
  /// Euclidean distance from x to the box, 0 inside [m].
  double distance(const double* x, int dim) const;
  /// Distance from x (inside) to the nearest face [m]; infinity for a box with none.
  double depth(const double* x, int dim) const;
};

/// `parts` boxes that tile space, each holding about N / parts of the points x (N x dim):
/// recursive coordinate bisection, each cut across the longest side of the points' bounding
/// box at the count that splits the parts (ties by index). parts >= 1.
std::vector<Box> bisect(int dim, std::span<const double> x, int parts);

/// The box holding x (the first if x is on no box: a non-finite position).
int owner_of(std::span<const Box> boxes, const double* x, int dim);

}  // namespace ftnav::split
