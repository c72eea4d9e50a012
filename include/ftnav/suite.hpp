// Suites: named sets of cases, each controller run on each case, one table of results.
//
// A case is a scenario (a built-in name or a file) plus settings, in a group: the table has
// one row per (controller, group). Cases run in parallel on a pool of threads; each case is
// deterministic, and results are ordered by case, so the table never depends on the threads.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "ftnav/scenario_io.hpp"
#include "ftnav/summary.hpp"

namespace ftnav {

struct SuiteCase {
  std::string group;     ///< row of the table, e.g. "random-20"
  std::string scenario;  ///< a built-in name or a file
  Overrides overrides;   ///< as `ftnav run --set/--dt/--t-end/--seed`
};

/// The overrides as one line of text for the tables: "R=98 t_end=120", "dt=1.2345e-4".
std::string describe(const Overrides& o);

struct SuiteInfo {
  std::string name, summary;
};

/// The suites ftnav knows, as listed by `ftnav suite --list`.
std::vector<SuiteInfo> suites();

/// The cases of suite `name`; InputError if there is no such suite.
std::vector<SuiteCase> suite_cases(const std::string& name);

struct CaseResult {
  SuiteCase spec;
  std::string controller;
  Summary summary;
  std::vector<double> straight_line_of;  ///< (N) ||start_i - goal_i|| [m]
  /// every agent arrived and no pair ever came closer than d_c
  bool success() const { return summary.all_arrived && summary.counters.safety_violations == 0; }
};

/// Resolves every case and makes every controller's model of it: InputError (the first bad
/// case or controller) before anything runs. Returns the order to run them in: the runs'
/// indices (as run_suite numbers them), the largest cases first (agents times step budget),
/// so that a pool of workers finishes about together.
std::vector<std::size_t> check_suite(const std::vector<SuiteCase>& cases, const std::vector<std::string>& controllers);

/// One case run by one controller, recording nothing (a run of run_suite).
CaseResult run_case(const SuiteCase& c, const std::string& controller);

/// Runs every controller on every case (record nothing), `jobs` cases at a time (0: one per
/// core); the k-th run is case k / controllers.size() by controller k % controllers.size().
/// progress(done, total, last) is called after each case, from one thread at a time.
std::vector<CaseResult> run_suite(const std::vector<SuiteCase>& cases,
                                  const std::vector<std::string>& controllers, unsigned jobs = 0,
                                  const std::function<void(std::size_t, std::size_t, const CaseResult&)>&
                                      progress = {});

/// One row per (controller, group), in the order they first appear.
struct GroupRow {
  std::string controller, group;
  std::size_t cases = 0, successes = 0;
  std::size_t diverged = 0, all_arrived = 0;
  std::size_t left_workspace = 0;  ///< cases in which some agent left the workspace
  std::size_t uncertifiable = 0;   ///< cases stopped by an uncertifiable step
  RunCounters counters;            ///< summed over the cases
  ControlStats control;            ///< summed over the cases
  double median_makespan = 0.0, max_makespan = 0.0;  ///< over cases where all arrived; NaN if none
  double min_distance = 0.0;       ///< [m], over all cases
  double path_ratio = 0.0;         ///< sum of path lengths / sum of straight lines, arrived agents
  double arrival_over_bound = 0.0; ///< median over the arrived agents of all cases of
                                   ///< arrival_time / settling_bound; NaN if none
  double max_speed = 0.0;          ///< [m/s]
  double wall_seconds = 0.0;       ///< sum over cases
};

std::vector<GroupRow> summarize(const std::vector<CaseResult>& results);

/// The table as CSV (one header line) and as Markdown.
std::string rows_csv(const std::vector<GroupRow>& rows);
std::string rows_markdown(const std::vector<GroupRow>& rows);
/// One line per case and controller, CSV.
std::string cases_csv(const std::vector<CaseResult>& results);

}  // namespace ftnav
