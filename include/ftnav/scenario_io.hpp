// Scenario documents (JSON, docs/scenario-format.md): parse, check, resolve, write back.
//
// A document may describe agents by a generator and the fence by a count; resolving it gives
// a Scenario with every agent explicit, and to_json() of that Scenario is a document that
// loads back to the same Scenario (scenario.json in every run directory).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ftnav/scenario.hpp"

namespace ftnav {

/// Checks a scenario document and resolves it. `source` names the document in errors (the file
/// name, or "built-in NAME"). Throws InputError naming the field path on any bad input.
Scenario scenario_from_json(const nlohmann::json& doc, const std::string& source);

/// The fully resolved document: explicit agents, every static agent (fence included), no
/// generator, every parameter.
nlohmann::ordered_json to_json(const Scenario& scenario);
/// to_json(scenario) written as a file (write_json_file), the agents one at a time.
void write_scenario_file(const std::filesystem::path& path, const Scenario& scenario);
/// One obstacle as scenario documents give it ({"polygon": [...]}, ...), its label if any.
nlohmann::ordered_json to_json(const Obstacle& obstacle, int dimension);

/// The top-level fields of a scenario document, in the order docs/scenario-format.md lists them.
const std::vector<std::string>& scenario_fields();

/// Parses JSON text; a syntax error is an InputError naming the line and column.
nlohmann::json parse_json(const std::string& text, const std::string& source);

/// Applies one "KEY=VALUE" setting to a document. KEY is a field of the document, a dotted
/// path into it ("generator.count") or, if neither, a controller option ("options.KEY"; on
/// options of blocks, options.C.KEY for every controller C, so the one that runs reads it; a
/// block's option, "C.KEY", on flat options first copies them into every controller's block).
/// VALUE is read as JSON (10, 1e-3, true, "x", [1,2]) and otherwise taken as a string.
/// Returns the field path it set ("generator.count", "options.kappa").
std::string apply_setting(nlohmann::json& doc, const std::string& setting);

/// Changes to a scenario document made before it is resolved: the command line's --dt,
/// --t-end, --seed (typed, unset: keep the document's) and --set settings, in that order.
struct Overrides {
  std::optional<double> dt;            ///< [s]
  std::optional<double> t_end;         ///< [s]
  std::optional<long long> seed;
  std::vector<std::string> settings;   ///< "KEY=VALUE", as apply_setting
};

/// The one way in: the document of `name_or_path` (a file, else a built-in name), the
/// overrides applied, checked and resolved. Each value is checked once, where the document
/// is read; a problem with an overridden value names the override ("command line: --dt: ...",
/// "--set: k1: ..."), any other the document. Throws InputError / IoError.
Scenario resolve_scenario(const std::string& name_or_path, const Overrides& overrides = {});

/// resolve_scenario's work on a document already read (`source` names it in messages).
Scenario resolve_document(nlohmann::json doc, const std::string& source, const Overrides& overrides = {});

/// The fence of paper section II: M static agents of radius `radius` evenly spread on the
/// circle (2D) or sphere (3D) of radius R. M = count if count >= 0, else the smallest M for
/// which neighbouring fence agents leave a gap below d_c. Returns (M x dim) positions.
std::vector<double> fence_positions(int dim, double R, double radius, double d_c, long count);

}  // namespace ftnav
