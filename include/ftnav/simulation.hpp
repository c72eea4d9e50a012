// Simulation: a model, a state and a workspace together, with the run loop (recording,
// progress, interruption). A thin convenience over step.hpp's functions, which hold the
// physics: sim.step() is step(sim.model(), state, workspace).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <span>

#include "ftnav/model.hpp"
#include "ftnav/state.hpp"
#include "ftnav/step.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {

/// What a recorder sees at one recorded time: the state x_k and the velocity applied from it.
struct Frame {
  const Scenario& scenario;
  double t;                      ///< [s]
  std::int64_t step;             ///< k
  std::span<const double> x;     ///< (N x dim) positions [m]
  std::span<const double> v;     ///< (N x dim) velocity applied from x [m/s]
  std::span<const double> B;     ///< (N) barrier B_i, empty if the controller has none
  double min_distance_now;       ///< min over kinetic-kinetic and kinetic-static pairs at x [m]
};

/// The frame of a state.
Frame frame_of(const Model& model, const State& state);

class Recorder {
 public:
  virtual ~Recorder() = default;
  virtual void record(const Frame& frame) = 0;
};

class Simulation {
 public:
  explicit Simulation(Model model);
  /// The scenario run by `controller` (empty: the scenario's own); Model's constructor.
  explicit Simulation(Scenario scenario, const std::string& controller = {});

  /// Advances one step. Returns false (and does nothing) once the run has stopped.
  bool step() { return ftnav::step(model_, state_, workspace_); }

  /// Threads of the per-agent stages and of the controller (OpenMP), >= 1; 0: all cores.
  void set_threads(int threads) { workspace_.set_threads(threads); }
  int threads() const { return workspace_.threads(); }

  /// Steps until the run stops. Calls recorder (if any) at step 0, every record_every steps
  /// (0: never) and at the final state; calls progress (if any) after every step.
  void run(Recorder* recorder = nullptr, std::int64_t record_every = 1,
           const std::function<void(const Simulation&)>& progress = {});

  /// A flag (set from a signal handler, say) that run() polls after every step: once it is
  /// true the run stops with reason "interrupted", records the state reached and returns.
  void set_interrupt_flag(const std::atomic<bool>* flag) { interrupt_flag_ = flag; }

  bool stopped() const { return state_.stopped(); }
  const Model& model() const { return model_; }
  const Scenario& scenario() const { return model_.scenario(); }
  const Controller& controller() const { return model_.controller(); }
  const State& state() const { return state_; }
  Frame frame() const { return frame_of(model_, state_); }
  std::size_t memory_bytes() const { return ftnav::memory_bytes(model_, state_, workspace_); }
  /// The summary so far (wall time measured by run(); 0 when stepped by hand).
  Summary summary() const { return summarize(model_, state_); }

 private:
  Model model_;
  Workspace workspace_;
  State state_;
  const std::atomic<bool>* interrupt_flag_ = nullptr;
};

}  // namespace ftnav
