// The run directory as a whole (include/ftnav/run_dir.hpp, src/run_writer.cpp; issue 16,
// items 1 and 2):
//  - temporary names are unique per process and file, and a run holds the directory's lock:
//    a second run into it exits 1 with one line naming the directory and the holder's pid,
//    so two runs never mix their rows;
//  - run.json, written last, lists every file with its size and SHA-256 (our own SHA-256,
//    src/sha256.cpp, checked against the FIPS 180-2 vectors); a rerun removes the old one
//    first; `ftnav verify` refuses (exit 2, naming the file) a directory without one, with a
//    file that differs from it, or with a file it does not list;
//  - the data files stay byte-identical across reruns and thread counts (only run.json's
//    run id and summary.json's wall-clock fields differ).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <set>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_test_util.hpp"
#include "ftnav/error.hpp"
#include "ftnav/output.hpp"
#include "ftnav/run_dir.hpp"
#include "ftnav/run_writer.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/simulation.hpp"
#include "sha256.hpp"

namespace ftnav::test {
namespace {

using nlohmann::json;

const std::string kBase = std::string(FTNAV_SOURCE_DIR) + "/scenarios/examples/crossing-2d.json";

TEST(Sha256, Fips180_2Vectors) {
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

// Lengths around the padding's boundaries (55, 56, 63, 64 bytes mod 64), fed in pieces of
// every size, against coreutils' sha256sum.
TEST(Sha256, PaddingBoundariesAndPiecesAgreeWithSha256sum) {
  TempDir dir("sha");
  for (std::size_t n : {1u, 55u, 56u, 57u, 63u, 64u, 65u, 119u, 120u, 128u, 1000u}) {
    std::string data(n, '\0');
    for (std::size_t i = 0; i < n; ++i) data[i] = static_cast<char>((i * 131 + 7) & 0xff);
    const fs::path file = dir.work() / "data";
    write_text(file, data);
    const std::string cmd = "sha256sum " + shell_quote(file.string()) + " > " + shell_quote((dir.root() / "sum").string());
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    const std::string expected = read_text(dir.root() / "sum").substr(0, 64);
    EXPECT_EQ(sha256_hex(data), expected) << n;
    for (std::size_t piece : {1u, 3u, 63u, 64u, 65u}) {
      Sha256 h;
      for (std::size_t i = 0; i < n; i += piece) h.update(data.data() + i, std::min(piece, n - i));
      EXPECT_EQ(h.hex_digest(), expected) << n << " in pieces of " << piece;
    }
    std::uintmax_t bytes = 0;
    EXPECT_EQ(sha256_file(file, bytes), expected);
    EXPECT_EQ(bytes, n);
  }
}

// Before: both writers of one name wrote `.<name>.tmp`, the second truncating the first's.
TEST(AtomicFileNames, TwoWritersOfOneNameHaveTheirOwnTemporaries) {
  TempDir dir("names");
  const fs::path target = dir.work() / "data.txt";
  AtomicFile a(target), b(target);
  EXPECT_NE(a.temporary_path(), b.temporary_path());
  EXPECT_NE(a.temporary_path().filename().string().find("." + std::to_string(::getpid()) + "."), std::string::npos);
  a.stream() << "first\n";
  b.stream() << "second\n";
  a.commit();
  EXPECT_EQ(read_text(target), "first\n");
  b.commit();
  EXPECT_EQ(read_text(target), "second\n");
}

TEST(RunDirLockTest, ASecondHolderIsRefusedWithThePid) {
  TempDir dir("lock");
  {
    RunDirLock first(dir.work());
    EXPECT_TRUE(fs::exists(dir.work() / kLockName));
    try {
      RunDirLock second(dir.work());
      ADD_FAILURE() << "a second lock was given";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()), dir.work().string() + ": in use by another run (pid " +
                                           std::to_string(::getpid()) + "); wait for it to end or give another --out");
    }
  }
  EXPECT_FALSE(fs::exists(dir.work() / kLockName));  // removed with the lock
  EXPECT_NO_THROW(RunDirLock again(dir.work()));
}

// Starts `ftnav run ARGS...` in dir.work() as a child process (output to capture/).
pid_t start_run(const TempDir& dir, std::vector<std::string> args) {
  const std::string work = dir.work().string(), err = (dir.root() / "capture/bg-stderr").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(work.c_str()) != 0 || !std::freopen("/dev/null", "w", stdout) || !std::freopen(err.c_str(), "w", stderr))
      ::_exit(126);
    std::vector<char*> argv = {const_cast<char*>(FTNAV_EXE), const_cast<char*>("run")};
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(FTNAV_EXE, argv.data());
    ::_exit(127);
  }
  return pid;
}

