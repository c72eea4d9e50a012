// A run split across processes, the ranks of an MPI job (docs/scale-out.md): each process
// steps the agents of its region of the workspace and reads its neighbours' agents near the
// border as ghosts; the results are a single process's, bit for bit. The library does not link
// MPI: the processes talk through Comm, which the tool implements on MPI (src/mpi/) and a
// program may implement on its own transport. How it works: src/domain.hpp.
//
//   MyComm comm;                                  // rank(), size() and three collectives
//   Model model(scenario, "orca");
//   if (auto why = split::why_not_split(model); !why.empty()) ...
//   Summary s = split::run_split(model, comm, {}); // every rank; the whole run's at rank 0
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ftnav/model.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/summary.hpp"

namespace ftnav::split {

/// The collective operations of the processes of one run. Every process calls each of them in
/// the same order.
class Comm {
 public:
  virtual ~Comm() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// to[r] goes to rank r (to[rank()] to this one); returns from[r], what rank r sent here.
  virtual std::vector<std::string> exchange(const std::vector<std::string>& to) = 0;
  /// Every rank's bytes, in rank order, at every rank.
  virtual std::vector<std::string> allgather(const std::string& mine) = 0;
  /// Every rank's bytes, in rank order, at rank 0; nothing at the others.
  virtual std::vector<std::string> gather(const std::string& mine) = 0;
};

/// Why `model` cannot run split across processes, or empty if it can: a controller whose
/// velocities read other agents' velocities of the same step, a Runge-Kutta integrator
/// (its stages evaluate again), scheduled events.
std::string why_not_split(const Model& model);

struct SplitOptions {
  int threads = 1;                  ///< OpenMP threads per process
  std::int64_t record_every = 0;    ///< record every K-th state at rank 0 (0: none)
  Recorder* recorder = nullptr;     ///< rank 0's: the frames, in id order
  /// rank 0, every 256 steps: t [s], agents arrived, min pair distance now [m]
  std::function<void(double, std::size_t, double)> progress;
  const std::atomic<bool>* interrupt = nullptr;  ///< stops the run at the next state when set on any rank
  /// the regions are cut again, from the agents' positions, after a step at whose start the
  /// busiest process owned more than this many times its share of the agents (0: never)
  double rebalance = 1.25;
};

/// What a split run measured of itself (docs/scale-out.md): the busiest process's figures.
struct SplitStats {
  std::int64_t steps = 0;           ///< steps taken
  double halo = 0.0;                ///< the halo depth w at the end [m]
  std::size_t owned_max = 0;        ///< the most agents a process owned at a step
  std::size_t ghosts_max = 0;       ///< the most ghosts a process held at a step
  std::uint64_t bytes_sent = 0;     ///< bytes a process sent to the others in exchanges, in all
  std::int64_t deepened = 0;        ///< times the halo was deepened and a state evaluated again
  std::int64_t rebalanced = 0;      ///< times the regions were cut again (SplitOptions::rebalance)
};

/// Runs `model` to its end across the processes of comm; every process calls it with the same
/// model. Returns, at rank 0, the run's summary as one process gives it (but the wall time);
/// at the others a summary of their last agents only. Throws InputError if why_not_split().
/// `stats` (every process alike, or none) gets the busiest process's figures.
Summary run_split(const Model& model, Comm& comm, const SplitOptions& options, SplitStats* stats = nullptr);

}  // namespace ftnav::split
