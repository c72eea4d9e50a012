// Built-in scenarios, reachable by name: the files in scenarios/ (embedded at build time) and
// the families circle-N, random-N and random-N-SEED.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace ftnav {

struct BuiltinInfo {
  std::string name;     ///< e.g. "paper-example-1" or "circle-N"
  std::string summary;  ///< one line
};

/// The built-ins as listed by `ftnav scenarios` (families shown with N and SEED).
std::vector<BuiltinInfo> builtin_scenarios();

/// The document of the built-in called `name`, if there is one.
std::optional<nlohmann::json> builtin_document(const std::string& name);

/// The largest scenario file read [bytes]: 1 GiB (about 1.5e7 explicit agents).
constexpr std::size_t kMaxScenarioBytes = std::size_t{1} << 30;

/// The document for `name_or_path`: a readable file, else a built-in name. `source` is set to
/// the file name or "built-in NAME" for error messages. Throws InputError if neither exists,
/// or the file holds a NUL byte (not JSON text) or more than kMaxScenarioBytes; IoError if it
/// is a directory or cannot be read.
nlohmann::json load_document(const std::string& name_or_path, std::string& source);

}  // namespace ftnav
