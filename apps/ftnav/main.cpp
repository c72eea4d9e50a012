// ftnav: finite-time motion planning of multi-agent systems with collision avoidance.
// Exit codes: 0 the command ran (a run that does not arrive is a result), 2 bad input,
// 1 an I/O error, 3 `ftnav verify` found a violation.
//
// Under mpirun (a build with MPI, mpi/cluster.hpp) every rank runs this same main: `run` splits
// its swarm over the ranks, `suite` and `compare` spread their runs, and only rank 0 prints. An error that every rank
// meets alike (bad input: the command line, a case that does not resolve) ends each with its
// code; any other ends the whole job at once (MPI_Abort), said by the rank that met it.
#include <algorithm>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "cluster.hpp"
#include "commands.hpp"
#include "ftnav/error.hpp"

namespace {

// "error: ..." on stderr and the exit code: on rank 0 only where every rank met the same error
// (`alike`); otherwise on the rank that met it, which then ends every rank
int fail(const std::string& what, int code, bool alike = false) {
  const ftnav::cluster::World& w = ftnav::cluster::world();
  if (w.rank == 0 || (w.size > 1 && !alike))
    std::cerr << "error: " << (w.rank == 0 ? "" : "MPI rank " + std::to_string(w.rank) + ": ") << what << "\n";
  if (w.size > 1 && !alike) ftnav::cluster::abort_all(code);
  ftnav::cluster::stop();
  return code;
}

// the commands that run across MPI ranks; any other under mpirun -np K > 1 is refused
bool spreads_over_ranks(const std::string& command) {
  return command == "suite" || command == "compare" || command == "run";
}

int run_command(int argc, char** argv);

}  // namespace

int main(int argc, char** argv) {
  try {
    ftnav::cluster::start(argc, argv);
  } catch (const ftnav::InputError& e) {
    return fail(e.what(), 2, true);
  } catch (const ftnav::IoError& e) {
    return fail(e.what(), 1, true);  // every rank compared every build: they all know
  }
  const int code = run_command(argc, argv);
  ftnav::cluster::stop();
  return code;
}

namespace {

int run_command(int argc, char** argv) {
  CLI::App app{"ftnav: finite-time motion planning of multi-agent systems with collision "
               "avoidance (Jiang and Han), with checks and alternatives",
               "ftnav"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "ftnav 0.1.0");
  ftnav::cli::add_run_command(app);
  ftnav::cli::add_scenario_commands(app);
  ftnav::cli::add_suite_commands(app);
  ftnav::cli::add_bench_command(app);
  ftnav::cli::add_verify_command(app);
  ftnav::cli::add_plot_commands(app);
  try {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
    if (argc > 1 && argv[1][0] != '-' && std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      // CLI11 says only "A subcommand is required": name the word and the nearest command
      const std::string hint = ftnav::nearest_name(argv[1], names);
      throw ftnav::InputError("command line", argv[1], "not a command" + (hint.empty() ? std::string(" (ftnav --help)")
                                                                                     : " (did you mean \"" + hint + "\"?)"));
    }
    if (const int ranks = ftnav::cluster::world().size; ranks > 1 && argc > 1 && argv[1][0] != '-' &&
                                                        !spreads_over_ranks(argv[1]))
      throw ftnav::InputError("command line", argv[1],
                              "runs as one process, not across " + std::to_string(ranks) +
                                  " MPI ranks (run, suite and compare spread over ranks; docs/scale-out.md)");
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    return fail(std::string("command line: ") + e.what(), 2, true);
  } catch (const ftnav::cli::Exit& e) {
    return e.code;
  } catch (const ftnav::InputError& e) {
    return fail(e.what(), 2, true);  // the command line and the cases: every rank reads them alike
  } catch (const ftnav::IoError& e) {
    return fail(e.what(), 1);
  } catch (const std::filesystem::filesystem_error& e) {
    return fail(e.what(), 1);
  } catch (const std::bad_alloc&) {
    // the stack is unwound: every temporary file was removed on the way (AtomicFile)
    return fail("out of memory (the machine's, or ulimit -v / --max-memory); its temporary files are removed", 1);
  }
  // a result that could not be written (stdout a full disk, a closed pipe) is not a success
  std::cout.flush();
  if (!std::cout) {
    std::cerr << "error: stdout: write failed\n";
    return 1;
  }
  return 0;
}

}  // namespace
