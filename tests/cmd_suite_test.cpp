// ftnav compare and ftnav suite (apps/ftnav/cmd_suite.cpp) through the tool: the overrides
// reach the cases as given.
#include <gtest/gtest.h>

#include <sstream>

#include "cli_test_util.hpp"

namespace ftnav::test {
namespace {

// the value of `column` in the first data row of a CSV text
std::string first_row_value(const std::string& csv, const std::string& column) {
  std::istringstream in(csv);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) out.push_back(cell);
    return out;
  };
  const auto h = split(header), r = split(row);
  for (std::size_t k = 0; k < h.size() && k < r.size(); ++k)
    if (h[k] == column) return r[k];
  return "(no column " + column + ")";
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

}  // namespace
}  // namespace ftnav::test
