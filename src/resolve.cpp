// resolve_document (scenario_io.hpp): a scenario document with the overrides applied, read
// once; resolve_scenario (builtin.cpp) loads the document from a file or a built-in first.
// Apart from both so that the fuzz targets (fuzz/) need no built-ins.
#include <vector>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {

using nlohmann::json;

Scenario resolve_document(json doc, const std::string& source, const Overrides& o) {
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
      // the setting made or changed a part of the field at fault ("generator.count=8" beside agents)
      const bool part = it->path.size() > f.size() && !f.empty() && it->path.compare(0, f.size(), f) == 0 &&
                        it->path[f.size()] == '.';
      if (part) throw InputError(it->source, f, e.problem());
    }
    throw;
  }
}

}  // namespace ftnav
