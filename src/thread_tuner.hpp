// The thread count of a run that asked for "all cores where they help" (threads 0, the
// command line's default): a default that never loses to one thread by much, on a quiet
// machine or a busy one (issue 17, item 3).
//
// Why measure: a step is a sequence of fork-join regions. On a machine where another process
// keeps a core busy, a thread of ours that the kernel has descheduled holds up every region's
// join for a time slice (milliseconds), so two threads ran random-2000 26 times slower than
// one (docs/performance.md). No static rule (a threshold on N, a wait policy) knows the load,
// so the tuner measures it: wall seconds per agent-step, over windows of at least kWindow
// seconds and two steps, on the count in use and, now and then, on a neighbour on the ladder
// 1, 2, 4, ..., all cores. A neighbour faster by more than kMargin is taken. The probes get rarer
// while they confirm the choice (the time between them grows 4 times, up to kMaxSpan or 50
// windows), so on a quiet machine they cost about one window in kMaxSpan seconds, and a change
// of load is seen within kMaxSpan.
//
// Results do not depend on it: every step gives the same bits for any thread count
// (parallel.hpp's rules, tests/threads_test.cpp); only the wall time does.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <vector>

namespace ftnav {

class ThreadTuner {
 public:
  static constexpr double kWindow = 0.03;    ///< [s] wall time of one measurement, at least
  static constexpr double kFirstSpan = 0.1;  ///< [s] on a new choice before the next probe
  static constexpr double kGrowth = 4.0;     ///< the span's growth while probes confirm
  static constexpr double kMaxSpan = 10.0;   ///< [s] between probes, at most (but 50 windows)
  static constexpr double kMargin = 0.05;    ///< a probe must be this much faster to be taken

  /// Counts 1, 2, 4, ... and `most` (>= 1); starts on `most`.
  explicit ThreadTuner(int most) {
    for (int t = 1; t < most; t *= 2) ladder_.push_back(t);
    ladder_.push_back(std::max(1, most));
    at_ = trying_ = ladder_.size() - 1;
  }

  /// The thread count of the next step.
  int threads() const { return ladder_[trying_]; }
  /// The count chosen so far (the one in use between probes).
  int chosen() const { return ladder_[at_]; }

  /// Runs f() (a step, a filter call) on threads() threads as the caller set them, and records
  /// its wall time as the work of `agents` agents.
  template <class F>
  void measure(double agents, F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    record(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), agents);
  }

  /// After a step of `seconds` wall time that moved `agents` agents.
  void record(double seconds, double agents) {
    window_seconds_ += seconds;
    window_work_ += std::max(agents, 1.0);
    if (++window_steps_ < 2 || window_seconds_ < kWindow) return;
    const double rate = window_seconds_ / window_work_;  // [s per agent-step]
    const double took = window_seconds_;
    window_seconds_ = window_work_ = 0.0;
    window_steps_ = 0;
    if (trying_ == at_) {
      chosen_rate_ = rate;
      span_left_ -= took;
      if (span_left_ <= 0.0 && ladder_.size() > 1) trying_ = next_probe();
      return;
    }
    const bool went_up = trying_ > at_;
    if (rate < chosen_rate_ * (1.0 - kMargin)) {
      // taken, and looked at again soon: the next rung the same way first (it may be faster
      // still), else the one just left (a window can be unlucky)
      at_ = trying_;
      chosen_rate_ = rate;
      keep_direction_ = went_up ? at_ + 1 < ladder_.size() : at_ > 0;
      span_ = kFirstSpan;
    } else {
      keep_direction_ = false;
      span_ = std::min(kGrowth * span_, std::max(kMaxSpan, 50.0 * took));
    }
    last_up_ = went_up;
    trying_ = at_;
    span_left_ = span_;
  }

 private:
  // a neighbour of the chosen rung: the way of the last probe if it is to be kept, else the
  // other way, where a rung exists
  std::size_t next_probe() const {
    bool up = keep_direction_ ? last_up_ : !last_up_;
    if (up && at_ + 1 >= ladder_.size()) up = false;
    if (!up && at_ == 0) up = true;
    return up ? at_ + 1 : at_ - 1;
  }

  std::vector<int> ladder_;
  std::size_t at_ = 0, trying_ = 0;
  double window_seconds_ = 0.0, window_work_ = 0.0;
  int window_steps_ = 0;
  double chosen_rate_ = 0.0;
  double span_ = kFirstSpan, span_left_ = kFirstSpan;
  bool last_up_ = true, keep_direction_ = false;  // the first probe goes down
};

}  // namespace ftnav
