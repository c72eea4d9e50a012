// The mutable data of a run (MuJoCo's mjData): everything step() reads and writes. The model
// (model.hpp: the scenario and its controller) is constant; a State belongs to one model and
// is made for it by init() (step.hpp). Per-agent arrays are (N) or (N x dimension),
// agent-major, agent i at [i * dimension, (i + 1) * dimension).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "ftnav/counters.hpp"
#include "ftnav/events.hpp"
#include "ftnav/obstacles.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {

/// A controller's per-run data: its memory between steps (deadlock windows) and its scratch.
/// Each controller that needs one derives its own from ControllerWorkspaceOf (below), which
/// makes it copyable with the state (Controller::make_workspace).
class ControllerWorkspace {
 public:
  virtual ~ControllerWorkspace() = default;
  virtual std::unique_ptr<ControllerWorkspace> clone() const = 0;
  /// Agents were added or removed between steps (edit.hpp): slot i now holds the agent that
  /// was at slot old_slot[i], or a new one where old_slot[i] == kNoAgent. Per-agent memory
  /// must follow its agent (a new one starts afresh). Nothing to do for scratch only.
  virtual void remap_agents(std::span<const std::size_t> old_slot) { (void)old_slot; }
  /// Agent slot i was given a new goal: its memory of progress starts afresh.
  virtual void forget_agent(std::size_t i) { (void)i; }
  /// The bytes of its arrays that grow with the agents (memory and per-agent scratch), for
  /// Simulation::memory_bytes(); per-thread scratch of a few neighbours is not counted.
  virtual std::size_t memory_bytes() const { return 0; }
  /// Agent slot i's memory between steps as bytes, for moving the agent to another process of
  /// the same build (a run split across MPI ranks); load_agent puts it into a slot there.
  /// Empty, and nothing to load, for a workspace of scratch only.
  virtual std::string save_agent(std::size_t i) const { (void)i; return {}; }
  virtual void load_agent(std::size_t i, std::string_view bytes) { (void)i; (void)bytes; }
};

/// save_agent / load_agent of per-agent memory of a trivially copyable M, byte for byte.
template <class M>
std::string save_memory(const std::vector<M>& memory, std::size_t i) {
  static_assert(std::is_trivially_copyable_v<M>);
  return std::string(reinterpret_cast<const char*>(&memory[i]), sizeof(M));
}
template <class M>
void load_memory(std::vector<M>& memory, std::size_t i, std::string_view bytes) {
  static_assert(std::is_trivially_copyable_v<M>);
  if (bytes.size() == sizeof(M)) std::memcpy(&memory[i], bytes.data(), sizeof(M));
}

/// The bytes a vector holds (its capacity), for the memory_bytes() of a workspace.
template <class V>
std::size_t capacity_bytes(const V& v) {
  return v.capacity() * sizeof(typename V::value_type);
}

/// Per-agent memory after ControllerWorkspace::remap_agents: slot i takes old[old_slot[i]], a
/// new agent a default M.
template <class M>
void remap_memory(std::vector<M>& memory, std::span<const std::size_t> old_slot) {
  std::vector<M> next(old_slot.size());
  for (std::size_t i = 0; i < old_slot.size(); ++i)
    if (old_slot[i] != kNoAgent) next[i] = memory[old_slot[i]];
  memory.swap(next);
}

/// The base of a controller's workspace type W: clone() copies W.
template <class W>
class ControllerWorkspaceOf : public ControllerWorkspace {
 public:
  std::unique_ptr<ControllerWorkspace> clone() const override {
    return std::make_unique<W>(static_cast<const W&>(*this));
  }
};

/// An owning pointer to a controller's workspace that copies what it points to, so that a
/// State copies as a value (its controller memory included).
class WorkspacePtr {
 public:
  WorkspacePtr() = default;
  WorkspacePtr(std::unique_ptr<ControllerWorkspace> p) : p_(std::move(p)) {}  // NOLINT: implicit on purpose
  WorkspacePtr(const WorkspacePtr& o) : p_(o.p_ ? o.p_->clone() : nullptr) {}
  WorkspacePtr(WorkspacePtr&&) noexcept = default;
  WorkspacePtr& operator=(const WorkspacePtr& o) {
    if (this != &o) p_ = o.p_ ? o.p_->clone() : nullptr;
    return *this;
  }
  WorkspacePtr& operator=(WorkspacePtr&&) noexcept = default;
  ControllerWorkspace* get() const { return p_.get(); }

 private:
  std::unique_ptr<ControllerWorkspace> p_;
};

