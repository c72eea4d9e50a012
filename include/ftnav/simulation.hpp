// Simulation: a model, a state and a workspace together, with the run loop (recording,
// progress, interruption). A thin convenience over step.hpp's functions, which hold the
// physics: sim.step() is step(sim.model(), state, workspace).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include "ftnav/edit.hpp"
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
  std::span<const std::uint64_t> id;  ///< (N) the agents' stable ids (edit.hpp), ascending (but in
                                      ///< Simulation::frame() under set_spatial_order(true))
  double min_distance_now;       ///< min over kinetic-kinetic and kinetic-static pairs at x [m]
};

/// The frame of a state.
Frame frame_of(const Model& model, const State& state);

class Recorder {
 public:
  virtual ~Recorder() = default;
  virtual void record(const Frame& frame) = 0;
};

/// A run of a model with its state and workspace. The scenario's events (events.hpp) are
/// applied at the first state at or after their time, and the edits below between steps; both
/// are logged (events()), so that the scenario with that log (recorded_scenario()) runs again
/// to the same bits. A state is settled (its due events applied, evaluated again after edits)
/// and recorded if due when step() leaves it or the run ends: the frame of state k shows the
/// velocity applied from it, after every edit made at k.
class Simulation {
 public:
  explicit Simulation(Model model);
  /// The scenario run by `controller` (empty: the scenario's own); Model's constructor.
  explicit Simulation(Scenario scenario, const std::string& controller = {});

  /// Settles the state, then advances one step. Returns false (and does nothing more) once
  /// the run has stopped. A run whose agents have all arrived goes on while events are due.
  bool step();

  /// Changes between steps (edit.hpp), at the current time; ids as edit.hpp. Each applies the
  /// scenario's events due at this state first (as the next step would), then throws
  /// InputError naming the argument with nothing else changed, or logs the edit as applied.
  std::uint64_t add_agent(const AgentSpec& agent);
  void remove_agent(std::uint64_t id);
  void set_goal(std::uint64_t id, std::span<const double> goal, std::span<const double> waypoints = {});
  void set_max_speed(std::uint64_t id, double max_speed);
  /// The caller's nominal velocities (N x dimension) [m/s] at the current state, for a
  /// controller that takes one (lbf's option nominal "external"): the velocity applied is the
  /// one nearest to them that keeps lbf's clearance rows. Kept until given again (0 before the
  /// first call); the state is evaluated again with them. Throws InputError for a wrong size
  /// or a non-finite value, with nothing changed.
  void set_nominal(std::span<const double> nominal);
  /// A function that gives the nominal velocities at every state (as set_nominal, called when
  /// a state is settled); empty: none.
  using NominalSource = std::function<void(const State& state, std::span<double> nominal)>;
  void set_nominal_source(NominalSource source) { nominal_source_ = std::move(source); }

  /// The events applied so far (the scenario's and the edits above), in order.
  const std::vector<Event>& events() const { return log_; }
  /// The scenario as it was made, its events those applied so far and those still to come:
  /// what scenario.json of this run holds.
  Scenario recorded_scenario() const;
  /// Applies the events due and evaluates the state again after edits (step() does it first;
  /// call it to read the velocity of the current state after an edit). Records nothing.
  void settle();

  /// Records every `every` steps (0: never) into `recorder` (nullptr: none), from the current
  /// state on; the final state is recorded by finish_recording() or run().
  void set_recorder(Recorder* recorder, std::int64_t every = 1);
  /// Settles and records the current state if it was not recorded yet.
  void finish_recording();

  /// Threads of the per-agent stages and of the controller (OpenMP), >= 1; 0: adaptive, one to
  /// all cores, whichever is measured faster (Workspace::set_threads).
  void set_threads(int threads) { workspace_.set_threads(threads); }
  int threads() const { return workspace_.threads(); }
  bool adaptive_threads() const { return workspace_.adaptive_threads(); }

