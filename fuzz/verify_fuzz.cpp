// libFuzzer target over ftnav verify's reader and checks (src/verify.cpp, docs/reliability.md).
//
// Input: scenario.json's text, a NUL byte, summary.json's text (empty: none), a NUL byte, then
// trajectory.csv, as a run directory holds them (the manifest, run.json, is the directory's
// and checked apart: tests/run_directory_test.cpp). The target runs every check
// (verify_recorded) and formats the report. Bad files must surface as an InputError of one
// line; a report must format, pass only where every promise made is kept, and never pass a
// record with a missing or non-finite number.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"
#include "ftnav/verify.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 15) return -1;
  const auto parts = ftnav::fuzz::split_nul({reinterpret_cast<const char*>(data), size}, 3);
  if (parts.size() < 3) return -1;
  const std::string scenario(parts[0]);
  const std::optional<std::string> summary = parts[1].empty() ? std::nullopt : std::optional<std::string>(parts[1]);
  std::istringstream trajectory{std::string(parts[2])};
  try {
    {  // merely big scenarios (10^8 generated agents) are slow, not wrong: skipped
      nlohmann::json doc = ftnav::parse_json(scenario, "scenario.json");
      nlohmann::json shrunk = doc;
      if (!ftnav::fuzz::shrink(shrunk) || shrunk != doc) return -1;
    }
    const ftnav::VerifyReport r = ftnav::verify_recorded(scenario, trajectory, summary, 3);
    const std::string text = ftnav::format_report(r);
    if (text.empty()) ftnav::fuzz::fail("verify_fuzz", "an empty report", "");
    if (r.bad_numbers > 0 && r.passed()) ftnav::fuzz::fail("verify_fuzz", "passed with a non-finite number", text);
    if (r.time_problems > 0 && r.passed()) ftnav::fuzz::fail("verify_fuzz", "passed out of time sequence", text);
  } catch (const ftnav::InputError& e) {
    ftnav::fuzz::one_line("verify_fuzz", e);
  }
  return 0;
}
