// ftnav run SCENARIO: one simulation, its files in a run directory.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "cluster.hpp"
#include "commands.hpp"
#include "ftnav/error.hpp"
#include "ftnav/memory.hpp"
#include "ftnav/output.hpp"
#include "ftnav/run_writer.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/split.hpp"

namespace ftnav::cli {

namespace {

struct RunArgs {
  std::string scenario;
  std::string controller;
  std::string out;
  std::optional<long long> record_every;  // default: auto_record_every()
  std::string format = "csv";  // trajectory file: "csv" or "npy"
  int threads = 0;             // OpenMP threads of the run; 0: adaptive (src/thread_tuner.hpp)
  bool quiet = false;
  std::size_t max_memory = 0;  // [bytes] address-space limit of the run; 0: the machine's
  Overrides overrides;
};

// States a run records by default: about this many, whatever its length (a run of 2000
// agents over 20 000 steps recorded at every step writes 1.8 GB of trajectory.csv)
constexpr std::int64_t kDefaultRecordedStates = 1000;

// The default --record-every of a run of `steps` steps: every K-th step, K the least that
// keeps the recorded states (the first, every K-th, the last) at most kDefaultRecordedStates + 1.
std::int64_t auto_record_every(std::int64_t steps) {
  return std::max<std::int64_t>(1, (steps + kDefaultRecordedStates - 1) / kDefaultRecordedStates);
}

// "12.3 MB": a byte count for people (decimal units, as `ls -h --si` and disk makers give)
std::string human_bytes(std::uint64_t bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB"};
  double x = static_cast<double>(bytes);
  int u = 0;
  for (; x >= 1000.0 && u < 4; ++u) x /= 1000.0;
  char text[32];
  std::snprintf(text, sizeof text, u == 0 ? "%.0f %s" : "%.1f %s", x, units[u]);
  return text;
}

// A progress report on stderr: time, arrivals, the closest pair now and the bytes the
// recording has written. On a terminal one line, redrawn at most 5 times a second once a run
// has lasted a second; into a file or a pipe (a batch job's log) a new line each minute.
class Progress {
 public:
  Progress(bool enabled, RunWriter& out) : enabled_(enabled), tty_(isatty(STDERR_FILENO)), out_(out) {}
  void operator()(const Simulation& sim) {
    if ((sim.state().steps & 255) != 0) return;
    report(sim.state().t, sim.scenario().params.t_end, sim.state().arrived_count, sim.scenario().N(),
           sim.state().min_distance_now);
  }
  void report(double t, double t_end, std::size_t arrived, std::size_t n, double min_now) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    // a terminal's line redrawn 5 times a second; a file's or a pipe's a new line a minute
    if (tty_ ? now - start_ < std::chrono::seconds(1) || now - last_ < std::chrono::milliseconds(200)
             : now - std::max(start_, last_) < std::chrono::minutes(1))
      return;
    last_ = now;
    shown_ = tty_;
    std::fprintf(stderr, "%s  t = %.3f / %.3f s   arrived %zu / %zu   min distance %.4g m   written %s%s",
                 tty_ ? "\r" : "", t, t_end, arrived, n, min_now, human_bytes(out_.bytes_written()).c_str(),
                 tty_ ? "   " : "\n");
    std::fflush(stderr);
  }
  ~Progress() {
    if (shown_) std::fputs("\n", stderr);
  }

