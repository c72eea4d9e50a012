// ftnav verify RUN_DIR: an independent check of a recorded run (docs/outputs.md, "verify").
//
// From scenario.json and trajectory.csv alone (not from the simulation's own counters), frame
// by frame:
//   1. the nearest agent of every kinetic agent, by all-pairs search (a grid only beyond
//      4e6 pairs per frame), and B_i = ||x_i - tau_i||^2 / (d - d_c + 1/eps) recomputed and
//      compared with the recorded B column (d_c: the pair's safety distance, d_c for agents of
//      radius r: Scenario::safety_distance);
//   2. the minimum distance over kinetic-kinetic and kinetic-static pairs, against d_c, and
//      with agents of their own radii the least clearance (distance - safety distance);
//   3. between consecutive frames k, k+1, for every agent not yet at its goal:
//        increase  B_i(k+1) > B_i(k)  (relative to B_i(k), beyond 1e-12), and whether the
//                  nearest agent changed in between (B is not differentiable at a switch);
//        rate      rho = -(B_i(k+1) - B_i(k)) / (t_{k+1} - t_k) / (k1 ||g_i(k)||^(alpha+1)),
//                  the measured decrease over the paper's finite-time rate (Lemma 2: rho = 1
//                  in continuous time with simultaneous neighbour velocities).
// Verification fails (exit 3) if a pair was closer than its safety distance or a recorded B disagrees
// with the recomputed one; B increases and the rate are measurements, reported with the
// worst cases (time, agent), to be read against what the controller promises.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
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

  std::size_t rate_met = 0;             ///< intervals with rho >= 0.99
  double rate_median = 0.0;             ///< median rho (NaN if no interval)
  std::vector<VerifyFinding> worst_rate;       ///< value = rho, smallest first

  bool passed() const;
};

/// Reads RUN_DIR/scenario.json and RUN_DIR/trajectory.csv (and summary.json for the
/// controller's name), after checking the directory against its manifest run.json
/// (check_manifest, run_dir.hpp): a run that did not finish, a file changed since, or one
/// left by an earlier run is refused. Throws InputError for missing, mismatched or malformed
/// files.
VerifyReport verify_run(const std::filesystem::path& dir, std::size_t worst = 5);

/// The report as text: one line per check, then the worst cases.
std::string format_report(const VerifyReport& r);

}  // namespace ftnav
