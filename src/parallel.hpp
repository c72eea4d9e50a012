// Deterministic data parallelism over agents (OpenMP), shared by the stages and controllers.
//
// Rules that make results bit-identical for any thread count (tests/threads_test.cpp):
//   - a parallel loop writes only the entries of its own index (read everything, then write
//     everything: STYLE.md 3); what an index computes never depends on which thread runs it;
//   - integer counters are summed (exact in any order);
//   - floating-point reductions are done over fixed blocks of kReduceBlock indices (the same
//     blocks for every thread count), and the block partials are combined serially in block
//     order, so the result does not even depend on the associativity of the combination.
// The number of threads is the calling thread's OpenMP setting (omp_set_num_threads, which is
// per thread: a suite's worker threads each keep their own); ScopedThreads sets it for a scope.
#pragma once

#include <algorithm>
#include <cstddef>
#include <exception>
#include <cstdint>
#include <span>
#include <vector>

#include "ftnav/counters.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace ftnav {

/// Threads a parallel region started from this thread uses, >= 1.
inline int max_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

/// The index of the calling thread within its parallel region, in [0, max_threads()).
inline int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// All cores of the machine (OpenMP's number of processors), >= 1.
inline int hardware_threads() {
#ifdef _OPENMP
  return std::max(1, omp_get_num_procs());
#else
  return 1;
#endif
}

/// Sets the calling thread's OpenMP thread count for its lifetime; restores the old one.
/// threads <= 0 leaves the setting unchanged.
class ScopedThreads {
 public:
  explicit ScopedThreads(int threads) : old_(max_threads()) {
#ifdef _OPENMP
    if (threads > 0) omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~ScopedThreads() {
#ifdef _OPENMP
    omp_set_num_threads(old_);
#endif
  }
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;

 private:
  int old_;
};

/// Below this many indices a loop runs on the calling thread alone: a parallel region costs
/// microseconds (and far more on an oversubscribed machine, where idle threads spin), more
/// than a few hundred agents' work. Results are the same either way.
constexpr std::size_t kParallelMin = 256;

/// f(i) for every i in [0, n), statically split over the threads. f must only write data of
/// index i (or thread-private scratch indexed by thread_index()).
/// An exception thrown by f (std::bad_alloc, say) is rethrown on the calling thread once every
/// thread has left the region (one leaving an OpenMP region by an exception terminates the
/// program); the other threads finish their part first.
template <class F>
void parallel_for(std::size_t n, F&& f) {
  std::exception_ptr error;
#pragma omp parallel if (n >= kParallelMin)
  {
    try {
      // nowait: a thread that throws skips the loop's end, so the only barrier is the region's
#pragma omp for schedule(static) nowait
      for (std::size_t i = 0; i < n; ++i) f(i);
    } catch (...) {
#pragma omp critical(ftnav_parallel_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

/// f(order[s]) for every s: parallel_for along a permutation of [0, n), such as the grid's
/// cell order (UniformGrid::order(), agents close in space one after another, so that their
/// grid queries hit the cache). The same rule: f writes only data of its own index.
template <class F>
void parallel_for_in(std::span<const std::uint32_t> order, F&& f) {
  parallel_for(order.size(), [&](std::size_t s) { f(static_cast<std::size_t>(order[s])); });
}

/// Indices per block of a deterministic reduction: fixed, never derived from the thread count.
constexpr std::size_t kReduceBlock = 4096;

/// Reduces over [0, n) in fixed blocks: body(begin, end, T& partial) accumulates a block into
/// a partial that starts at `init`; the partials are then folded into the result in block order
/// with join(T& acc, const T& partial). `partials` is reused storage (no allocation once big
/// enough). The result is the same for any number of threads.
template <class T, class Body, class Join>
T reduce_blocks(std::size_t n, const T& init, Body&& body, Join&& join, std::vector<T>& partials) {
  const std::size_t blocks = (n + kReduceBlock - 1) / kReduceBlock;
  if (partials.size() < blocks) partials.resize(blocks);
  std::exception_ptr error;  // as parallel_for: rethrown after the region
#pragma omp parallel if (blocks >= 2)
  {
    try {
#pragma omp for schedule(static) nowait
      for (std::size_t b = 0; b < blocks; ++b) {
        // accumulated in a local (a register, not a cache line a neighbouring block may share)
        T part = init;
        body(b * kReduceBlock, std::min(n, (b + 1) * kReduceBlock), part);
        partials[b] = part;
      }
    } catch (...) {
#pragma omp critical(ftnav_parallel_error)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
  T acc = init;
  for (std::size_t b = 0; b < blocks; ++b) join(acc, partials[b]);
  return acc;
}

/// One slot of per-thread scratch for each thread of the coming parallel region; slot(i) is
/// the calling thread's. Resized before the region (no allocation once big enough). Each slot
/// has cache lines of its own: counters bumped by every agent would otherwise bounce one line
/// between the cores (false sharing) and serialise the threads.
template <class T>
class PerThread {
 public:
  /// Makes at least max_threads() slots; existing ones keep their storage.
  void prepare() {
    const std::size_t t = static_cast<std::size_t>(max_threads());
    if (slots_.size() < t) slots_.resize(t);
  }
  T& mine() { return slots_[static_cast<std::size_t>(thread_index())].value; }
  /// Calls f(T&) for every slot, in thread order.
  template <class F>
  void for_each(F&& f) {
    for (Slot& s : slots_) f(s.value);
  }

 private:
  struct alignas(64) Slot {
    T value{};
  };
  std::vector<Slot> slots_;
};

/// Per-thread ControlStats for one parallel region: reset() before it, each thread adds to
/// mine(), sum_into() after it.
class ThreadStats : public PerThread<ControlStats> {
 public:
  void reset() {
    prepare();
    for_each([](ControlStats& s) { s = ControlStats{}; });
  }
  void sum_into(ControlStats& total) {
    for_each([&](const ControlStats& s) { total += s; });
  }
};

}  // namespace ftnav
