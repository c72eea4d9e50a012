// The run loop: explicit Euler over named stages (STYLE.md 4).
//
//   evaluate(x_k):   neighbours -> metrics (distances, B) -> control v_k
//   step():          propose x_{k+1} = x_k + h v_k (Euler; or a Dormand-Prince step), capped
//                    at the goal -> certify (no pair below d_c during the step; else halve h)
//                    -> commit (arrivals) -> evaluate(x_{k+1})
//
// The velocity v_k belongs to the state x_k it was computed from (it is applied from there),
// which is how trajectory.csv pairs them. An arrived agent holds its position with v = 0 and
// stays an obstacle. The run stops when all agents have arrived, at t_end, or on divergence
// (a non-finite value, or an agent farther than 10 R from the centre).
//
// Threads: every stage is a loop over agents that reads the state x_k and writes only its own
// agent's entries, split over set_threads() OpenMP threads (the controller's loop too).
// Counters, minima and maxima are reduced over fixed blocks of agents in a fixed order
// (src/parallel.hpp), so a run gives the same bits for any thread count
// (tests/threads_test.cpp). After the first step an Euler step allocates no memory
// (tests/no_alloc_test.cpp), except where a scratch array meets a larger size than before.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ftnav/controller.hpp"
#include "ftnav/neighbors.hpp"
#include "ftnav/scenario.hpp"
#include "ftnav/state.hpp"
#include "ftnav/step_check.hpp"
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
  double min_distance;           ///< min over kinetic-kinetic and kinetic-static pairs [m]
};

class Recorder {
 public:
  virtual ~Recorder() = default;
  virtual void record(const Frame& frame) = 0;
};

class Simulation {
 public:
  Simulation(Scenario scenario, std::unique_ptr<Controller> controller);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// Advances one step. Returns false (and does nothing) once the run has stopped.
  bool step();

  /// Threads of the per-agent stages and of the controller (OpenMP), >= 1; 0: all cores.
  /// Default 1. The results are bit-identical for any count (src/parallel.hpp).
  void set_threads(int threads);
  int threads() const { return threads_; }

  /// Steps until the run stops. Calls recorder (if any) at step 0, every record_every steps
  /// (0: never) and at the final state; calls progress (if any) after every step.
  void run(Recorder* recorder = nullptr, std::int64_t record_every = 1,
           const std::function<void(const Simulation&)>& progress = {});

  /// A flag (set from a signal handler, say) that run() polls after every step: once it is
  /// true the run stops with reason "interrupted", records the state reached and returns.
  void set_interrupt_flag(const std::atomic<bool>* flag) { interrupt_flag_ = flag; }

  bool stopped() const { return stop_reason_.has_value(); }
  const Scenario& scenario() const { return scenario_; }
  const Controller& controller() const { return *controller_; }
  const State& state() const { return state_; }
  const Neighborhood& neighborhood() const { return neighborhood_; }
  /// v_k: the velocity that the next step applies from the current positions [m/s].
  std::span<const double> velocity() const { return v_next_; }
  /// (N) B_i at the current positions; empty if the controller does not use the barrier.
  std::span<const double> barrier() const;
  std::size_t arrived_count() const { return arrived_count_; }
  double min_distance_now() const { return min_distance_now_; }
  Frame frame() const;
  /// Bytes of every array the simulation holds (capacities): its scenario's agents, the
  /// state, the stage buffers and scratch, the neighbour grids. Not the controller's own
  /// scratch, not a recorder's. Divide by N for bytes per agent.
  std::size_t memory_bytes() const;
  /// The summary so far (wall time measured by run(); 0 when stepped by hand).
  Summary summary() const;

 private:
  void evaluate();
  void update_metrics();
  void stop(std::string reason);
  bool propose(double h);
  void commit(double h);
  void rk45_end_point(double h);  ///< one Dormand-Prince step of h from x_k, into rk_scratch_
  void find_nearest(const UniformGrid& grid, Neighborhood& out) const;

  /// What one block of agents contributes to a reduction (parallel.hpp reduce_blocks).
  struct Tally {
    double value = 0.0;               ///< a min or max
    std::int64_t count[2] = {0, 0};   ///< two counters
    std::size_t first = std::numeric_limits<std::size_t>::max();  ///< lowest index found
  };

  Scenario scenario_;
  std::unique_ptr<Controller> controller_;
  State state_;
  UniformGrid grid_;
  bool grid_built_ = false;  ///< the static agents' layer is sorted (once per run)
  Neighborhood neighborhood_;
  ControlStats control_stats_;
  std::vector<double> v_next_;      ///< (N x dim) v_k [m/s]
  std::vector<double> barrier_;     ///< (N) B_i(x_k)
  std::vector<double> barrier_prev_;///< (N) B_i(x_{k-1})
  std::vector<double> arrival_time_;///< (N) [s], NaN until arrived
  std::vector<double> path_length_; ///< (N) [m]
  std::vector<std::uint8_t> left_;  ///< (N) 1 once agent i was farther than R from the centre
  std::vector<double> state_scratch_;   ///< (N x dim) x_{k+1} before it is committed
  std::vector<double> arrival_scratch_; ///< (N) arrival time within this step, NaN if none
  std::vector<double> rk_scratch_;      ///< (N x dim) the Runge-Kutta step's end point
  State stage_state_;                   ///< trial state of a Runge-Kutta stage
  UniformGrid stage_grid_;
  bool stage_grid_built_ = false;
  Neighborhood stage_neighborhood_;
  std::vector<Tally> tally_scratch_;    ///< per block of agents, reused by every reduction
  StepCheckScratch step_check_scratch_;
  int threads_ = 1;                     ///< OpenMP threads of step(), >= 1
  bool certified_ = false;              ///< steps are certified (step_check.hpp)
  bool full_steps_only_ = true;         ///< no step was shortened so far
  std::int64_t rejected_steps_ = 0;
  double dt_min_ = std::numeric_limits<double>::infinity();  ///< shortest accepted step [s]
  std::int64_t max_steps_ = 0;
  std::size_t arrived_count_ = 0;
  double min_distance_now_ = 0.0;
  double wall_seconds_ = 0.0;
  SafetyCounters safety_;
  std::optional<std::string> stop_reason_;
  const std::atomic<bool>* interrupt_flag_ = nullptr;
  std::string divergence_reason_;
};

/// The number of steps a run may take: ceil(t_end / dt).
std::int64_t step_budget(const Params& p);

}  // namespace ftnav
