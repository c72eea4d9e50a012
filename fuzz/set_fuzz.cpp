// libFuzzer target over the --set parser (apply_setting and resolve_document's naming of the
// override; docs/reliability.md).
//
// Input: one byte choosing a base document (kBase: explicit agents, a generator, 3D with a
// fence, a world with obstacles and events), then '\n'-separated settings KEY=VALUE, as
// `ftnav run base.json --set KEY=VALUE ...` gives them. Bad settings must surface as an
// InputError of one line, and one that names the override ("--set") names its field (or,
// for a setting that is not KEY=VALUE, quotes it); a
// scenario that resolves must read back from its own to_json() to itself, and record where
// each overridden field came from (Scenario::overridden, one per setting).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"
#include "fuzz_util.hpp"

namespace {

constexpr const char* kBase[] = {
    R"({"name":"two","R":20,"dt":0.01,"t_end":5,"controller":"lbf","options":{"detour":true},
        "agents":[{"start":[-5,0],"goal":[5,0]},{"start":[5,0],"goal":[-5,0],"radius":0.5}]})",
    R"({"name":"circle","R":20,"generator":{"type":"circle","count":6,"radius":10},"max_speed":5})",
    R"({"name":"ball","dimension":3,"R":15,"fence":{"count":16},"generator":{"type":"random","count":5},"seed":3})",
    R"({"name":"world","R":20,"controller":"orca","obstacles":[{"segment":[[4,6],[8,6]]},
        {"box":{"min":[-7,-8],"max":[-5,-5]}}],"agents":[{"start":[-12,1],"goal":[12,-1]},
        {"start":[12,3],"goal":[-12,2]}],"events":[{"t":1,"remove":1},
        {"t":2,"set_goal":{"agent":0,"goal":[0,-12]}}]})",
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 1 << 12) return -1;
  const char* base = kBase[data[0] % std::size(kBase)];
  ftnav::Overrides o;
  o.settings = ftnav::fuzz::lines({reinterpret_cast<const char*>(data) + 1, size - 1});
  try {
    const nlohmann::json doc = ftnav::parse_json(base, "base.json");
    {  // merely big documents (10^8 generated agents, a fence of 10^6) are slow, not wrong: skipped
      nlohmann::json probe = doc;
      for (const auto& s : o.settings) ftnav::apply_setting(probe, s);
      nlohmann::json shrunk = probe;
      if (!ftnav::fuzz::shrink(shrunk) || shrunk != probe) return -1;
    }
    const ftnav::Scenario s = ftnav::resolve_document(doc, "base.json", o);
    if (s.overridden.size() != o.settings.size())
      ftnav::fuzz::fail("set_fuzz", "an override not recorded", std::to_string(s.overridden.size()));
    const std::string resolved = ftnav::to_json(s).dump();
    const ftnav::Scenario again =
        ftnav::scenario_from_json(ftnav::parse_json(resolved, "scenario.json"), "scenario.json");
    if (ftnav::to_json(again).dump() != resolved) ftnav::fuzz::fail("set_fuzz", "to_json does not round-trip", resolved);
  } catch (const ftnav::InputError& e) {
    ftnav::fuzz::one_line("set_fuzz", e);
    // a setting that is not KEY=VALUE has no field to name: its problem quotes it
    if (e.source() == "--set" && e.field().empty() && e.problem().rfind("expected KEY=VALUE, got ", 0) != 0)
      ftnav::fuzz::fail("set_fuzz", "--set error names no field", e.what());
  }
  return 0;
}