 private:
  bool enabled_, tty_;
  RunWriter& out_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
};

// SIGINT / SIGTERM: the handler only raises the flag that Simulation::run polls before every
// step; the run then records the state reached, writes summary.json with "interrupted": true
// and the tool exits 128 + signal (130, 143). The handlers are installed before anything is
// read or written, so a signal at any moment of the run gives that outcome (one that comes
// before the first step stops the run at step 0). A second signal stops the tool at once: the
// handler removes the temporary files (and the directory's lock file) first, so that even
// this exit leaves no temporary behind.
std::atomic<bool> interrupt_requested{false};
volatile std::sig_atomic_t interrupt_signal = 0;
static_assert(std::atomic<bool>::is_always_lock_free, "the flag is set from a signal handler");

extern "C" void on_interrupt(int signal) {
  if (interrupt_requested.load(std::memory_order_relaxed)) {
    remove_temporary_files();  // async-signal-safe: unlink(2) of fixed paths
    ::_exit(128 + signal);
  }
  interrupt_signal = signal;
  interrupt_requested.store(true, std::memory_order_relaxed);
}

void install_interrupt_handlers() {
  struct sigaction action = {};
  action.sa_handler = on_interrupt;
  sigemptyset(&action.sa_mask);
  sigaddset(&action.sa_mask, SIGINT);  // one handler at a time: the second one sees the flag
  sigaddset(&action.sa_mask, SIGTERM);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

void print_result(const Summary& s, const std::filesystem::path& dir) {
  std::cout << s.scenario << " / " << s.controller << ": " << s.arrived << "/" << s.agents
            << " arrived";
  if (s.all_arrived) std::cout << ", makespan " << s.makespan << " s";
  std::cout << ", min distance " << s.min_distance << " m (d_c " << s.d_c << "), "
            << s.counters.safety_violations << " safety violations, " << s.counters.collisions
            << " collisions, " << s.control.singular_events << " singular events, max speed "
            << s.max_speed << " m/s";
  if (s.diverged) std::cout << ", DIVERGED: " << s.divergence_reason;
  if (s.interrupted) std::cout << ", INTERRUPTED at t = " << s.t_final << " s";
  std::cout << "\n  -> " << dir.string() << "/\n";
}

// The run split across the MPI ranks (src/domain.hpp): every rank steps the agents of its
// region, rank 0 writes the run directory (the same files as one process) and prints.
void run_across_ranks(const RunArgs& a, const Model& model, const std::filesystem::path& dir, std::int64_t every) {
  const cluster::World& w = cluster::world();
  if (const std::string why = split::why_not_split(model); !why.empty())
    throw InputError("command line", "mpirun -np " + std::to_string(w.size), why);
  if (a.threads == 0 && !a.quiet && w.rank == 0)
    std::cout << "running across " << w.size << " MPI ranks, one thread each (--threads N for more)\n";
  std::unique_ptr<RunWriter> out;
  if (w.rank == 0) out = std::make_unique<RunWriter>(model, dir, every, a.format);
  split::SplitOptions o;
  o.threads = std::max(a.threads, 1);
  o.record_every = every;
  o.recorder = out ? out->recorder() : nullptr;
  o.interrupt = &interrupt_requested;
  const cluster::JobGuard job;  // a rank that dies ends every rank: one line, exit 1
  Summary summary;
  split::SplitStats stats;
  {
    std::optional<Progress> progress;
    if (out) progress.emplace(!a.quiet, *out);
    if (progress)
      o.progress = [&](double t, std::size_t arrived, double min_now) {
        progress->report(t, model.scenario().params.t_end, arrived, model.scenario().N(), min_now);
      };
    summary = split::run_split(model, cluster::comm(), o, &stats);
  }
  if (w.rank != 0) return;
  out->close(summary);
  if (!a.quiet) {
    print_result(summary, dir);
    const double steps = static_cast<double>(std::max<std::int64_t>(stats.steps, 1));
    std::cout << "  split over " << w.size << " ranks: halo " << stats.halo << " m, at most " << stats.owned_max
              << " agents and " << stats.ghosts_max << " ghosts on a rank, "
              << human_bytes(static_cast<std::uint64_t>(static_cast<double>(stats.bytes_sent) / steps))
              << " sent a step by the busiest rank; the halo deepened " << stats.deepened << " times, the regions cut again "
              << stats.rebalanced << " times\n";
  }
  if (summary.interrupted) {
    std::cout.flush();
    std::exit(128 + interrupt_signal);
  }
}

void run(const RunArgs& a) {
  install_interrupt_handlers();  // first: no moment of the run is left to the default action
  if (a.record_every && *a.record_every < 0) throw InputError("command line", "--record-every", "must be >= 0");
  if (a.threads < 0 || a.threads > kMaxThreads)
    throw InputError("command line", "--threads", "must be in [1, " + std::to_string(kMaxThreads) + "] (0: adaptive)");
  if (a.max_memory > 0) {
    // below what the tool maps already (its libraries, OpenMP's threads) and room to read the
    // scenario, every allocation would fail: refused, not left to end in "out of memory"
    constexpr std::size_t kRoom = std::size_t{32} << 20;  // [B] to read and check a scenario
    const std::size_t mapped = address_space_in_use(), floor = mapped + kRoom;
    if (a.max_memory < floor)
      throw InputError("command line", "--max-memory",
                       "must be at least " + std::to_string(floor >> 20) + " MiB (the tool maps " +
                           std::to_string(mapped >> 20) + " MiB before it reads the scenario), got " +
                           std::to_string(a.max_memory) + " bytes");
    set_memory_limit(a.max_memory);
  }
  if (a.format != "csv" && a.format != "npy")
    throw InputError("command line", "--format", "\"" + a.format + "\" is not one of \"csv\", \"npy\"");
  Scenario scenario = resolve_scenario(a.scenario, a.overrides);
  Model model(std::move(scenario), a.controller, a.controller.empty() ? "" : "command line");
  const std::filesystem::path dir =
      a.out.empty() ? std::filesystem::path("out") / (model.scenario().name + "-" + model.scenario().controller)
                    : std::filesystem::path(a.out);

  const auto& events = model.scenario().events;
  if (a.format == "npy" && std::any_of(events.begin(), events.end(), [](const Event& e) {
        return e.kind == Event::Kind::add || e.kind == Event::Kind::remove;
      }))
    throw InputError("command line", "--format",
                     "npy holds a fixed set of agents, and the scenario's events add or remove agents: use csv");

  const std::int64_t steps = model.max_steps();
  const std::int64_t every = a.record_every.value_or(auto_record_every(steps));
  if (!a.record_every && !a.quiet)
    std::cout << "recording every " << every << (every == 1 ? " step" : " steps") << " ("
              << steps / every + 1 + (steps % every != 0) << " states of " << steps << " steps; --record-every 1 records every step)\n";

  if (cluster::world().size > 1) return run_across_ranks(a, model, dir, every);

  // every check is done: from here on, files are written
  Simulation sim(std::move(model));
  sim.set_interrupt_flag(&interrupt_requested);
  sim.set_threads(a.threads);
  RunWriter out(sim, dir, every, a.format);
  {
    Progress progress(!a.quiet, out);
    sim.run(nullptr, every, std::ref(progress));
  }
  out.close();
  const Summary summary = sim.summary();
  if (!a.quiet) print_result(summary, dir);
  if (summary.interrupted) {
    std::cout.flush();
    std::exit(128 + interrupt_signal);  // the shell's convention: 130 for SIGINT, 143 for SIGTERM
  }
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "run one scenario and write its outputs");
  cmd->add_option("SCENARIO", args->scenario, "a scenario file, or a built-in name (ftnav scenarios)")
      ->required();
  cmd->add_option("--controller", args->controller,
                  "controller name (ftnav controllers); default: the scenario's");
  cmd->add_option("--out", args->out, "output directory; default: out/<scenario>-<controller>")->check(kNonEmptyPath);
  cmd->add_option("--record-every", args->record_every,
                  "record every K-th step in trajectory.csv and distances.csv (0: none, 1: every step); "
                  "default: the least K that records at most " + std::to_string(kDefaultRecordedStates) +
                      " states besides the first (printed on the first line)");
  cmd->add_option("--format", args->format,
                  "trajectory file: csv (trajectory.csv) or npy (trajectory.npy, trajectory_t.npy)")
      ->default_val("csv");
  cmd->add_option("--threads", args->threads,
                  "threads of the simulation (OpenMP), at most " + std::to_string(kMaxThreads) +
                      "; 0: adaptive, one to all cores, whichever is measured faster (on a busy machine one thread "
                      "can be). Results do not depend on it")
      ->default_val(0);
  cmd->add_option("--max-memory", args->max_memory,
                  "address space the run may use (bytes; 512M, 4G); a scenario that needs more is refused "
                  "before its agents are made. Default: what the machine has")
      ->transform(CLI::AsSizeValue(false));
  cmd->add_flag("--quiet", args->quiet, "no progress line and no result line");
  add_override_options(*cmd, args->overrides);
  cmd->callback([args] { run(*args); });
}

}  // namespace ftnav::cli
