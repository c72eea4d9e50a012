// ftnav verify RUN_DIR: an independent check of a recorded run (docs/outputs.md, "verify").
//
// From scenario.json and trajectory.csv (and summary.json only to compare with), frame by
// frame:
//   1. the time sequence: strictly increasing, every frame but the last at the next multiple of
//      K dt (K = record_every, derived from the times) while every step was full, the last at
//      summary.json's t_final; every recorded number (x, v, B) finite;
//   2. the nearest agent of every kinetic agent, by all-pairs search (a grid only beyond
//      4e6 pairs per frame), and B_i = ||x_i - tau_i||^2 / (d - d_c + 1/eps) recomputed and
//      compared with the recorded B column (d_c: the pair's safety distance, d_c for agents of
//      radius r: Scenario::safety_distance);
//   3. the minimum distance over kinetic-kinetic and kinetic-static pairs, against d_c, in the
//      frames and, between frames k and k+1, along straight-line motion: the closed form
//      min over s in [0, 1] of ||p + s w||, p = x_i - x_j at k, w = the pair's relative
//      displacement; collisions (below r_i + r_j) apart;
//   4. the workspace (Scenario::in_workspace) and the speed between frames
//      ||x_i(k+1) - x_i(k)|| / (t_{k+1} - t_k) against 10 R per second (divergence);
//   5. between consecutive frames, for every agent not yet at its goal:
//        increase  B_i(k+1) > B_i(k)  (relative to B_i(k), beyond 1e-12), and whether the
//                  nearest agent changed in between (B is not differentiable at a switch);
//        rate      rho = -(B_i(k+1) - B_i(k)) / (t_{k+1} - t_k) / (k1 ||g_i(k)||^(alpha+1)),
//                  the measured decrease over the paper's finite-time rate (Lemma 2: rho = 1
//                  in continuous time with simultaneous neighbour velocities);
//   6. summary.json against what the frames show (its minimum distance, violations, collisions,
//      left_workspace, diverged).
// The checks are judged per promise (VerifyVerdict): the record and the summary are every
// run's; safety, barrier, workspace and divergence only a controller's that makes them
// (docs/outputs.md, the table of promises). Exit 3 if any promise made is broken.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace ftnav {

struct VerifyFinding {
  double t = 0.0;          ///< [s] start of the interval (or the frame)
  std::size_t agent = 0;   ///< kinetic agent i
  std::size_t other = 0;   ///< its nearest agent (kinetic < N <= static)
  double value = 0.0;      ///< what is reported (see the field it is in)
  bool switched = false;   ///< the nearest agent changed over the interval
};

/// One promise and whether the run kept it (docs/outputs.md, "ftnav verify").
struct VerifyVerdict {
  std::string promise;   ///< record, summary, safety, barrier, workspace, divergence
  bool kept = true;
  bool promised = true;  ///< the controller makes it; a broken promise it does not make is reported only
  bool judged = true;    ///< false: the frames cannot decide it (printed "----", not in the exit code)
  std::string detail;    ///< the numbers
};

struct VerifyReport {
  std::string scenario, controller;
  std::size_t agents = 0, frames = 0;  ///< agents: every id that exists at some time
  double d_c = 0.0, k1 = 0.0, alpha = 0.0;
  bool has_barrier = false;       ///< the trajectory has a B column

  double max_b_mismatch = 0.0;    ///< max |B_rec - B| / max(|B|, 1e-300) over agent-frames
  VerifyFinding worst_b_mismatch;

  double min_distance = 0.0;      ///< [m] over all frames and pairs
  double min_clearance = 0.0;     ///< [m] min over frames and pairs of distance - the pair's safety distance
  bool own_radii = false;         ///< some agent has a radius other than r (safety distances per pair)
  VerifyFinding closest;          ///< value = the distance
  std::size_t frames_below_d_c = 0;     ///< frames with a pair (or an agent and an obstacle) too close
  bool obstacles = false;               ///< the world has obstacles or walls
  double min_obstacle_clearance = 0.0;  ///< [m] min over frames and agents of the distance to the
                                        ///< nearest obstacle point less the obstacle clearance
  VerifyFinding closest_obstacle;       ///< other = the obstacle, value = its distance [m]
  std::size_t statics = 0;              ///< static agents
  std::size_t routed_agents = 0;        ///< agents with route points (their B is not checked)

