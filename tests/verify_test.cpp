// `ftnav verify RUN_DIR` (apps/ftnav/cmd_verify.cpp, include/ftnav/verify.hpp) on a fresh
// recorded run and on edited copies of it: exit 0 and PASS on the run as written; exit 3 when
// trajectory.csv is edited to put two agents closer than d_c, or when one B value is changed;
// exit 3 for a deleted, duplicated or reordered frame, a non-finite position (any controller),
// a pair that passes through each other between two frames, an agent outside the workspace that
// summary.json does not count, and a summary.json whose minimum is larger than the frames';
// lbf-paper's head-on swap fails safety, its B increases and its divergence;
// exit 2 with one line naming the file for a truncated or malformed trajectory.csv, and for a
// directory without one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_test_util.hpp"
#include "ftnav/error.hpp"
#include "ftnav/run_dir.hpp"
#include "ftnav/verify.hpp"

namespace ftnav::test {
namespace {

// Four agents crossing a small disk: a short run, recorded every 20 steps.
const char* kCrossing = R"({
  "name": "crossing", "R": 12, "dt": 0.002, "t_end": 2, "controller": "lbf",
  "agents": [{"start": [-6, 0.3], "goal": [6, -0.2]}, {"start": [0.4, -6], "goal": [-0.3, 6]},
             {"start": [5, 4], "goal": [-4, -5]}, {"start": [-4.5, -4], "goal": [4, 5.5]}]
})";

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> c;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    c.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return c;
    start = comma + 1;
  }
}

std::string join_cells(const std::vector<std::string>& c) {
  std::string s;
  for (std::size_t k = 0; k < c.size(); ++k) s += (k ? "," : "") + c[k];
  return s;
}

std::string shortest(double x) {
  std::ostringstream o;
  o.precision(17);
  o << x;
  return o.str();
}

int count_lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

class Verify : public testing::Test {
 protected:
  void SetUp() override {
    write_text(dir_.work() / "crossing.json", kCrossing);
    const CliResult r = dir_.ftnav("run crossing.json --quiet --threads 1 --record-every 20 --out run");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_TRUE(fs::exists(dir_.work() / "run" / "trajectory.csv"));
    csv_ = lines_of(read_text(dir_.work() / "run" / "trajectory.csv"));
    ASSERT_GT(csv_.size(), 4u * 10 + 1);  // header and at least ten frames of four agents
    ASSERT_EQ(csv_[0], "t,agent,x,y,vx,vy,B");
  }

  // a copy of the run directory with trajectory.csv replaced by `csv` (nullptr: removed),
  // sealed again with a manifest of its own (`seal`), so that verify reads the edited file
  // rather than refusing it for not matching run.json (Verify.EditWithoutItsManifestIsRefused)
  std::string copy_with(const std::string& name, const std::string* csv, bool seal = true) {
    const fs::path to = dir_.work() / name;
    fs::copy(dir_.work() / "run", to, fs::copy_options::recursive);
    if (csv) write_text(to / "trajectory.csv", *csv);
    else fs::remove(to / "trajectory.csv");
    std::vector<std::string> files = {"scenario.json", "distances.csv", "summary.json"};
    if (csv) files.push_back("trajectory.csv");
    if (seal) write_manifest(to, files);
    return name;
  }

  TempDir dir_{"verify"};
  std::vector<std::string> csv_;
};

TEST_F(Verify, FreshRunPasses) {
  const CliResult r = dir_.ftnav("verify run");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("FAIL"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

// Agent 1 moved to d_c / 2 from agent 0 in one middle frame.
TEST_F(Verify, TwoAgentsCloserThanDcFail) {
  std::vector<std::string> csv = csv_;
  const std::size_t frame = (csv.size() - 1) / 4 / 2, row0 = 1 + 4 * frame, row1 = row0 + 1;
  auto c0 = cells_of(csv[row0]), c1 = cells_of(csv[row1]);
  ASSERT_EQ(c1[1], "1");
  const double x0 = std::stod(c0[2]), y0 = std::stod(c0[3]);
  const double x1 = x0 + 1.0, y1 = y0;  // d = 1 < d_c = 2
  c1[2] = shortest(x1);
  c1[3] = shortest(y1);
  csv[row0] = join_cells(c0);
  csv[row1] = join_cells(c1);
  const std::string text = join(csv);
  const CliResult r = dir_.ftnav("verify " + copy_with("close", &text));
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  distance"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1 frames below d_c"), std::string::npos) << r.out;
}

