// ftnav suite NAME | ftnav compare SCENARIO: many runs, one table.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cluster.hpp"
#include "commands.hpp"
#include "ftnav/controller_registry.hpp"
#include "ftnav/error.hpp"
#include "ftnav/output.hpp"
#include "ftnav/run_dir.hpp"
#include "ftnav/suite.hpp"

namespace ftnav::cli {

namespace {

// every controller of `ftnav controllers`, in its order (the default of suite and compare)
std::vector<std::string> every_controller() {
  std::vector<std::string> names;
  for (const ControllerInfo& c : ftnav::controllers()) names.push_back(c.name);
  return names;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ",") + n;
  return s;
}

struct SuiteArgs {
  std::string name;
  std::vector<std::string> controllers = every_controller();
  std::string out;
  unsigned jobs = 0;
  bool list = false, quiet = false;
  Overrides overrides;  // compare: --set, --dt, --t-end, --seed; suite: --set, after each case's own
};

// "[12/40] random-20-5 lbf-paper: 20/20 arrived" after each case on a terminal, redrawn in
// place; into a file or a pipe, one such line a minute (a suite can run for an hour) and the
// last one, with the minutes since the start
auto progress_printer(bool quiet) {
  const bool tty = isatty(STDERR_FILENO);
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  auto last = std::make_shared<Clock::time_point>(start);
  return [quiet, tty, start, last](std::size_t done, std::size_t total, const CaseResult& r) {
    if (quiet) return;
    const Clock::time_point now = Clock::now();
    if (tty) {
      std::fprintf(stderr, "\r  [%zu/%zu] %s %s: %zu/%zu arrived%s          ", done, total,
                   r.spec.scenario.c_str(), r.controller.c_str(), r.summary.arrived, r.summary.agents,
                   done == total ? "\n" : "");
    } else {
      if (now - *last < std::chrono::minutes(1) && done != total) return;
      *last = now;
      std::fprintf(stderr, "  [%zu/%zu] %s %s: %zu/%zu arrived (%.1f min)\n", done, total, r.spec.scenario.c_str(),
                   r.controller.c_str(), r.summary.arrived, r.summary.agents,
                   std::chrono::duration<double>(now - start).count() / 60.0);
    }
    std::fflush(stderr);
  };
}

// The output directory of a suite or a comparison, kept as a run directory is (run_dir.hpp):
// locked from before the first case runs to after its manifest, whose old copy goes first.
// A directory made here is removed again if the command fails before writing into it (bad
// input shows up only once the cases run), so that bad input leaves nothing behind.
class OutputDir {
 public:
  explicit OutputDir(std::filesystem::path dir) : dir_(std::move(dir)) {
    std::error_code ec;
    made_ = !std::filesystem::exists(dir_, ec);
    std::filesystem::create_directories(dir_, ec);
    if (ec) throw IoError(dir_.string() + ": cannot create directory: " + ec.message());
    lock_ = std::make_unique<RunDirLock>(dir_);
    remove_manifest(dir_);
  }
  ~OutputDir() {
    lock_.reset();
    std::error_code ec;
    if (made_) std::filesystem::remove(dir_, ec);  // only if still empty
  }
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

 private:
  std::filesystem::path dir_;
  bool made_ = false;
  std::unique_ptr<RunDirLock> lock_;
};

void write_table(const std::filesystem::path& dir, const std::vector<CaseResult>& results,
                 const std::vector<GroupRow>& rows) {
  auto write = [&](const char* name, const std::string& text) {
    AtomicFile f(dir / name);
    f.stream() << text;
    f.commit();
  };
  write("table.csv", rows_csv(rows));
  write("table.md", rows_markdown(rows));
  write("cases.csv", cases_csv(results));
  write_manifest(dir, {"table.csv", "table.md", "cases.csv"});  // last: the tables are one result
}

void run_suite_command(const SuiteArgs& a) {
  if (a.list || a.name.empty()) {
    for (const auto& s : suites()) std::cout << s.name << "\t" << s.summary << "\n";
    return;
  }
  std::vector<SuiteCase> cases = suite_cases(a.name);
  // the command line's settings after the case's own: they win (the tables show them)
  for (SuiteCase& c : cases)
    c.overrides.settings.insert(c.overrides.settings.end(), a.overrides.settings.begin(), a.overrides.settings.end());
  const std::filesystem::path dir = a.out.empty() ? std::filesystem::path("out") / ("suite-" + a.name)
                                                    : std::filesystem::path(a.out);
  // under mpirun, rank 0 writes and prints; the others run their share of the cases
  const bool writes = cluster::world().rank == 0;
  std::unique_ptr<OutputDir> claimed;
  if (writes) claimed = std::make_unique<OutputDir>(dir);
  const auto results = cluster::run_suite(cases, a.controllers, a.jobs, progress_printer(a.quiet));
  if (!writes) return;
  const auto rows = summarize(results);
  write_table(dir, results, rows);
  std::cout << rows_markdown(rows);
  if (!a.quiet) std::cout << "\n  -> " << (dir / "table.md").string() << ", table.csv, cases.csv\n";
}

void run_compare_command(const SuiteArgs& a) {
  // the overrides as given (typed): --dt 1e-7 stays 1e-7, not a rounded decimal text
  const SuiteCase c{a.name, a.name, a.overrides};
  const bool writes = cluster::world().rank == 0;  // under mpirun, as suite
  std::unique_ptr<OutputDir> claimed;
  if (writes && !a.out.empty()) claimed = std::make_unique<OutputDir>(a.out);
  const auto results = cluster::run_suite({c}, a.controllers, a.jobs, progress_printer(a.quiet));
  if (!writes) return;
  const auto rows = summarize(results);
  if (!a.out.empty()) write_table(a.out, results, rows);
  std::cout << rows_markdown(rows);
}

void add_common(CLI::App* cmd, SuiteArgs& a) {
  cmd->add_option("--controllers", a.controllers, "controllers to run, comma-separated (default: every one)")
      ->delimiter(',')
      ->default_str(joined(every_controller()));
  cmd->add_option("--jobs", a.jobs, "cases run at once (per MPI rank; default: one per core, shared by a machine's ranks)");
  cmd->add_flag("--quiet", a.quiet, "no progress line");
}

}  // namespace

void add_suite_commands(CLI::App& app) {
  auto s = std::make_shared<SuiteArgs>();
  CLI::App* suite = app.add_subcommand(
      "suite", "run controllers on every case of a named suite; writes table.md, table.csv, cases.csv");
  suite->add_option("NAME", s->name, "the suite (ftnav suite --list)");
  suite->add_flag("--list", s->list, "list the suites");
  suite->add_option("--out", s->out, "output directory; default: out/suite-NAME")->check(kNonEmptyPath);
  add_common(suite, *s);
  add_set_option(*suite, s->overrides.settings);
  suite->callback([s] { run_suite_command(*s); });

  auto c = std::make_shared<SuiteArgs>();
  CLI::App* compare = app.add_subcommand("compare", "run several controllers on one scenario; print a table");
  compare->add_option("SCENARIO", c->name, "a scenario file or a built-in name")->required();
  compare->add_option("--out", c->out, "also write table.md, table.csv, cases.csv here")->check(kNonEmptyPath);
  add_common(compare, *c);
  add_override_options(*compare, c->overrides);
  compare->callback([c] { run_compare_command(*c); });
}

}  // namespace ftnav::cli