// a run that outlasts any test (tests/interrupt_test.cpp's), recorded into out/run
pid_t start_long_run(const TempDir& dir) {
  return start_run(dir, {"circle-200", "--set", "k1=0.001", "--t-end", "100000", "--threads", "1", "--out", "out/run",
                         "--record-every", "50", "--quiet"});
}

// until the long run's trajectory exists as a temporary: its loop has started
bool wait_for_trajectory_temporary(const fs::path& run, pid_t pid) {
  for (int i = 0; i < 6000; ++i) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run, ec))
      if (e.path().filename().string().rfind(".trajectory.csv.", 0) == 0) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

int wait_exit(pid_t pid) {
  int status = 0;
  if (::waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
}

// Item 1: while one run writes out/run, a second is refused at once and touches nothing.
TEST(RunDirectory, ASecondRunIntoABusyDirectoryExits1NamingTheHolder) {
  TempDir dir("busy");
  const pid_t first = start_long_run(dir);
  ASSERT_GT(first, 0);
  ASSERT_TRUE(wait_for_trajectory_temporary(dir.work() / "out/run", first));
  const CliResult r = dir.ftnav("run " + shell_quote(kBase) + " --t-end 20 --out out/run --quiet --set k1=20");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err, "error: out/run: in use by another run (pid " + std::to_string(first) +
                       "); wait for it to end or give another --out\n");
  ::kill(first, SIGINT);
  EXPECT_EQ(wait_exit(first), 130);
  // the first run's directory is whole: its own scenario (circle-200), verified
  const json scenario = json::parse(read_text(dir.work() / "out/run/scenario.json"));
  EXPECT_EQ(scenario["name"], "circle-200");
  EXPECT_FALSE(fs::exists(dir.work() / "out/run" / kLockName));
  EXPECT_TRUE(fs::exists(dir.work() / "out/run/run.json"));
}

// The reproduction: two runs started together into one --out. However they overlap,
// the directory ends up as one of the two runs, byte for byte, and verify accepts it.
TEST(RunDirectory, TwoRunsAtOnceNeverMix) {
  TempDir dir("race");
  for (const char* k1 : {"10", "20"}) {
    const CliResult r = dir.ftnav("run " + shell_quote(kBase) + " --t-end 20 --threads 1 --quiet --out alone-" + k1 +
                                  " --set k1=" + k1);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (int round = 0; round < 3; ++round) {
    fs::remove_all(dir.work() / "o");
    std::vector<pid_t> pids;
    for (const char* k1 : {"10", "20"})
      pids.push_back(start_run(dir, {kBase, "--t-end", "20", "--threads", "1", "--out", "o", "--quiet", "--set",
                                     std::string("k1=") + k1}));
    int succeeded = 0;
    for (pid_t p : pids) {
      const int code = wait_exit(p);
      EXPECT_TRUE(code == 0 || code == 1) << code;  // 1: refused by the other's lock
      succeeded += code == 0;
    }
    EXPECT_GE(succeeded, 1);
    const std::string traj = read_text(dir.work() / "o/trajectory.csv");
    const bool is10 = traj == read_text(dir.work() / "alone-10/trajectory.csv");
    const bool is20 = traj == read_text(dir.work() / "alone-20/trajectory.csv");
    EXPECT_TRUE(is10 || is20) << "round " << round << ": trajectory.csv is neither run's";
    const std::string which = is10 ? "alone-10" : "alone-20";
    for (const char* f : {"scenario.json", "distances.csv"})
      EXPECT_EQ(read_text(dir.work() / "o" / f), read_text(dir.work() / which / f)) << f;
    // verify reads it as the run it is (its verdict on the scenario is that of the run alone)
    const CliResult v = dir.ftnav("verify o"), alone = dir.ftnav("verify " + which);
    EXPECT_NE(alone.exit_code, 2) << alone.err;
    EXPECT_EQ(v.exit_code, alone.exit_code) << v.out << v.err;
    for (const auto& e : fs::directory_iterator(dir.work() / "o"))
      EXPECT_NE(e.path().filename().string().front(), '.') << "left behind: " << e.path();
  }
}

// Item 2: run.json lists every file of the run with its size and SHA-256, in writing order.
TEST(RunDirectory, ManifestListsEveryFile) {
  TempDir dir("manifest");
  ASSERT_EQ(dir.ftnav("run " + shell_quote(kBase) + " --t-end 2 --quiet --out run").exit_code, 0);
  const auto m = nlohmann::ordered_json::parse(read_text(dir.work() / "run/run.json"));  // file order
  EXPECT_EQ(m["run_id"].get<std::string>().size(), 32u);
  std::vector<std::string> names;
  for (const auto& [name, entry] : m["files"].items()) {
    names.push_back(name);
    std::uintmax_t bytes = 0;
    EXPECT_EQ(entry["sha256"], sha256_file(dir.work() / "run" / name, bytes)) << name;
    EXPECT_EQ(entry["size"], bytes) << name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"scenario.json", "trajectory.csv", "distances.csv", "summary.json"}));
  // npy: its two arrays instead of trajectory.csv
  ASSERT_EQ(dir.ftnav("run " + shell_quote(kBase) + " --t-end 2 --quiet --format npy --out npy").exit_code, 0);
  const auto n = nlohmann::ordered_json::parse(read_text(dir.work() / "npy/run.json"));
  names.clear();
  for (const auto& [name, entry] : n["files"].items()) names.push_back(name);
  EXPECT_EQ(names, (std::vector<std::string>{"scenario.json", "trajectory.npy", "trajectory_t.npy", "distances.csv",
                                             "summary.json"}));
}