// One B value 1 % off: the recorded barrier disagrees with the one recomputed from positions.
TEST_F(Verify, AlteredBarrierColumnFails) {
  std::vector<std::string> csv = csv_;
  auto c = cells_of(csv[csv.size() / 2]);
  ASSERT_FALSE(c[6].empty());
  c[6] = shortest(std::stod(c[6]) * 1.01);
  csv[csv.size() / 2] = join_cells(c);
  const std::string text = join(csv);
  const CliResult r = dir_.ftnav("verify " + copy_with("b", &text));
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  recorded B"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("PASS  distance"), std::string::npos) << r.out;  // the distances are fine
}

void expect_one_line_error_naming(const CliResult& r, const std::string& file) {
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
}

TEST_F(Verify, TruncatedTrajectoryIsBadInput) {
  // cut in the middle of a row (inside its x cell): that row has too few columns
  const std::string full = join(csv_);
  const std::size_t row_start = full.find("\n" + csv_[csv_.size() / 2]) + 1;
  const std::string cut = full.substr(0, full.find(',', full.find(',', row_start) + 1) + 2);
  ASSERT_NE(cut.back(), '\n');
  const CliResult r = dir_.ftnav("verify " + copy_with("cut", &cut));
  expect_one_line_error_naming(r, "trajectory.csv");
  // cut at a row boundary inside a frame: the last frame is incomplete
  std::vector<std::string> rows(csv_.begin(), csv_.begin() + 1 + 4 * 3 + 2);
  const std::string partial = join(rows);
  expect_one_line_error_naming(dir_.ftnav("verify " + copy_with("partial", &partial)), "trajectory.csv");
  // only the header: no frames
  const std::string header = csv_[0] + "\n";
  expect_one_line_error_naming(dir_.ftnav("verify " + copy_with("header", &header)), "trajectory.csv");
}

// Regression: a file cut inside the last cell of its last row (no final newline) was once
// read as a shorter number and judged on a wrong B (exit 3) instead of exit 2.
TEST_F(Verify, FileCutInsideTheLastCellIsBadInput) {
  const std::string full = join(csv_);
  const std::string cut = full.substr(0, full.size() - 4);  // inside the final row's B
  expect_one_line_error_naming(dir_.ftnav("verify " + copy_with("cut", &cut)), "trajectory.csv");
}

TEST_F(Verify, MalformedTrajectoryIsBadInput) {
  {
    std::vector<std::string> csv = csv_;
    auto c = cells_of(csv[7]);
    c[2] = "abc";
    csv[7] = join_cells(c);
    const std::string text = join(csv);
    const CliResult r = dir_.ftnav("verify " + copy_with("nan", &text));
    expect_one_line_error_naming(r, "trajectory.csv");
    EXPECT_NE(r.err.find("abc"), std::string::npos) << r.err;
  }
  {
    std::vector<std::string> csv = csv_;
    csv[0] = "t,agent,x,y,z,vx,vy,vz,B";  // a 3D header on a 2D run
    const std::string text = join(csv);
    expect_one_line_error_naming(dir_.ftnav("verify " + copy_with("header3", &text)), "trajectory.csv");
  }
  {
    std::vector<std::string> csv = csv_;
    std::swap(csv[1], csv[2]);  // agents out of order
    const std::string text = join(csv);
    expect_one_line_error_naming(dir_.ftnav("verify " + copy_with("order", &text)), "trajectory.csv");
  }
}

TEST_F(Verify, DirectoryWithoutTrajectoryIsBadInput) {
  const CliResult r = dir_.ftnav("verify " + copy_with("none", nullptr));
  expect_one_line_error_naming(r, "trajectory.csv");
  // a run recorded with --record-every 0 has none either
  const CliResult run = dir_.ftnav("run crossing.json --quiet --threads 1 --record-every 0 --out norec");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  expect_one_line_error_naming(dir_.ftnav("verify norec"), "trajectory.csv");
  // and a directory that is not a run at all has no manifest
  fs::create_directories(dir_.work() / "empty");
  expect_one_line_error_naming(dir_.ftnav("verify empty"), "run.json");
}

// The same edit as TwoAgentsCloserThanDcFail without a new manifest: verify refuses the
// directory (exit 2, naming the file) before it reads it, since it is not the run recorded.
TEST_F(Verify, EditWithoutItsManifestIsRefused) {
  std::vector<std::string> csv = csv_;
  csv[csv.size() / 2] += "0";  // one more digit in the last field of a middle row
  const std::string text = join(csv);
  const CliResult r = dir_.ftnav("verify " + copy_with("unsealed", &text, false));
  expect_one_line_error_naming(r, "unsealed/trajectory.csv");
  EXPECT_NE(r.err.find("does not match run.json"), std::string::npos) << r.err;
}

