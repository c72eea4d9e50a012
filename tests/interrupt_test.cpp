// Faults during `ftnav run`:
//  - SIGINT / SIGTERM: the run stops after the current step, writes what was recorded and
//    summary.json with "interrupted": true, and exits 130 / 143 (apps/ftnav/cmd_run.cpp);
//  - an output directory that cannot be made, is not writable or is full: exit 1, one line
//    naming the path, and no file left behind half-written (AtomicFile, src/output.cpp).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_test_util.hpp"

namespace ftnav::test {
namespace {

using nlohmann::json;

// A run that takes far longer than any test: 200 agents, 10^8 steps of 1 ms, too slow to
// arrive (k1 = 10^-3 m/s).
const char* kLongRun = "circle-200";

// Starts `ftnav run kLongRun --out out/run` in dir.work() as a child process, its output in
// capture/. Returns the child's pid.
pid_t start_long_run(const TempDir& dir) {
  const std::string work = dir.work().string();
  const std::string out = (dir.root() / "capture/stdout").string(), err = (dir.root() / "capture/stderr").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(work.c_str()) != 0) ::_exit(126);
    std::FILE* o = std::freopen(out.c_str(), "w", stdout);
    std::FILE* e = std::freopen(err.c_str(), "w", stderr);
    if (!o || !e) ::_exit(126);
    ::execl(FTNAV_EXE, FTNAV_EXE, "run", kLongRun, "--set", "k1=0.001", "--t-end", "100000", "--threads", "1", "--out",
            "out/run", "--record-every", "50", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

// Whether `dir` holds a temporary file of `name` (AtomicFile: `.<name>.<pid>.<n>.tmp`).
bool has_temporary_of(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string f = e.path().filename().string();
    if (f.rfind("." + name + ".", 0) == 0 && f.size() > 4 && f.substr(f.size() - 4) == ".tmp") return true;
  }
  return false;
}

// Waits until the run loop has started: the recorder's temporary file exists (the signal
// handlers are installed before it is made). Gives up after 60 s.
bool wait_for_run_loop(const TempDir& dir, pid_t pid) {
  for (int i = 0; i < 6000; ++i) {
    if (has_temporary_of(dir.work() / "out/run", "trajectory.csv")) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let it take some steps
      return true;
    }
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;  // it ended on its own
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

int exit_code_of(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -1;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 1000 + WTERMSIG(status) : -1;  // killed: not the clean exit
}

// The files after an interrupted run: complete, consistent with each other, none temporary.
void expect_interrupted_outputs(const TempDir& dir) {
  const fs::path run = dir.work() / "out/run";
  for (const auto& e : fs::directory_iterator(run))
    EXPECT_NE(e.path().filename().string().front(), '.') << "left behind: " << e.path();
  ASSERT_TRUE(fs::exists(run / "scenario.json"));
  ASSERT_TRUE(fs::exists(run / "summary.json"));
  EXPECT_TRUE(fs::exists(run / "run.json"));  // an interrupted run is a finished one, sealed
  const json summary = json::parse(read_text(run / "summary.json"));
  EXPECT_EQ(summary["interrupted"], true);
  EXPECT_EQ(summary["stop_reason"], "interrupted");
  EXPECT_EQ(summary["all_arrived"], false);
  const double t_final = summary["t_final"].get<double>();
  EXPECT_GT(t_final, 0.0);
  EXPECT_LT(t_final, 100000.0);
  EXPECT_DOUBLE_EQ(t_final, summary["steps"].get<double>() * summary["dt"].get<double>());

  // trajectory.csv ends with the state reached: 200 rows at t_final, the last one agent 199
  const std::string csv = read_text(run / "trajectory.csv");
  ASSERT_GT(csv.size(), 1u);
  const std::size_t last_begin = csv.rfind('\n', csv.size() - 2) + 1;
  const std::string last = csv.substr(last_begin);
  EXPECT_EQ(std::stod(last.substr(0, last.find(','))), t_final) << last;
  EXPECT_EQ(last.substr(last.find(',') + 1, 4), "199,") << last;
  const std::string distances = read_text(run / "distances.csv");
  const std::size_t d_begin = distances.rfind('\n', distances.size() - 2) + 1;
  EXPECT_EQ(std::stod(distances.substr(d_begin, distances.find(',', d_begin) - d_begin)), t_final);
}

TEST(Interrupt, SigintWritesWhatWasRecordedAndExits130) {
  TempDir dir("interrupt");
  const pid_t pid = start_long_run(dir);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_run_loop(dir, pid)) << read_text(dir.root() / "capture/stderr");
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  EXPECT_EQ(exit_code_of(pid), 130) << read_text(dir.root() / "capture/stderr");
  expect_interrupted_outputs(dir);
  EXPECT_NE(read_text(dir.root() / "capture/stdout").find(", INTERRUPTED at t = "), std::string::npos);
}

TEST(Interrupt, SigtermWritesWhatWasRecordedAndExits143) {
  TempDir dir("interrupt");
  const pid_t pid = start_long_run(dir);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_run_loop(dir, pid)) << read_text(dir.root() / "capture/stderr");
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  EXPECT_EQ(exit_code_of(pid), 143) << read_text(dir.root() / "capture/stderr");
  expect_interrupted_outputs(dir);
}

// Issue 16, item 5: a signal as soon as the run directory is being set up (scenario.json's
// temporary or scenario.json itself there, before the run loop). The handlers are installed
// before the first write and the flag is read before the first step: an interrupted run,
// complete and sealed (run.json), and no temporary left.
TEST(Interrupt, SignalWhileScenarioJsonIsWrittenGivesAnInterruptedRun) {
  for (int sig : {SIGINT, SIGTERM}) {
    TempDir dir("interrupt-early");
    const pid_t pid = start_long_run(dir);
    ASSERT_GT(pid, 0);
    const fs::path run = dir.work() / "out/run";
    bool seen = false;
    for (int i = 0; i < 20000000 && !seen; ++i) {  // no sleep: the window is short
      seen = has_temporary_of(run, "scenario.json") || fs::exists(run / "scenario.json");
      if (i % 1000 == 999 && ::waitpid(pid, nullptr, WNOHANG) == pid) FAIL() << "the run ended on its own";
    }
    ASSERT_TRUE(seen);
    ASSERT_EQ(::kill(pid, sig), 0);
    EXPECT_EQ(exit_code_of(pid), 128 + sig) << read_text(dir.root() / "capture/stderr");
    for (const auto& e : fs::directory_iterator(run))
      EXPECT_NE(e.path().filename().string().front(), '.') << "left behind: " << e.path();
    ASSERT_TRUE(fs::exists(run / "summary.json"));
    const json summary = json::parse(read_text(run / "summary.json"));
    EXPECT_EQ(summary["interrupted"], true);
    EXPECT_TRUE(fs::exists(run / "run.json"));
    const CliResult v = dir.ftnav("verify out/run");
    EXPECT_NE(v.exit_code, 2) << v.out << v.err;  // a finished run that verify reads
  }
}

// A second signal stops the tool at once, and still leaves no temporary file (the handler
// removes them). Before: SA_RESETHAND let the second signal kill the tool, its temporaries
// (.trajectory.csv.tmp, .distances.csv.tmp) left behind.
TEST(Interrupt, SecondSignalStopsAtOnceWithoutTemporaries) {
  TempDir dir("interrupt-twice");
  const pid_t pid = start_long_run(dir);
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_run_loop(dir, pid)) << read_text(dir.root() / "capture/stderr");
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  EXPECT_EQ(exit_code_of(pid), 130) << read_text(dir.root() / "capture/stderr");
  for (const auto& e : fs::directory_iterator(dir.work() / "out/run"))
    EXPECT_NE(e.path().filename().string().front(), '.') << "left behind: " << e.path();
}