// Item 2's reproduction: a rerun killed in its run loop leaves its new scenario.json beside
// the old trajectory and summary. Before: verify accepted that mix; now the old run.json is
// gone (removed before the rerun wrote anything) and verify refuses the directory.
TEST(RunDirectory, AKilledRerunLeavesADirectoryVerifyRefuses) {
  TempDir dir("killed");
  ASSERT_EQ(dir.ftnav("run circle-200 --t-end 0.05 --quiet --out out/run").exit_code, 0);
  const int verdict = dir.ftnav("verify out/run").exit_code;  // 0 or 3: a run it can check
  ASSERT_NE(verdict, 2);
  const pid_t rerun = start_long_run(dir);
  ASSERT_GT(rerun, 0);
  ASSERT_TRUE(wait_for_trajectory_temporary(dir.work() / "out/run", rerun));
  EXPECT_FALSE(fs::exists(dir.work() / "out/run/run.json"));
  ::kill(rerun, SIGKILL);
  EXPECT_EQ(wait_exit(rerun), 1000 + SIGKILL);
  const CliResult v = dir.ftnav("verify out/run");
  EXPECT_EQ(v.exit_code, 2) << v.out << v.err;
  EXPECT_EQ(v.err.rfind("error: out/run/run.json: missing", 0), 0u) << v.err;
  EXPECT_EQ(std::count(v.err.begin(), v.err.end(), '\n'), 1) << v.err;
  // a kill -9 leaves the lock file, but no lock: the next run takes it and removes it
  ASSERT_EQ(dir.ftnav("run circle-200 --t-end 0.05 --quiet --out out/run").exit_code, 0);
  EXPECT_FALSE(fs::exists(dir.work() / "out/run" / kLockName));
  EXPECT_EQ(dir.ftnav("verify out/run").exit_code, verdict);
}

// A file changed after the run, and one left by an earlier run (--record-every 0 writes no
// trajectory, the old one stays): both refused, naming the file.
TEST(RunDirectory, VerifyRefusesAChangedOrForeignFile) {
  TempDir dir("foreign");
  ASSERT_EQ(dir.ftnav("run " + shell_quote(kBase) + " --t-end 2 --quiet --out run").exit_code, 0);
  const std::string summary = read_text(dir.work() / "run/summary.json");
  write_text(dir.work() / "run/summary.json", summary + " ");
  CliResult v = dir.ftnav("verify run");
  EXPECT_EQ(v.exit_code, 2) << v.err;
  EXPECT_EQ(v.err.rfind("error: run/summary.json: does not match run.json", 0), 0u) << v.err;
  write_text(dir.work() / "run/summary.json", summary);
  EXPECT_NE(dir.ftnav("verify run").exit_code, 2);

  ASSERT_EQ(dir.ftnav("run " + shell_quote(kBase) + " --t-end 2 --quiet --record-every 0 --out run").exit_code, 0);
  ASSERT_TRUE(fs::exists(dir.work() / "run/trajectory.csv"));  // the earlier run's
  v = dir.ftnav("verify run");
  EXPECT_EQ(v.exit_code, 2) << v.err;
  EXPECT_EQ(v.err.rfind("error: run/trajectory.csv: not part of the run that run.json records", 0), 0u) << v.err;
}