// the rows of frame k (four agents per frame)
std::vector<std::string> frame_rows(const std::vector<std::string>& csv, std::size_t k) {
  return {csv.begin() + static_cast<long>(1 + 4 * k), csv.begin() + static_cast<long>(1 + 4 * k + 4)};
}

TEST_F(Verify, DeletedDuplicatedOrReorderedFrameFails) {
  const std::size_t k = 5;
  const std::string t_k = cells_of(csv_[1 + 4 * k])[0], t_next = cells_of(csv_[1 + 4 * (k + 1)])[0];
  std::vector<std::string> deleted = csv_, duplicated = csv_, reordered = csv_;
  deleted.erase(deleted.begin() + 1 + 4 * k, deleted.begin() + 1 + 4 * k + 4);
  const auto rows = frame_rows(csv_, k), next = frame_rows(csv_, k + 1);
  duplicated.insert(duplicated.begin() + 1 + 4 * k, rows.begin(), rows.end());
  std::copy(next.begin(), next.end(), reordered.begin() + 1 + 4 * k);
  std::copy(rows.begin(), rows.end(), reordered.begin() + 1 + 4 * (k + 1));
  const std::string texts[] = {join(deleted), join(duplicated), join(reordered)};
  const std::string names[] = {"deleted", "duplicated", "reordered"};
  const std::string times[] = {t_next, t_k, t_k};  // the frame named: after the gap, the repeat, the earlier one
  for (int c = 0; c < 3; ++c) {
    const CliResult r = dir_.ftnav("verify " + copy_with(names[c], &texts[c]));
    EXPECT_EQ(r.exit_code, 3) << names[c] << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("FAIL  record"), std::string::npos) << names[c] << "\n" << r.out;
    EXPECT_NE(r.out.find("t = " + times[c] + " s"), std::string::npos) << names[c] << "\n" << r.out;
    EXPECT_NE(r.out.find("exit 3: broken: record"), std::string::npos) << names[c] << "\n" << r.out;
  }
  // the last frame removed: the run's final state (summary.json's t_final) is missing
  std::vector<std::string> cut(csv_.begin(), csv_.end() - 4);
  const std::string text = join(cut);
  const CliResult r = dir_.ftnav("verify " + copy_with("lastgone", &text));
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("t_final"), std::string::npos) << r.out;
}

// an empty, NaN or inf position fails the record for every controller, orca's (no B) too
TEST_F(Verify, NonFinitePositionFailsForEveryController) {
  const CliResult run = dir_.ftnav("run crossing.json --quiet --threads 1 --record-every 20 --controller orca --out orca");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::vector<std::string> orca = lines_of(read_text(dir_.work() / "orca" / "trajectory.csv"));
  for (const char* bad : {"", "nan", "inf"}) {
    for (const bool is_orca : {true, false}) {
      std::vector<std::string> csv = is_orca ? orca : csv_;
      auto c = cells_of(csv[9]);
      c[2] = bad;
      csv[9] = join_cells(c);
      const std::string text = join(csv), name = std::string(is_orca ? "o" : "l") + "x" + bad;
      const fs::path to = dir_.work() / name;
      fs::copy(dir_.work() / (is_orca ? "orca" : "run"), to, fs::copy_options::recursive);
      write_text(to / "trajectory.csv", text);
      write_manifest(to, {"scenario.json", "trajectory.csv", "distances.csv", "summary.json"});
      const CliResult r = dir_.ftnav("verify " + name);
      EXPECT_EQ(r.exit_code, 3) << name << "\n" << r.out << r.err;
      EXPECT_NE(r.out.find("FAIL  record"), std::string::npos) << name << "\n" << r.out;
      EXPECT_NE(r.out.find("position not a finite number"), std::string::npos) << name << "\n" << r.out;
    }
  }
}

