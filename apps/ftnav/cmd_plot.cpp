// ftnav plot RUN_DIR and ftnav view RUN_DIR: the figures and the HTML viewer of a run
// directory. Both are Python (python/ftnav/plot.py, view.py: numpy and matplotlib); this file
// runs `/usr/bin/python3 -m ftnav.plot|ftnav.view ...` with PYTHONPATH set to the package:
// <prefix>/FTNAV_PYTHON_INSTALL_DIR (the interpreter's site directory, cmake/python_install_dir.cmake)
// when installed next to this executable, else the source tree
// (and the build tree's python/ for the compiled _ftnav, which they use when it is there).
// The Python side prints its own one-line errors; its exit code (2 bad input, 1 I/O) is ours.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "ftnav/error.hpp"

#ifndef FTNAV_PYTHON_SOURCE_DIR
#define FTNAV_PYTHON_SOURCE_DIR ""
#endif
#ifndef FTNAV_PYTHON_BUILD_DIR
#define FTNAV_PYTHON_BUILD_DIR ""
#endif
#ifndef FTNAV_PYTHON_INSTALL_DIR
#define FTNAV_PYTHON_INSTALL_DIR "lib/python3/dist-packages"
#endif

extern char** environ;

namespace ftnav::cli {

namespace {

namespace fs = std::filesystem;

struct PlotArgs {
  std::string run_dir, times, formats, out;
  long long max_frames = 0;  // 0: the Python default
  bool gif = false, mp4 = false, quiet = false;
};

// The directories that hold the package ftnav (and _ftnav), joined for PYTHONPATH.
std::string python_path() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / FTNAV_PYTHON_INSTALL_DIR;
    if (fs::exists(installed / "ftnav" / "plot.py", ec)) return installed.string();
  }
  std::string path = FTNAV_PYTHON_BUILD_DIR;
  const std::string source = FTNAV_PYTHON_SOURCE_DIR;
  if (source.empty() || !fs::exists(fs::path(source) / "ftnav" / "plot.py", ec))
    throw IoError("the Python package ftnav (plot.py) was found neither in " +
                  (exe.parent_path().parent_path() / FTNAV_PYTHON_INSTALL_DIR).string() +
                  " nor in the source tree '" + source + "'");
  return path.empty() ? source : path + ":" + source;
}

// Runs `python -m module args...` and returns its exit code (1 if it died from a signal).
int run_python(const std::string& module, const std::vector<std::string>& args) {
  const char* env_python = std::getenv("FTNAV_PYTHON");
  const std::string python = env_python && *env_python ? env_python : "/usr/bin/python3";
  if (access(python.c_str(), X_OK) != 0)
    throw IoError(python + ": not found; `ftnav plot` and `ftnav view` need Python 3 with "
                  "numpy and matplotlib (apt-get install python3-matplotlib)");
  std::string pythonpath = python_path();
  if (const char* old = std::getenv("PYTHONPATH"); old && *old) pythonpath += std::string(":") + old;
  setenv("PYTHONPATH", pythonpath.c_str(), 1);

  std::vector<std::string> argv_s = {python, "-m", module};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::cout.flush();
  pid_t pid = 0;
  if (const int e = posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ); e != 0)
    throw IoError(python + ": cannot start: " + std::string(std::strerror(e)));
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw IoError(python + ": lost track of the process");
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}

// RUN_DIR must exist; what it holds is checked by the Python side.
void check_run_dir(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError("command line", "RUN_DIR",
                     dir + (fs::exists(dir, ec) ? ": not a directory" : ": no such directory"));
}

void finish(int code) {
  if (code != 0) {
    std::cout.flush();
    std::exit(code);  // the Python side has printed the error line
  }
}

}  // namespace

void add_plot_commands(CLI::App& app) {
  auto a = std::make_shared<PlotArgs>();
  CLI::App* plot = app.add_subcommand(
      "plot", "figures of a run directory as PNG and SVG in it: distances with d_c, state "
              "snapshots, B_i(t), speeds (needs python3-matplotlib)");
  plot->add_option("RUN_DIR", a->run_dir, "a directory written by `ftnav run`")->required();
  plot->add_option("--times", a->times, "snapshot times t1,t2,... [s] (default: 4 evenly spread)");
  plot->add_option("--formats", a->formats, "file formats, of png, svg, pdf (default png,svg)");
  plot->add_option("--max-frames", a->max_frames, "recorded frames read at most (default 2000)")
      ->check(CLI::Range(2LL, 1LL << 40));
  plot->add_flag("--quiet", a->quiet, "do not list the files written");
  plot->callback([a] {
    check_run_dir(a->run_dir);
    std::vector<std::string> args = {a->run_dir};
    if (!a->times.empty()) args.insert(args.end(), {"--times", a->times});
    if (!a->formats.empty()) args.insert(args.end(), {"--formats", a->formats});
    if (a->max_frames) args.insert(args.end(), {"--max-frames", std::to_string(a->max_frames)});
    if (a->quiet) args.push_back("--quiet");
    finish(run_python("ftnav.plot", args));
  });

  CLI::App* view = app.add_subcommand(
      "view", "a self-contained HTML page that plays a run (RUN_DIR/view.html), or a GIF/MP4");
  view->add_option("RUN_DIR", a->run_dir, "a directory written by `ftnav run`")->required();
  view->add_option("--out", a->out, "output file (default RUN_DIR/view.html, .gif or .mp4)")->check(kNonEmptyPath);
  view->add_option("--max-frames", a->max_frames, "frames embedded at most (default 3000)")
      ->check(CLI::Range(2LL, 1LL << 40));
  auto* gif = view->add_flag("--gif", a->gif, "write an animated GIF (ffmpeg or Pillow)");
  view->add_flag("--mp4", a->mp4, "write an MP4 (ffmpeg; skipped with a message without it)")
      ->excludes(gif);
  view->add_flag("--quiet", a->quiet, "do not print the file written");
  view->callback([a] {
    check_run_dir(a->run_dir);
    std::vector<std::string> args = {a->run_dir};
    if (!a->out.empty()) args.insert(args.end(), {"--out", a->out});
    if (a->max_frames) args.insert(args.end(), {"--max-frames", std::to_string(a->max_frames)});
    if (a->gif) args.push_back("--gif");
    if (a->mp4) args.push_back("--mp4");
    if (a->quiet) args.push_back("--quiet");
    finish(run_python("ftnav.view", args));
  });
}

}  // namespace ftnav::cli