// The data files do not hold the run id: the same bytes on a rerun and with 1 or 2 threads.
TEST(RunDirectory, DataFilesAreTheSameAcrossRerunsAndThreads) {
  TempDir dir("same");
  for (const char* t : {"1", "2"})
    for (const char* out : {"a", "b"}) {
      const std::string o = std::string(out) + t;
      ASSERT_EQ(dir.ftnav("run " + shell_quote(kBase) + " --t-end 3 --quiet --threads " + t + " --out " + o).exit_code,
                0);
    }
  std::set<std::string> ids;
  for (const char* o : {"a1", "b1", "a2", "b2"}) {
    for (const char* f : {"scenario.json", "trajectory.csv", "distances.csv"})
      EXPECT_EQ(read_text(dir.work() / o / f), read_text(dir.work() / "a1" / f)) << o << "/" << f;
    const json m = json::parse(read_text(dir.work() / o / "run.json"));
    ids.insert(m["run_id"].get<std::string>());
    EXPECT_EQ(m["files"]["trajectory.csv"],
              json::parse(read_text(dir.work() / "a1/run.json"))["files"]["trajectory.csv"]);
  }
  EXPECT_EQ(ids.size(), 4u);  // each run its own id
}

// frames (distinct times) of a trajectory.csv
std::set<std::string> frame_times(const fs::path& csv) {
  std::set<std::string> t;
  std::istringstream lines(read_text(csv));
  std::string line;
  std::getline(lines, line);  // header
  while (std::getline(lines, line)) t.insert(line.substr(0, line.find(',')));
  return t;
}

// Without --record-every a run records about 1000 states whatever its length, says so on its
// first line, and --record-every 1 still records every step (issue 17, item 4).
TEST(RunDirectory, DefaultRecordingKeepsAboutAThousandStates) {
  TempDir dir("every");
  // dt 1e-3, 5 s: 5000 steps, every 5th recorded (and the first): 1001 states
  const CliResult r = dir.ftnav("run " + shell_quote(kBase) + " --t-end 5 --out auto");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("recording every 5 steps (1001 states of 5000 steps; --record-every 1 records every step)\n", 0),
            0u)
      << r.out;
  EXPECT_EQ(frame_times(dir.work() / "auto/trajectory.csv").size(), 1001u);
  // 1235 steps: every 2nd (0, 2, .., 1234) and the last: 619
  ASSERT_EQ(dir.ftnav("run " + shell_quote(kBase) + " --t-end 1.235 --out short --quiet").exit_code, 0);
  EXPECT_EQ(frame_times(dir.work() / "short/trajectory.csv").size(), 619u);
  // given: no line, every step
  const CliResult every = dir.ftnav("run " + shell_quote(kBase) + " --t-end 1.234 --out every --record-every 1");
  ASSERT_EQ(every.exit_code, 0);
  EXPECT_EQ(every.out.find("recording every"), std::string::npos) << every.out;
  EXPECT_EQ(frame_times(dir.work() / "every/trajectory.csv").size(), 1235u);
  // a run short enough records every step by default, and says so
  const CliResult few = dir.ftnav("run " + shell_quote(kBase) + " --t-end 0.5 --out few");
  EXPECT_EQ(few.out.rfind("recording every 1 step (501 states of 500 steps", 0), 0u) << few.out;
}

// RunWriter::bytes_written (the progress line's "written"): once the last state is recorded,
// the bytes of trajectory.csv and distances.csv as they are then committed.
TEST(RunWriterTest, BytesWrittenAreTheFilesBytes) {
  TempDir dir("bytes");
  Scenario s = resolve_scenario(kBase);
  s.params.t_end = 0.2;
  Simulation sim(Model(std::move(s), "lbf", ""));
  RunWriter out(sim, dir.work() / "run", 3);
  std::uint64_t before = out.bytes_written();
  EXPECT_GT(before, 0u);  // the headers
  for (int k = 0; k < 30 && sim.step(); ++k) {
  }
  EXPECT_GT(out.bytes_written(), before);
  sim.run(nullptr, 3);  // to the end: the final state recorded
  before = out.bytes_written();
  out.close();
  EXPECT_EQ(before, fs::file_size(dir.work() / "run/trajectory.csv") + fs::file_size(dir.work() / "run/distances.csv"));
}

}  // namespace
}  // namespace ftnav::test
