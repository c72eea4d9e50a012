// ftnav bench: agent-steps per second per controller, scenario family (circle-N, random-N,
// rvo2-circle-N), N and thread count, with `--set` as `ftnav run` takes it
// (docs/performance.md). Every result line carries what it ran on (STYLE.md 9).
//
// For each case: the scenario is made and the simulation built (not timed), `warmup` steps are
// taken (not timed: first-touch of the arrays, thread start-up), then `repeats` times `steps`
// steps are timed with a steady clock; the figure is the median of the repeats, in
// agent-steps per second (N x steps / seconds). Beside it, the process CPU time per
// agent-step (median): with one thread it is the work itself and hardly depends on what else
// runs on the machine; with more threads it includes their waiting. Memory per agent is
// given twice:
//   state_bytes: bytes of the arrays the Simulation holds (Simulation::memory_bytes(): its
//     scenario's agents, state, the controller's memory and per-agent scratch, stage buffers,
//     scratch and grids), counted exactly;
//   rss_bytes: growth of the resident set (/proc/self/statm) from before the scenario was made
//     to after the timed steps, with the simulation alive: everything, controller included,
//     but coarse (pages, allocator caches; 0 if the memory was already resident).
#include <sys/utsname.h>
#include <unistd.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "ftnav/builtin.hpp"
#include "ftnav/model.hpp"
#include "ftnav/error.hpp"
#include "ftnav/output.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "ftnav/suite.hpp"

#ifndef FTNAV_VERSION
#define FTNAV_VERSION "unknown"
#endif
#ifndef FTNAV_BUILD_FLAGS
#define FTNAV_BUILD_FLAGS "unknown"
#endif