  std::size_t intervals = 0;            ///< agent-intervals checked (agent not at its goal)
  std::size_t increases = 0;            ///< of those, where B grew
  std::size_t increases_at_switch = 0;  ///< of those, across a nearest-agent switch
  std::vector<VerifyFinding> worst_increases;  ///< value = relative increase, largest first

  // the time sequence and the numbers (every run's record)
  std::int64_t record_every = 0;        ///< K derived from the frame times (0: not derivable)
  bool full_steps = true;               ///< summary.json: every step was dt (dt_min == dt)
  std::size_t time_problems = 0;        ///< frames out of sequence
  std::string first_time_problem;       ///< the first of them, naming its time
  std::size_t bad_numbers = 0;          ///< rows with a non-finite (or missing) x, v or B
  std::string first_bad_number;         ///< the first of them: time, agent, column

  // between frames, straight-line motion (closed form per pair)
  std::size_t intervals_below = 0;      ///< frame intervals with a pair below its safety distance
  std::size_t intervals_colliding = 0;  ///< of those, with a pair below r_i + r_j
  std::size_t frames_colliding = 0;     ///< frames with a pair below r_i + r_j
  double path_min_distance = 0.0;       ///< [m] min over intervals and pairs (<= min_distance)
  VerifyFinding path_closest;           ///< t = the interval's start, value = the distance

  // workspace and divergence
  std::size_t outside_agents = 0;       ///< agents ever outside the workspace in a frame
  std::size_t outside_rows = 0;         ///< agent-frames outside
  VerifyFinding worst_outside;          ///< value = distance outside [m]
  double speed_limit = 0.0;             ///< [m/s] 10 R per second
  double max_frame_speed = 0.0;         ///< [m/s] max ||x_i(k+1) - x_i(k)|| / (t_{k+1} - t_k)
  VerifyFinding fastest;                ///< value = that speed
  std::size_t diverging = 0;            ///< agent-intervals above speed_limit, or a non-finite v

  // summary.json (what it reports, to compare)
  bool has_summary = false;
  double sum_min_distance = 0.0, sum_t_final = 0.0;
  long long sum_safety_violations = 0, sum_collisions = 0, sum_left_workspace = 0;
  long long sum_barrier_relaxed = 0, sum_rate_relaxed = 0;
  bool sum_diverged = false;
  std::string sum_divergence_reason;
  std::size_t increases_beyond_euler = 0;  ///< increases without a switch, relative > 1e-3

  std::vector<VerifyVerdict> verdicts;  ///< one per promise, made by verify_run

  std::size_t rate_met = 0;             ///< intervals with rho >= 0.99
  double rate_median = 0.0;             ///< median rho (NaN if no interval)
  std::vector<VerifyFinding> worst_rate;       ///< value = rho, smallest first

  /// Every promise the controller makes (and the record's) kept.
  bool passed() const;
};

/// Reads RUN_DIR/scenario.json and RUN_DIR/trajectory.csv (and summary.json for the
/// controller's name), after checking the directory against its manifest run.json
/// (check_manifest, run_dir.hpp): a run that did not finish, a file changed since, or one
/// left by an earlier run is refused. Throws InputError for missing, mismatched or malformed
/// files.
VerifyReport verify_run(const std::filesystem::path& dir, std::size_t worst = 5);

/// The names of a run's files in messages.
struct RunSources {
  std::string scenario = "scenario.json", trajectory = "trajectory.csv", summary = "summary.json";
};

/// verify_run's checks on a run given as its files' contents, without a directory or its
/// manifest (tests; the fuzz target fuzz/verify_fuzz.cpp): scenario.json's text, trajectory.csv
/// read from a stream, summary.json's text (nullopt: none; the summary promise then fails).
VerifyReport verify_recorded(const std::string& scenario_json, std::istream& trajectory_csv,
                             const std::optional<std::string>& summary_json, std::size_t worst = 5,
                             const RunSources& names = {});

/// The report as text: one line per check, then the worst cases.
std::string format_report(const VerifyReport& r);

}  // namespace ftnav