TEST(Interrupt, RunToTheEndIsNotInterrupted) {
  // the same fields on a run nobody stopped, so the checks above can tell the difference
  TempDir dir("interrupt");
  ASSERT_EQ(dir.ftnav("run circle-4 --t-end 0.01 --quiet --out out/run").exit_code, 0);
  const json summary = json::parse(read_text(dir.work() / "out/run/summary.json"));
  EXPECT_EQ(summary["interrupted"], false);
  EXPECT_EQ(summary["stop_reason"], "t_end");
}

// --- output faults -------------------------------------------------------------------------

// The run directory's entries, sorted.
std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

void expect_io_error(const CliResult& r, const std::string& path_in_message) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("error: " + path_in_message, 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(OutputFaults, OutUnderARegularFile) {
  TempDir dir("faults");
  write_text(dir.work() / "file", "x");
  const CliResult r = dir.ftnav("run circle-4 --t-end 0.01 --quiet --out file/run");
  expect_io_error(r, "file/run: cannot create directory: Not a directory");
  EXPECT_EQ(read_text(dir.work() / "file"), "x");
  EXPECT_EQ(entries(dir.work()), std::vector<std::string>{"file"});
}

TEST(OutputFaults, OutIsADevice) {
  TempDir dir("faults");
  const CliResult r = dir.ftnav("run circle-4 --t-end 0.01 --quiet --out /dev/full");
  expect_io_error(r, "/dev/full: cannot create directory: ");
}

TEST(OutputFaults, ReadOnlyDirectory) {
  // as root, permissions do not stop a write: the tool then runs as nobody (setpriv)
  TempDir dir("faults");
  fs::create_directories(dir.work() / "ro/run");
  fs::permissions(dir.work() / "ro", fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                         fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  fs::permissions(dir.work() / "ro/run", fs::status(dir.work() / "ro").permissions());
  std::string prefix;
  if (::geteuid() == 0) {
    if (std::system("command -v setpriv >/dev/null 2>&1") != 0) GTEST_SKIP() << "root without setpriv";
    prefix = "setpriv --reuid=65534 --regid=65534 --clear-groups";
  }
  // an existing read-only run directory, and a new one inside a read-only directory
  CliResult r = dir.ftnav("run circle-4 --t-end 0.01 --quiet --out ro/run", prefix);
  expect_io_error(r, "ro/run/.ftnav.lock: cannot open the lock file: Permission denied");
  EXPECT_TRUE(fs::is_empty(dir.work() / "ro/run"));
  r = dir.ftnav("run circle-4 --t-end 0.01 --quiet --out ro/new", prefix);
  expect_io_error(r, "ro/new: cannot create directory: Permission denied");
  EXPECT_EQ(entries(dir.work() / "ro"), std::vector<std::string>{"run"});
  fs::permissions(dir.work() / "ro", fs::perms::owner_all);  // so that TempDir can remove it
}

// A full disk, imitated: a temporary file of AtomicFile is a link to /dev/full, where every
// write fails with ENOSPC. Nothing may appear under the file's own name. The temporary's name
// holds the tool's pid and the number of AtomicFiles made before it in the process
// (`.<name>.<pid>.<n>.tmp`): a shell makes the link with its own pid ($$) and then execs the
// tool, which keeps it. `n`: scenario.json 0, trajectory.csv 1, distances.csv 2, scenario.json
// again 3, summary.json 4, run.json 5.
CliResult run_with_full(const TempDir& dir, const std::string& file, int n) {
  fs::create_directories(dir.work() / "out");
  const std::string link = "out/." + file + ".$$." + std::to_string(n) + ".tmp";
  return dir.ftnav("run circle-4 --t-end 0.01 --quiet --out out",
                   "sh -c " + shell_quote("ln -s /dev/full " + link + " && exec \"$0\" \"$@\""));
}

// the message names the temporary, whose pid part the test does not know
void expect_full_disk_error(const CliResult& r, const std::string& file, int n) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const std::string head = "error: out/." + file + ".", tail = "." + std::to_string(n) + ".tmp: write failed (disk full?)\n";
  EXPECT_EQ(r.err.rfind(head, 0), 0u) << r.err;
  EXPECT_TRUE(r.err.size() > tail.size() && r.err.substr(r.err.size() - tail.size()) == tail) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(OutputFaults, AFullDiskStopsALongRunAtOnceNotAtItsEnd) {
  // agents too slow to arrive (k1 = 1e-3) over t_end = 1e5 s: 1e8 steps. The write error used
  // to be seen only when the files were closed, at the end; now the first frame that cannot be
  // written stops the run (this test would otherwise outlast its timeout)
  TempDir dir("faults");
  fs::create_directories(dir.work() / "out");
  const std::string link = "out/.trajectory.csv.$$.1.tmp";
  const CliResult r = dir.ftnav("run circle-4 --t-end 100000 --set k1=0.001 --quiet --out out",
                                "sh -c " + shell_quote("ln -s /dev/full " + link + " && exec \"$0\" \"$@\""));
  expect_full_disk_error(r, "trajectory.csv", 1);
  EXPECT_FALSE(fs::exists(dir.work() / "out/summary.json"));
}

TEST(OutputFaults, AStdoutThatCannotBeWrittenIsAnError) {
  TempDir dir("faults");
  const CliResult r = dir.ftnav("scenarios", "sh -c " + shell_quote("exec \"$0\" \"$@\" >/dev/full"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err, "error: stdout: write failed\n");
}

TEST(OutputFaults, FullDiskAtScenarioJson) {
  TempDir dir("faults");
  const CliResult r = run_with_full(dir, "scenario.json", 0);
  expect_full_disk_error(r, "scenario.json", 0);
  EXPECT_TRUE(fs::is_empty(dir.work() / "out"));  // the link itself is removed with the temporary
}

TEST(OutputFaults, FullDiskAtTrajectory) {
  TempDir dir("faults");
  const CliResult r = run_with_full(dir, "trajectory.csv", 1);
  expect_full_disk_error(r, "trajectory.csv", 1);
  // scenario.json was complete before the run; no trajectory, distances or summary appear
  EXPECT_EQ(entries(dir.work() / "out"), std::vector<std::string>{"scenario.json"});
  EXPECT_NO_THROW((void)json::parse(read_text(dir.work() / "out/scenario.json")));
}

TEST(OutputFaults, FullDiskAtSummary) {
  TempDir dir("faults");
  const CliResult r = run_with_full(dir, "summary.json", 4);
  expect_full_disk_error(r, "summary.json", 4);
  // no run.json: the directory is not a finished run, and verify says so
  EXPECT_EQ(entries(dir.work() / "out"),
            (std::vector<std::string>{"distances.csv", "scenario.json", "trajectory.csv"}));
  const CliResult v = dir.ftnav("verify out");
  EXPECT_EQ(v.exit_code, 2) << v.err;
  EXPECT_EQ(v.err.rfind("error: out/run.json: missing", 0), 0u) << v.err;
}

TEST(OutputFaults, FullDiskAtManifest) {
  TempDir dir("faults");
  const CliResult r = run_with_full(dir, "run.json", 5);
  expect_full_disk_error(r, "run.json", 5);
  EXPECT_EQ(entries(dir.work() / "out"),
            (std::vector<std::string>{"distances.csv", "scenario.json", "summary.json", "trajectory.csv"}));
}

}  // namespace
}  // namespace ftnav::test
