// ftnav verify RUN_DIR: the independent check of a recorded run (include/ftnav/verify.hpp).
// Exit 0 when every promise is kept, 3 when one the controller makes is broken (verify.hpp,
// docs/outputs.md: the record, the summary, safety, B, workspace, divergence), 2 when the
// directory is not a finished run: no run.json (killed or failed before its end), or a file
// that does not match it (run_dir.hpp).
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "ftnav/verify.hpp"

namespace ftnav::cli {

namespace {
struct VerifyArgs {
  std::string dir;
  std::size_t worst = 5;
};
}  // namespace

void add_verify_command(CLI::App& app) {
  auto a = std::make_shared<VerifyArgs>();
  CLI::App* v = app.add_subcommand(
      "verify", "check a recorded run against its controller's promises: the time sequence and every "
                "number, distances against d_c in and between frames, B recomputed and where it grew, the "
                "workspace, divergence, summary.json; dB/dt against the rate -k1 ||grad B||^(alpha+1)");
  v->add_option("RUN_DIR", a->dir, "a directory written by `ftnav run` (with trajectory.csv and its run.json)")->required();
  v->add_option("--worst", a->worst, "how many of the worst cases to list per check")->capture_default_str();
  v->callback([a] {
    const VerifyReport r = verify_run(a->dir, a->worst);
    std::cout << format_report(r);
    if (!r.passed()) throw Exit{3};
  });
}

}  // namespace ftnav::cli