// Agent 1 put 3 m to the left of agent 0 in frame k and 3 m to its right in frame k + 1: both
// frames keep d_c, the straight line between them passes through agent 0.
TEST_F(Verify, PairPassingThroughEachOtherBetweenFramesFails) {
  std::vector<std::string> csv = csv_;
  const std::size_t k = 1;  // early: the other agents are far
  for (const std::size_t f : {k, k + 1}) {
    auto c0 = cells_of(csv[1 + 4 * f]), c1 = cells_of(csv[2 + 4 * f]);
    c1[2] = shortest(std::stod(c0[2]) + (f == k ? -3.0 : 3.0));
    c1[3] = c0[3];
    csv[2 + 4 * f] = join_cells(c1);
  }
  const std::string text = join(csv);
  const CliResult r = dir_.ftnav("verify " + copy_with("through", &text));
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS  distance: "), std::string::npos) << r.out;  // every frame keeps d_c
  EXPECT_NE(r.out.find("FAIL  distance between recorded frames, straight-line motion (an approximation"),
            std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 frames below d_c"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("with a collision (below r_i + r_j)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL  safety"), std::string::npos) << r.out;
}

// an agent far outside the disk (R = 12): the workspace fails, and summary.json, which counted
// no agent outside, understates it
TEST_F(Verify, AgentOutsideTheWorkspaceThatTheSummaryMissedFails) {
  std::vector<std::string> csv = csv_;
  auto c = cells_of(csv[csv.size() - 1]);
  c[2] = "40";
  csv[csv.size() - 1] = join_cells(c);
  const std::string text = join(csv);
  const CliResult r = dir_.ftnav("verify " + copy_with("outside", &text));
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  workspace: 1 agents outside"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("summary understates left_workspace"), std::string::npos) << r.out;
}

TEST_F(Verify, SummaryThatOverstatesTheMinimumDistanceFails) {
  const fs::path to = dir_.work() / "sum";
  fs::copy(dir_.work() / "run", to, fs::copy_options::recursive);
  nlohmann::json sum = nlohmann::json::parse(read_text(to / "summary.json"));
  sum["min_distance"] = sum["min_distance"].get<double>() + 1.0;
  write_text(to / "summary.json", sum.dump(2) + "\n");
  write_manifest(to, {"scenario.json", "trajectory.csv", "distances.csv", "summary.json"});
  const CliResult r = dir_.ftnav("verify sum");
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  summary: summary understates how close agents came"), std::string::npos) << r.out;
}

// lbf-paper's head-on swap: the pair passes through each other between frames (every step
// recorded), B increases (the paper promises none) and the speed diverges
TEST_F(Verify, LbfPaperHeadOnSwapBreaksThePapersPromises) {
  write_text(dir_.work() / "headon.json", R"({"name": "headon", "R": 20, "dt": 0.01, "t_end": 10,
    "controller": "lbf-paper", "fence": false,
    "agents": [{"start": [-6, 0], "goal": [6, 0]}, {"start": [6, 0], "goal": [-6, 0]}]})");
  ASSERT_EQ(dir_.ftnav("run headon.json --quiet --threads 1 --out ho").exit_code, 0);
  const CliResult r = dir_.ftnav("verify ho");
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("FAIL  safety"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 m between recorded frames (straight-line motion)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL  barrier"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(a violation: the paper promises B decreasing)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("FAIL  divergence"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("exit 3: broken: safety, barrier, divergence"), std::string::npos) << r.out;
}

// every step recorded: lbf's B increases are judged (allowed across switches and relaxed steps)
TEST_F(Verify, LbfEveryStepRecordedKeepsEveryPromise) {
  ASSERT_EQ(dir_.ftnav("run crossing.json --quiet --threads 1 --out every").exit_code, 0);
  const CliResult r = dir_.ftnav("verify every");
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASS  barrier"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("every K = 1 steps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("exit 0: every promise of lbf kept"), std::string::npos) << r.out;
}

// verify_recorded (the files' contents, no directory) reports what verify_run does on the
// directory; without summary.json the summary promise fails (a finished run writes one), the
// others stand.
TEST_F(Verify, RecordedTextsReportAsTheDirectory) {
  const fs::path run = dir_.work() / "run";
  const std::string scenario = read_text(run / "scenario.json"), summary = read_text(run / "summary.json");
  std::istringstream csv(read_text(run / "trajectory.csv"));
  const VerifyReport texts = verify_recorded(scenario, csv, summary);
  EXPECT_EQ(format_report(texts), format_report(verify_run(run)));
  EXPECT_TRUE(texts.passed());
  std::istringstream again(read_text(run / "trajectory.csv"));
  const VerifyReport alone = verify_recorded(scenario, again, std::nullopt);
  EXPECT_FALSE(alone.has_summary);
  for (const VerifyVerdict& v : alone.verdicts)
    EXPECT_EQ(v.kept || !v.judged, v.promise != "summary") << v.promise << ": " << v.detail;
  std::istringstream cut(join(lines_of(read_text(run / "trajectory.csv"))).substr(0, 200) + "1");
  try {
    verify_recorded(scenario, cut, summary, 5, {"s.json", "t.csv", "u.json"});
    ADD_FAILURE() << "a cut trajectory passed";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "t.csv") << e.what();
  }
}

}  // namespace
}  // namespace ftnav::test