  /// Steps until the run stops. Calls recorder (if any; else the one set) at step 0, every
  /// record_every steps (0: never) and at the final state; calls progress (if any) after
  /// every step. With N >= kSpatialOrderMin agents it keeps them in spatial order while it runs
  /// (set_spatial_order): progress then sees the state's and the scenario's per-agent arrays
  /// in that order (State::id names each slot's agent; the counters and times are the same);
  /// every recorded frame and the state it leaves are in id order.
  void run(Recorder* recorder = nullptr, std::int64_t record_every = 1,
           const std::function<void(const Simulation&)>& progress = {});
  /// While on, step() keeps the agents' slots (every per-agent array of the state, the model's
  /// scenario and the controller's memory) along a Morton curve of their positions, sorted
  /// again every kSpatialResortSteps steps where that keeps more nearest agents in nearby
  /// slots (by kSpatialGain of them), so that neighbours in space are neighbours in memory: an
  /// lbf step on random-1000000 costs about 2x less (docs/performance.md). The results are the same
  /// bits (ties and orientations follow the ids, src/agent_key.hpp), but state() and
  /// scenario() show the slots in that order, State::id naming each slot's agent. Frames,
  /// edits, nominal velocities and summaries see id order: the slots are put back first. Off
  /// (the default): slots stay in id order, as after set_spatial_order(false).
  void set_spatial_order(bool on);
  bool spatial_order() const { return spatial_; }
  static constexpr std::size_t kSpatialOrderMin = 20000;   ///< run()'s threshold [agents]
  static constexpr std::int64_t kSpatialResortSteps = 64;  ///< steps between two sorts
  static constexpr double kSpatialGain = 0.05;  ///< share of agents a sort must bring nearer their nearest

  /// A flag (set from a signal handler, say) that run() polls after every step: once it is
  /// true the run stops with reason "interrupted", records the state reached and returns.
  void set_interrupt_flag(const std::atomic<bool>* flag) { interrupt_flag_ = flag; }

  bool stopped() const { return state_.stopped() && !events_due_after_arrival(); }
  const Model& model() const { return model_; }
  const Scenario& scenario() const { return model_.scenario(); }
  const Controller& controller() const { return model_.controller(); }
  const State& state() const { return state_; }
  Frame frame() const { return frame_of(model_, state_); }
  std::size_t memory_bytes() const { return ftnav::memory_bytes(model_, state_, workspace_); }
  /// The summary so far (wall time measured by run(); 0 when stepped by hand).
  Summary summary() const { return summarize(model_, state_); }

 private:
  void apply_due_events();
  void before_edit();
  // the slots along a Morton curve of the positions (spatial_), or back in id order
  void sort_spatially();
  void to_id_order();
  void log(Event e);
  // every agent has arrived, and an event is still to come before t_end: the run waits for it
  bool events_due_after_arrival() const {
    return state_.stop_reason == "all arrived" && next_event_ < pending_.size() &&
           pending_[next_event_].t <= model_.scenario().params.t_end && state_.steps < model_.max_steps();
  }

  Model model_;
  Workspace workspace_;
  State state_;
  const std::atomic<bool>* interrupt_flag_ = nullptr;
  std::vector<Event> pending_;   ///< the scenario's events, by time (ties in their order)
  std::vector<std::size_t> pending_index_;  ///< their places in the scenario's list
  std::size_t next_event_ = 0;   ///< the first not applied
  std::vector<Event> log_;       ///< applied so far
  std::shared_ptr<const Scenario> initial_;  ///< the scenario as made (kept at the first edit)
  NominalSource nominal_source_;
  std::int64_t nominal_step_ = -1;  ///< the state the source gave nominal velocities for
  Recorder* recorder_ = nullptr;
  std::int64_t record_every_ = 1;
  std::int64_t last_recorded_ = -1;
  bool spatial_ = false;               ///< set_spatial_order
  std::vector<std::size_t> spatial_from_;  ///< while sorted: slot i holds id-order slot spatial_from_[i]; else empty
  std::int64_t sorted_at_ = -kSpatialResortSteps;  ///< the step of the last sort
};

}  // namespace ftnav
