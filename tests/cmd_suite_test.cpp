// ftnav compare and ftnav suite (apps/ftnav/cmd_suite.cpp) through the tool: the overrides
// reach the cases as given.
#include <gtest/gtest.h>

#include <filesystem>

#include "cli_test_util.hpp"
#include "csv_test_util.hpp"

namespace ftnav::test {
namespace {

// the value of `column` in the first data row of a CSV text
std::string first_row_value(const std::string& csv, const std::string& column) {
  const auto rows = csv_rows(csv);
  if (rows.empty() || !rows[0].count(column)) return "(no column " + column + ")";
  return rows[0].at(column);
}

// compare turned --dt back into text with std::to_string: 1e-7 became "0.000000" (refused) and
// 1.2345e-4 became 1.23e-4 (run silently with another step)
TEST(CmdCompare, DtReachesTheRunExactly) {
  TempDir dir("compare-dt");
  for (const auto& [dt, t_end, shown] : {std::tuple{"1e-7", "1e-5", "1e-07"}, std::tuple{"1.2345e-4", "1.2345e-2", "0.00012345"}}) {
    const CliResult r = dir.ftnav(std::string("compare circle-4 --controllers gradient --quiet --out table --dt ") + dt +
                                  " --t-end " + t_end);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const std::string cases = read_text(dir.work() / "table" / "cases.csv");
    EXPECT_EQ(first_row_value(cases, "steps"), "100") << dt;
    EXPECT_EQ(first_row_value(cases, "dt_min"), shown) << dt;
    EXPECT_EQ(first_row_value(cases, "settings"), std::string("dt=") + (std::string(dt) == "1e-7" ? "1e-07" : "0.00012345") +
                                                      " t_end=" + (std::string(dt) == "1e-7" ? "1e-05" : "0.012345"))
        << dt;
  }
}

TEST(CmdCompare, BadDtNamesTheFlag) {
  TempDir dir("compare-bad-dt");
  const CliResult r = dir.ftnav("compare circle-4 --controllers gradient --dt -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: command line: --dt: must be > 0, got -1\n");
}

// a suite's --set reaches every case after the case's own settings (the matched suite's
// max_speed gives way to the command line's), and the tables show it
TEST(CmdSuite, SetReachesEveryCaseAfterItsOwnSettings) {
  TempDir dir("suite-set");
  const CliResult r = dir.ftnav("suite matched --controllers orca --quiet --out t --set t_end=0.01 --set max_speed=0.5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = csv_rows(read_text(dir.work() / "t" / "cases.csv"));
  ASSERT_GT(rows.size(), 10u);
  for (const auto& row : rows) {
    const std::string& settings = row.at("settings");
    const std::string mine = " t_end=0.01 max_speed=0.5";  // after the case's own (5, 2 or 1 m/s), shown
    ASSERT_GT(settings.size(), mine.size()) << settings;
    EXPECT_EQ(settings.substr(settings.size() - mine.size()), mine) << settings;
    EXPECT_LT(settings.find("max_speed="), settings.size() - mine.size()) << settings;
    EXPECT_LE(std::stod(row.at("max_speed")), 0.5 + 1e-12) << settings;
  }
  // a bad setting names --set, as in `ftnav run`, and leaves nothing
  const CliResult bad = dir.ftnav("suite circle --controllers gradient --quiet --out u --set k1=-1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err.rfind("error: --set: k1: ", 0), 0u) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir.work() / "u"));
}

// off a terminal (a batch job's log) a suite says where it is once a minute and after its last
// case: a short suite prints that last line only
TEST(CmdSuite, OffATerminalTheLastCaseIsReported) {
  TempDir dir("suite-progress");
  const CliResult r = dir.ftnav("suite circle --controllers gradient --out t --set t_end=0.002");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = csv_rows(read_text(dir.work() / "t" / "cases.csv"));
  const std::string last = "[" + std::to_string(rows.size()) + "/" + std::to_string(rows.size()) + "] ";
  ASSERT_NE(r.err.find(last), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(last), r.err.rfind("["));  // one report, the last
  EXPECT_NE(r.err.find(" min)\n"), std::string::npos) << r.err;
  const CliResult quiet = dir.ftnav("suite circle --controllers gradient --out q --quiet --set t_end=0.002");
  EXPECT_EQ(quiet.err, "");
}

}  // namespace
}  // namespace ftnav::test
