// `ftnav verify RUN_DIR` (apps/ftnav/cmd_verify.cpp, include/ftnav/verify.hpp) on a fresh
// recorded run and on edited copies of it: exit 0 and PASS on the run as written; exit 3 when
// trajectory.csv is edited to put two agents closer than d_c, or when one B value is changed;
// exit 2 with one line naming the file for a truncated or malformed trajectory.csv, and for a
// directory without one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cli_test_util.hpp"
#include "ftnav/run_dir.hpp"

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

}  // namespace
}  // namespace ftnav::test