/// Output of the neighbour stage, for each kinetic agent i in [0, N).
struct Neighborhood {
  std::vector<std::size_t> nearest;  ///< (N) index j of the nearest agent: kinetic j < N,
                                     ///< static j - N; ties to the lowest index
  std::vector<double> distance;      ///< (N) ||x_i - x_j|| [m]
  /// (N) the nearest obstacle part of each agent among those within max(distance_i, its
  /// obstacle clearance) (farther ones matter neither for B_i nor for safety); distance =
  /// infinity if none. Empty in a world without obstacles or walls.
  std::vector<ObstacleContact> obstacle;
};

struct State {
  // the configuration at time t (what a controller reads)
  double t = 0.0;            ///< time [s]
  std::int64_t steps = 0;    ///< integration steps taken so far
  std::vector<double> x;     ///< (N x dimension) positions x_i(t) [m]
  std::vector<double> v;     ///< (N x dimension) velocity applied over the last step [m/s]
                             ///< (0 before the first); the sensed v_j of the paper's model
  std::vector<std::uint8_t> arrived;  ///< (N) 1 once agent i is within goal_tolerance of tau_i
  std::vector<double> target;  ///< (N x dimension) the point agent i steers to now: its next
                               ///< route point, or its goal tau_i once past them [m]
  std::vector<std::uint32_t> leg;  ///< (N) route points agent i has passed; its goal when
                                   ///< leg_i = Scenario::route_length(i)
  std::vector<double> nominal;  ///< (N x dimension) the caller's nominal velocity at x [m/s], for a
                                ///< controller that takes one (lbf's nominal "external"); empty: 0

  // what the stages derive at x (t): neighbours, the barrier, the next velocity
  Neighborhood neighborhood;   ///< nearest agent of each kinetic agent at x
  std::vector<double> barrier; ///< (N) B_i(x) (paper eq. 4); empty if the controller has none
  std::vector<double> velocity;  ///< (N x dimension) v_k: what the next step applies from x [m/s]
  double min_distance_now = std::numeric_limits<double>::infinity();  ///< min pair distance at x [m]

  // the agents' identities: slot i of every per-agent array (of the state and of the model's
  // scenario) holds the agent whose stable id is id[i] (events.hpp); ascending
  std::vector<std::uint64_t> id;     ///< (N) 0 .. N-1 until agents are added or removed
  std::uint64_t next_id = 0;         ///< the id the next added agent gets
  // The agents' lives, empty (all three) while every agent has its defaults: added at 0, given
  // its goal at 0, from its start (Scenario::start). The first edit that adds an agent or sets a
  // goal gives every agent its row (a run without edits does not carry 32 bytes per agent).
  std::vector<double> added_at;      ///< (N) [s] 0 for the scenario's agents
  std::vector<double> goal_set_at;   ///< (N) [s] when agent i was given its goal (0: from the start)
  std::vector<double> goal_origin;   ///< (N x dimension) where it was then [m]
  /// The outcomes of the agents removed so far (summary.hpp), by id.
  std::vector<AgentOutcome> removed;
  /// An edit (edit.hpp) changed the model or the agents since the state was evaluated: step()
  /// evaluates it again first (its neighbours and velocity; the counters are not counted twice).
  bool stale = false;
  /// Only `nominal` changed since the state was evaluated (Simulation::set_nominal): step()
  /// computes the velocity again from it, and nothing else (the neighbours, B and the metrics
  /// do not depend on it). `stale` evaluates everything.
  bool nominal_stale = false;
  bool agents_changed = false;       ///< an agent was added or removed

  // the run's record so far
  std::vector<double> barrier_prev;  ///< (N) B_i at the last state; NaN for agents arrived then
  std::vector<double> arrival_time;  ///< (N) [s], NaN until arrived
  std::vector<double> path_length;   ///< (N) [m]
  std::vector<std::uint8_t> left;    ///< (N) 1 once agent i was farther than R from the centre
  std::size_t arrived_count = 0;
  double min_distance = std::numeric_limits<double>::infinity();  ///< over every state so far [m]
  double min_clearance = std::numeric_limits<double>::infinity();  ///< min over pairs and states
                                     ///< of distance - the pair's safety distance [m]
  double max_speed = 0.0;            ///< largest ||v_i|| commanded to a moving agent [m/s]
  double dt_min = std::numeric_limits<double>::infinity();  ///< shortest accepted step [s]
  bool full_steps_only = true;       ///< no step was shortened so far (then t = steps dt exactly)
  RunCounters counters;
  ControlStats control;              ///< the controller's counters
  std::string stop_reason;           ///< empty while running; "all arrived", "t_end", "diverged",
                                     ///< "uncertifiable step", "interrupted"
  std::string stop_detail;           ///< why it diverged, or which pair could not be certified
  double wall_seconds = 0.0;         ///< time spent in Simulation::run(), 0 when stepped by hand

  /// The controller's memory between steps and its scratch (Controller::make_workspace).
  WorkspacePtr controller;

  bool stopped() const { return !stop_reason.empty(); }
};

}  // namespace ftnav
