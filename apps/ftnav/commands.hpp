// The subcommands of the ftnav tool: each adds itself to the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "ftnav/scenario_io.hpp"

namespace ftnav::cli {

/// Thrown by a command that ran but must end with a non-zero exit code (verify: 3).
struct Exit {
  int code;
};

/// A validator for a path given on the command line: an empty one (`--out ''`) is refused, not
/// taken for the default.
inline const CLI::Validator kNonEmptyPath(
    [](const std::string& s) { return s.empty() ? std::string("must not be empty") : std::string(); }, "PATH");

/// The most threads a command takes (--threads): beyond it the OpenMP runtime would allocate
/// a team for nothing (a 1e8 request aborted on memory).
constexpr int kMaxThreads = 1024;

/// Adds --set KEY=VALUE (repeatable) to a command.
void add_set_option(CLI::App& cmd, std::vector<std::string>& settings);

/// Adds --set, --dt, --t-end and --seed (scenario_io.hpp's Overrides) to a command.
void add_override_options(CLI::App& cmd, Overrides& o);

void add_run_command(CLI::App& app);
void add_scenario_commands(CLI::App& app);  // scenarios, show, validate, controllers
void add_suite_commands(CLI::App& app);     // suite, compare
void add_bench_command(CLI::App& app);      // bench (docs/performance.md)
void add_verify_command(CLI::App& app);     // verify RUN_DIR
void add_plot_commands(CLI::App& app);      // plot, view (python/ftnav)

}  // namespace ftnav::cli
