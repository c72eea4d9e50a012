// The outcome of a run, as written to summary.json (docs/outputs.md lists every field).
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ftnav/counters.hpp"

namespace ftnav {

struct AgentOutcome {
  double arrival_time;  ///< [s] at its last goal, NaN if it has not arrived there
  double path_length;   ///< [m]
  double final_error;   ///< ||x_i - tau_i|| at the end [m]
  double radius = 0.0;  ///< r_i [m]
  double settling_bound = 0.0;  ///< [s] settling_time() of its start: when the nominal law alone arrives
                                ///< (along its route's length, where it has route points)
  std::vector<double> route{};  ///< (P x dimension) the route points it steered through [m]
  std::uint64_t id = 0;         ///< its stable id (events.hpp)
  double added_at = 0.0;        ///< [s] 0 for the scenario's agents
  double removed_at = std::numeric_limits<double>::quiet_NaN();  ///< [s] NaN while it exists
  double goal_set_at = 0.0;     ///< [s] when it was given its last goal (settling_bound runs from there)
};

/// The time the finite-time law v = -k1 ||e||^(alpha-1) e takes from an error e0 to the goal
/// [s] (docs/theory.md, "Settling time"): d||e||/dt = -k1 ||e||^alpha gives
///     T = e0^(1-alpha) / (k1 (1 - alpha))                                (Bhat and Bernstein)
/// and, saturated at a speed limit v_max > 0 (speed min(v_max, k1 ||e||^alpha)), the exact
///     T = (e0 - e*) / v_max + e*^(1-alpha) / (k1 (1 - alpha)),  e* = (v_max / k1)^(1/alpha),
/// while e0 > e* (the law is at its limit until ||e|| = e*), else the first form. v_max <= 0:
/// no limit. e0 >= 0 [m], k1 > 0, alpha in (0, 1).
double settling_time(double e0, double k1, double alpha, double v_max);

/// Median and largest of (arrival_time - goal_set_at) / settling_bound over the agents that
/// arrived and had a bound > 0; NaN for both if there is none.
struct BoundRatio {
  double median = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
};
BoundRatio arrival_over_bound(const std::vector<AgentOutcome>& agents);

struct Summary {
  std::string scenario, controller;
  int dimension = 2;
  std::size_t agents = 0, static_agents = 0;
  std::int64_t steps = 0;
  double dt = 0.0, t_final = 0.0;
  std::size_t arrived = 0;
  bool all_arrived = false;
  double makespan = std::numeric_limits<double>::quiet_NaN();  ///< NaN unless all arrived
  double d_c = 0.0;
  double min_distance = std::numeric_limits<double>::infinity();  ///< over every state of the run [m]
  double min_clearance = std::numeric_limits<double>::infinity();  ///< min over pairs and states of
                                  ///< distance - the pair's safety distance [m]; < 0: a violation
  double max_speed = 0.0;         ///< largest ||v_i|| commanded to a moving agent [m/s]
  RunCounters counters;           ///< safety violations, collisions, ..., rejected steps
  ControlStats control;           ///< the controller's counters
  bool diverged = false;
  std::string divergence_reason;  ///< empty unless diverged
  std::string stop_reason;        ///< "all arrived", "t_end", "diverged", "uncertifiable step",
                                  ///< "interrupted"
  std::string uncertifiable_reason;  ///< which pair could not be certified, when that stopped it
  bool certified = false;         ///< steps were certified
  bool interrupted = false;       ///< stopped by SIGINT/SIGTERM before the end
  std::string integrator;         ///< "euler" or "rk45"
  double dt_min = 0.0;            ///< shortest accepted step [s]
  double wall_seconds = 0.0;
  double agent_steps_per_second = 0.0;
  std::vector<AgentOutcome> per_agent;  ///< every agent that ever existed, by id
  bool agents_changed = false;          ///< agents were added or removed during the run
  BoundRatio arrival_over_bound;  ///< of per_agent
};

/// summary.json, fields in a reading order.
nlohmann::ordered_json to_json(const Summary& s);
/// to_json(s) written as a file (write_json_file), per_agent one agent at a time.
void write_summary_file(const std::filesystem::path& path, const Summary& s);

/// The Markdown table of summary.json's counters (counters.hpp's tables), as docs/outputs.md
/// holds it: `| counter | unit | meaning |`, the step's counters, then the controller's.
std::string counters_markdown();

}  // namespace ftnav
