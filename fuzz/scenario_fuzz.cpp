// libFuzzer target over the scenario reader (docs/reliability.md).
//
// Input: a scenario document as text, optionally followed by a NUL byte and '\n'-separated
// --set settings (KEY=VALUE). The target parses the text (parse_json), applies the settings
// (apply_setting) and resolves and checks the document (scenario_from_json), as `ftnav show`
// does (the controller's options, checked by src/controllers/registry.cpp, are not fuzzed: the
// target links the reader's sources only). Bad input must surface as
// InputError and nothing else; a document that resolves must load back from its own
// to_json() to the same resolved document (the contract of scenario.json).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 14) return -1;  // documents beyond 16 KiB: not interesting here
  const auto parts = ftnav::fuzz::split_nul({reinterpret_cast<const char*>(data), size}, 2);
  const std::string text(parts[0]);
  const std::vector<std::string> settings = parts.size() > 1 ? ftnav::fuzz::lines(parts[1]) : std::vector<std::string>{};
  try {
    nlohmann::json doc = ftnav::parse_json(text, "fuzz.json");
    for (const auto& s : settings) ftnav::apply_setting(doc, s);
    if (!ftnav::fuzz::shrink(doc)) return -1;
    const ftnav::Scenario scenario = ftnav::scenario_from_json(doc, "fuzz.json");
    const std::string resolved = ftnav::to_json(scenario).dump();
    // the written scenario.json reads back to itself
    const ftnav::Scenario again =
        ftnav::scenario_from_json(ftnav::parse_json(resolved, "scenario.json"), "scenario.json");
    if (ftnav::to_json(again).dump() != resolved)
      ftnav::fuzz::fail("scenario_fuzz", "to_json does not round-trip", resolved);
  } catch (const ftnav::InputError& e) {
    ftnav::fuzz::one_line("scenario_fuzz", e);
  }
  // anything else thrown escapes: libFuzzer reports it as a crash
  return 0;
}
