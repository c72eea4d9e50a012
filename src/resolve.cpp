// resolve_scenario (scenario_io.hpp): the one way in, a document (file or built-in) with the
// overrides applied, read once. Apart from scenario_io.cpp so that the reader alone (the fuzz
// target) needs no built-ins.
#include <vector>

#include "ftnav/builtin.hpp"
#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {

using nlohmann::json;

Scenario resolve_scenario(const std::string& name_or_path, const Overrides& o) {
  std::string source;
  json doc = load_document(name_or_path, source);
  // where each overridden field's value came from: (field path, source, field) for errors
  struct Origin {
    std::string path, source, field;
  };
  std::vector<Origin> origins;
  if (!doc.is_object()) return scenario_from_json(doc, source);  // its own error
  if (o.dt) {
    doc["dt"] = *o.dt;
    origins.push_back({"dt", "command line", "--dt"});
  }
  if (o.t_end) {
    doc["t_end"] = *o.t_end;
    origins.push_back({"t_end", "command line", "--t-end"});
  }
  if (o.seed) {
    doc["seed"] = *o.seed;
    origins.push_back({"seed", "command line", "--seed"});
  }
  for (const auto& setting : o.settings) {
    const std::string path = apply_setting(doc, setting);
    origins.push_back({path, "--set", path});
  }
  try {
    Scenario s = scenario_from_json(doc, source);
    // the controller's options are read later (Model): its messages name the overrides too
    for (const Origin& o : origins) s.overridden.push_back({o.path, {o.source, o.field}});
    return s;
  } catch (const InputError& e) {
    // a problem with an overridden value names the override, not the document
    const std::string& f = e.field();
    for (auto it = origins.rbegin(); it != origins.rend(); ++it) {
      const bool inside = f.size() > it->path.size() && f.compare(0, it->path.size(), it->path) == 0 &&
                          (f[it->path.size()] == '.' || f[it->path.size()] == '[');
      if (f == it->path || inside) throw InputError(it->source, it->field + f.substr(it->path.size()), e.problem());
    }
    throw;
  }
}

}  // namespace ftnav
