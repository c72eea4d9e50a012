// ftnav: finite-time motion planning of multi-agent systems with collision avoidance.
// Exit codes: 0 the command ran (a run that does not arrive is a result), 2 bad input,
// 1 an I/O error, 3 `ftnav verify` found a violation.
#include <algorithm>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "commands.hpp"
#include "ftnav/error.hpp"

int main(int argc, char** argv) {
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
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "error: command line: " << e.what() << "\n";
    return 2;
  } catch (const ftnav::cli::Exit& e) {
    return e.code;
  } catch (const ftnav::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const ftnav::IoError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    // the stack is unwound: every temporary file was removed on the way (AtomicFile)
    std::cerr << "error: out of memory (the machine's, or ulimit -v / --max-memory); its temporary files are removed\n";
    return 1;
  }
  // a result that could not be written (stdout a full disk, a closed pipe) is not a success
  std::cout.flush();
  if (!std::cout) {
    std::cerr << "error: stdout: write failed\n";
    return 1;
  }
  return 0;
}