namespace ftnav::cli {

namespace {

struct BenchArgs {
  std::vector<std::string> controllers = {"lbf-paper", "gradient", "lbf", "orca", "cbf-qp", "apf"};
  std::vector<long> sizes = {1000, 10000, 100000};
  std::vector<int> threads = {0};
  std::vector<std::string> scenarios = {"circle", "random"};
  std::vector<int> dimensions = {2};
  std::vector<long> obstacle_edges = {0};
  long steps = 20, warmup = 3, repeats = 3;
  std::vector<std::string> settings;  // --set KEY=VALUE, as `ftnav run` takes them
  std::string out;
  std::string spatial_order = "auto";  // "auto" (as ftnav run: N >= Simulation::kSpatialOrderMin), "on", "off"
  bool quiet = false;
};

// resident set size now [bytes]
std::size_t resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

// CPU time of the whole process so far [s] (every thread; spinning threads count too)
double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::string compiler() {
#if defined(__clang__)
  return "clang " __clang_version__;
#elif defined(__GNUC__)
  return "gcc " __VERSION__;
#else
  return "unknown";
#endif
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

std::string csv_quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

struct Result {
  std::string scenario;
  int dimension;
  long n;
  std::string controller;
  int threads;
  std::uint64_t seed;
  double median, lo, hi;  ///< agent-steps per second
  double cpu_ns;          ///< CPU time per agent-step, median [ns]
  double state_bytes, rss_bytes;  ///< per agent
  std::string note;
  long edges = 0;         ///< obstacle edges in the world
};

// `edges` obstacle edges added to a 2D scenario: edges / 4 squares of side 1 m on a square
// lattice over the workspace's disk, each kept only where no start or goal comes within 3 m
// (so the scenario stays valid); most agents are then far from every edge, as in a large world
// with a few buildings. Returns the edges placed.
long add_obstacle_edges(Scenario& s, long edges) {
  if (edges <= 0 || s.dimension != 2) return 0;
  const long squares = edges / 4;
  // a lattice fine enough to hold them all in the disk, filled row by row
  double spacing = std::sqrt(3.14159265358979 * s.R * s.R / static_cast<double>(squares));
  long placed = 0;
  for (; placed < squares && spacing > 2.0; spacing *= 0.9) {
    s.obstacles.clear();
    placed = 0;
    for (double y = -s.R + 0.5 * spacing; y < s.R && placed < squares; y += spacing)
      for (double x = -s.R + 0.5 * spacing; x < s.R && placed < squares; x += spacing) {
        if (std::hypot(x, y) > s.R - 5.0) continue;
        bool clear = true;
        for (const auto* set : {&s.start, &s.goal})
          for (std::size_t i = 0; i < s.N() && clear; ++i)
            clear = ((*set)[2 * i] - x) * ((*set)[2 * i] - x) + ((*set)[2 * i + 1] - y) * ((*set)[2 * i + 1] - y) > 9.0;
        if (!clear) continue;
        s.obstacles.push_back(
            {Obstacle::Shape::polygon, {x - 0.5, y - 0.5, x + 0.5, y - 0.5, x + 0.5, y + 0.5, x - 0.5, y + 0.5}, 0.0, "bench"});
        ++placed;
      }
  }
  return 4 * placed;
}

Result run_case(const BenchArgs& a, const std::string& family, int dim, long n, const std::string& controller,
                int threads, long edges) {
  const std::size_t rss0 = resident_bytes();
  const std::string name = family + "-" + std::to_string(n);
  Overrides o;
  o.settings = {"dimension=" + std::to_string(dim)};
  o.settings.insert(o.settings.end(), a.settings.begin(), a.settings.end());
  Scenario scenario = resolve_scenario(name, o);
  // long enough never to stop at t_end during the timed steps (the bench's own run length)
  scenario.params.t_end = scenario.params.dt * static_cast<double>(a.warmup + a.steps * a.repeats + 10);
  const std::uint64_t seed = scenario.seed;
  const long placed = add_obstacle_edges(scenario, edges);
  Simulation sim(Model(std::move(scenario), controller, "command line"));
  sim.set_threads(threads);
  sim.set_spatial_order(a.spatial_order == "on" ||
                        (a.spatial_order == "auto" && static_cast<std::size_t>(n) >= Simulation::kSpatialOrderMin));
  Result r{family + "-N", dim, n, controller, threads, seed, 0, 0, 0, 0, 0, 0, ""};
  r.edges = placed;
  for (long k = 0; k < a.warmup && sim.step(); ++k) {
  }
  std::vector<double> rates, cpu_ns;
  for (long rep = 0; rep < a.repeats && !sim.stopped(); ++rep) {
    const std::int64_t k0 = sim.state().steps;
    const double c0 = process_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    for (long k = 0; k < a.steps && sim.step(); ++k) {
    }
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double taken = static_cast<double>(sim.state().steps - k0);
    const double cpu = process_cpu_seconds() - c0;
    if (taken > 0 && sec > 0) {
      rates.push_back(static_cast<double>(n) * taken / sec);
      cpu_ns.push_back(1e9 * cpu / (static_cast<double>(n) * taken));
    }
  }
  if (sim.stopped()) r.note = "stopped: " + sim.summary().stop_reason;
  if (!rates.empty()) {
    r.median = median_of(rates);
    r.lo = *std::min_element(rates.begin(), rates.end());
    r.hi = *std::max_element(rates.begin(), rates.end());
    r.cpu_ns = median_of(cpu_ns);
  }
  r.state_bytes = static_cast<double>(sim.memory_bytes()) / static_cast<double>(n);
  const std::size_t rss1 = resident_bytes();
  r.rss_bytes = rss1 > rss0 ? static_cast<double>(rss1 - rss0) / static_cast<double>(n) : 0.0;
  return r;
}

void bench(const BenchArgs& a) {
  if (a.steps < 1) throw InputError("command line", "--steps", "must be >= 1");
  if (a.warmup < 0) throw InputError("command line", "--warmup", "must be >= 0");
  if (a.repeats < 1) throw InputError("command line", "--repeats", "must be >= 1");
  for (long n : a.sizes)
    if (n < 2 || n > 100000000) throw InputError("command line", "--sizes", "each N must be in [2, 1e8]");
  for (int t : a.threads)
    if (t < 0 || t > kMaxThreads)
      throw InputError("command line", "--threads", "each must be in [1, " + std::to_string(kMaxThreads) + "] (0: adaptive)");
  for (int d : a.dimensions)
    if (d != 2 && d != 3) throw InputError("command line", "--dimensions", "must be 2 or 3");
  for (const auto& s : a.scenarios)
    if (s != "circle" && s != "random" && s != "rvo2-circle")
      throw InputError("command line", "--scenarios",
                       "\"" + s + "\" is not one of \"circle\", \"random\", \"rvo2-circle\"");
  Overrides given;  // --set, for every case
  given.settings = a.settings;
  // every controller and setting checked before the first case is timed
  for (const auto& family : a.scenarios) {
    const Scenario probe = resolve_scenario(family + "-4", given);
    for (const auto& c : a.controllers) (void)Model(probe, c, "command line");
  }

  utsname u{};
  uname(&u);
  const std::string version = FTNAV_VERSION, flags = FTNAV_BUILD_FLAGS, comp = compiler();
  const std::string host = std::string(u.nodename) + " " + u.sysname + " " + u.release + " " + u.machine;
  const std::string cpu = cpu_model() + ", " + std::to_string(std::thread::hardware_concurrency()) + " cpus";
  if (!a.quiet) {
    std::cout << "# ftnav " << version << ", " << comp << ", flags: " << flags << "\n# " << host << "; " << cpu
              << "\n# warm-up " << a.warmup << " steps, then the median of " << a.repeats << " x " << a.steps
              << " steps\n";
    std::printf("%-13s %3s %9s %6s %-10s %7s %14s %14s %12s %12s %11s %9s\n", "scenario", "dim", "N", "edges",
                "controller",
                "threads", "agent-steps/s", "(min..max)", "ns/agent-st", "cpu ns/a-st", "state B/ag", "rss B/ag");
  }
  const std::string settings = describe(given);  // the --set of every case, in the CSV: what work each row is
  std::ostringstream csv;
  csv << "version,compiler,flags,host,cpu,scenario,dimension,N,obstacle_edges,controller,threads,seed,warmup,steps,"
         "repeats,"
         "agent_steps_per_second,min,max,ns_per_agent_step,cpu_ns_per_agent_step,state_bytes_per_agent,"
         "rss_bytes_per_agent,note,settings\n";
  for (int dim : a.dimensions)
    for (const auto& family : a.scenarios)
      for (long n : a.sizes)
        for (const auto& controller : a.controllers)
          for (int threads : a.threads)
            for (long edges : a.obstacle_edges) {
            const Result r = run_case(a, family, dim, n, controller, threads, edges);
            const double ns = r.median > 0 ? 1e9 / r.median : 0.0;
            if (!a.quiet) {
              std::printf("%-13s %3d %9ld %6ld %-10s %7d %14.4g %6.3g..%-6.3g %12.1f %12.1f %11.0f %9.0f %s\n",
                          r.scenario.c_str(), r.dimension, r.n, r.edges, r.controller.c_str(), r.threads, r.median,
                          r.lo, r.hi, ns, r.cpu_ns, r.state_bytes, r.rss_bytes, r.note.c_str());
              std::fflush(stdout);
            }
            csv << csv_quoted(version) << ',' << csv_quoted(comp) << ',' << csv_quoted(flags) << ','
                << csv_quoted(host) << ',' << csv_quoted(cpu) << ',' << r.scenario << ',' << r.dimension << ','
                << r.n << ',' << r.edges << ',' << r.controller << ',' << r.threads << ',' << r.seed << ',' << a.warmup << ','
                << a.steps << ',' << a.repeats << ',' << format_number(r.median) << ',' << format_number(r.lo)
                << ',' << format_number(r.hi) << ',' << format_number(ns) << ','
                << format_number(r.cpu_ns) << ',' << format_number(r.state_bytes) << ',' << format_number(r.rss_bytes) << ','
                << csv_quoted(r.note) << ',' << csv_quoted(settings) << '\n';
          }
  if (!a.out.empty()) {
    AtomicFile f(a.out);
    f.stream() << csv.str();
    f.commit();
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto a = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "agent-steps per second per controller on circle-N, random-N and rvo2-circle-N (docs/performance.md)");
  cmd->add_option("--controllers", a->controllers, "controllers, comma-separated")->delimiter(',')
      ->default_str("lbf-paper,gradient,lbf,orca,cbf-qp,apf");
  cmd->add_option("--sizes", a->sizes, "agent counts N, comma-separated")->delimiter(',')
      ->default_str("1000,10000,100000");
  cmd->add_option("--threads", a->threads, "thread counts, comma-separated; 0: adaptive (as ftnav run's default)")->delimiter(',')
      ->default_str("0");
  cmd->add_option("--scenarios", a->scenarios,
                  "families: circle (circle-N), random (random-N, seed 1), rvo2-circle (RVO2's Circle at N "
                  "agents, its parameters)")
      ->delimiter(',')
      ->default_str("circle,random");
  cmd->add_option("--dimensions", a->dimensions, "2 and/or 3, comma-separated")->delimiter(',')
      ->default_str("2");
  cmd->add_option("--obstacle-edges", a->obstacle_edges,
                  "obstacle edges added (2D: squares of 1 m on a lattice away from agents), comma-separated")
      ->delimiter(',')
      ->default_str("0");
  cmd->add_option("--set", a->settings,
                  "KEY=VALUE: set a scenario field or controller option of every case, as `ftnav run --set`; "
                  "repeatable")
      ->type_name("KEY=VALUE");
  cmd->add_option("--steps", a->steps, "timed steps per repeat")->default_val(20);
  cmd->add_option("--warmup", a->warmup, "untimed steps before the first repeat")->default_val(3);
  cmd->add_option("--repeats", a->repeats, "repeats; the median is reported")->default_val(3);
  cmd->add_option("--spatial-order", a->spatial_order,
                  "agents kept in spatial order while stepping (Simulation::set_spatial_order): auto (as ftnav "
                  "run: from 20000 agents), on, off")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->default_str("auto");
  cmd->add_option("--out", a->out, "also write the results as CSV to this file")->check(kNonEmptyPath);
  cmd->add_flag("--quiet", a->quiet, "no table on stdout");
  cmd->callback([a] { bench(*a); });
}

}  // namespace ftnav::cli
