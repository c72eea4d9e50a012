// The counters of a run, declared once: each struct below is listed field by field in a table
// (name, member, meaning), and everything that shows the counters is made from the tables:
// the sums (operator+=), summary.json, the suite's columns (src/suite.cpp) and the table of
// docs/outputs.md (`ftnav controllers --counters` prints it; tests/summary_test.cpp checks
// that the docs hold it). A new counter is one member and one row of its table.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

namespace ftnav {

/// Counters a controller adds to during a run (agent-steps or events), in summary.json.
struct ControlStats {
  std::int64_t singular_events = 0;
  std::int64_t infeasible_events = 0;
  std::int64_t rate_relaxed = 0;
  std::int64_t barrier_relaxed = 0;
  std::int64_t speed_limited = 0;
  std::int64_t deadlocks_detected = 0;
  std::int64_t deadlocks_resolved = 0;

  ControlStats& operator+=(const ControlStats& other);
  bool operator==(const ControlStats&) const = default;
};

/// Counters the step keeps (not a controller): safety over every evaluated state, rejected steps.
struct RunCounters {
  std::int64_t safety_violations = 0;
  std::int64_t collisions = 0;
  std::int64_t barrier_increases = 0;
  std::int64_t left_workspace = 0;
  std::int64_t rejected_steps = 0;

  RunCounters& operator+=(const RunCounters& other);
  bool operator==(const RunCounters&) const = default;
};

/// One row of a counter table: the name it has in summary.json and the suite's CSV columns,
/// the member that holds it, what it counts and its meaning (docs/outputs.md).
template <class Struct>
struct CounterInfo {
  const char* name;
  std::int64_t Struct::*member;
  const char* unit;
  const char* meaning;
};

inline constexpr std::array<CounterInfo<ControlStats>, 7> kControlCounters = {{
    {"singular_events", &ControlStats::singular_events, "agent-steps",
     "the controller avoided a division by a quantity near 0 (lbf-paper's gamma; apf's coincident centres). "
     "0 for controllers without one"},
    {"infeasible_events", &ControlStats::infeasible_events, "agent-steps",
     "the controller's program was infeasible and a fallback was used (orca, cbf-qp; lbf: its exact clearance "
     "row could not be met). 0 for lbf-paper and gradient"},
    {"rate_relaxed", &ControlStats::rate_relaxed, "agent-steps",
     "lbf: the finite-time rate of B_i was given up to keep B_i non-increasing and the clearance "
     "(docs/controllers.md, lbf levels)"},
    {"barrier_relaxed", &ControlStats::barrier_relaxed, "agent-steps",
     "lbf: B_i non-increasing was given up too (the clearance kept)"},
    {"speed_limited", &ControlStats::speed_limited, "agent-steps", "lbf: v_max bound the velocity"},
    {"deadlocks_detected", &ControlStats::deadlocks_detected, "agent-windows",
     "lbf, cbf-qp: an agent was found without progress over a window; each starts a detour"},
    {"deadlocks_resolved", &ControlStats::deadlocks_resolved, "agents",
     "lbf, cbf-qp: of those, ones that made progress after their detour, or arrived"},
}};

inline constexpr std::array<CounterInfo<RunCounters>, 5> kRunCounters = {{
    {"safety_violations", &RunCounters::safety_violations, "pair-states",
     "sum over evaluated states of the pairs whose centres are closer than their safety distance (d_c for "
     "two agents of radius r, else r_i + r_j + d_c - 2 r): each kinetic pair once per state, each "
     "kinetic-static pair too, arrived agents included (a pair too close for 100 states counts 100); each "
     "agent closer to an obstacle than its obstacle clearance r_i + d_c - 2 r, once per state; and, after a "
     "step that was not certified, each pair clear at both of its states whose straight-line motion came "
     "closer than its safety distance less 1e-6 of it during the step, once per step"},
    {"collisions", &RunCounters::collisions, "pair-states",
     "the subset of those whose centres are closer than r_i + r_j, the sum of their radii (to an obstacle: "
     "r_i), at a state or during a step"},
    {"barrier_increases", &RunCounters::barrier_increases, "steps",
     "steps k >= 1 where B_i(x_k) > B_i(x_{k-1}) + 1e-12 abs(B_i(x_{k-1})) for some agent that had not arrived "
     "before the step (each B_i against that state's nearest agent, so a change of neighbour can raise it). "
     "0 for controllers without a barrier"},
    {"left_workspace", &RunCounters::left_workspace, "agents",
     "agents whose centre was ever outside the workspace after a step (a disk: farther than R from the origin; "
     "a box: outside it; none: never), each counted once"},
    {"rejected_steps", &RunCounters::rejected_steps, "steps",
     "proposed steps that the certification rejected (each then halved)"},
}};

// a member without its row in the table fails here
static_assert(sizeof(ControlStats) == kControlCounters.size() * sizeof(std::int64_t));
static_assert(sizeof(RunCounters) == kRunCounters.size() * sizeof(std::int64_t));

inline ControlStats& ControlStats::operator+=(const ControlStats& other) {
  for (const auto& c : kControlCounters) this->*c.member += other.*c.member;
  return *this;
}

inline RunCounters& RunCounters::operator+=(const RunCounters& other) {
  for (const auto& c : kRunCounters) this->*c.member += other.*c.member;
  return *this;
}

}  // namespace ftnav
