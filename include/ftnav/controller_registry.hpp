// The table of controllers: each one's name, docs line, options (type, default, range,
// meaning) and factory. `ftnav controllers`, option checking, the Python list and
// model.hpp's Model all read it.
//
// The library's own controllers register themselves: src/controllers/<stem>.cpp defines
//     ControllerInfo controller_<stem>();
// and the build (src/CMakeLists.txt) lists every file of that folder, so adding a controller
// is adding that one file. Code outside the library adds one with register_controller()
// (tests/controller_registry_test.cpp does, with a controller written in the test alone).
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ftnav/controller.hpp"
#include "ftnav/scenario.hpp"

namespace ftnav {

/// One key of a controller's "options".
struct OptionSpec {
  enum class Type { number, choice, boolean };
  std::string key;
  Type type = Type::number;
  std::string default_text;  ///< the default as users read it: "5", "2 d_c", "simultaneous"
  std::string doc;           ///< meaning and unit, one line
  double lo = -std::numeric_limits<double>::infinity();  ///< number: range [lo, hi]
  double hi = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  ///< choice: the values allowed
  /// number: a bound that depends on the scenario (lbf's clearance_radius >= d_c, orca's
  /// pref_speed <= its max_speed), replacing lo or hi where set; the text names it ("d_c").
  std::function<double(const Scenario&)> lo_of, hi_of;
  std::string lo_text, hi_text;

  /// The range of a number for this scenario: [low(s), high(s)].
  double low(const Scenario& s) const { return lo_of ? lo_of(s) : lo; }
  double high(const Scenario& s) const { return hi_of ? hi_of(s) : hi; }
  /// "[lo, hi]" as users read it, with the names of scenario bounds: "[d_c, 1e+12]".
  std::string range_text() const;
  /// The same spec with a lower (upper) bound from the scenario.
  OptionSpec at_least(std::string text, std::function<double(const Scenario&)> f) &&;
  OptionSpec at_most(std::string text, std::function<double(const Scenario&)> f) &&;

  static OptionSpec number(std::string key, std::string default_text, double lo, double hi, std::string doc);
  static OptionSpec choice(std::string key, std::vector<std::string> choices, std::string doc);  ///< default: first
  static OptionSpec boolean(std::string key, bool default_value, std::string doc);
};

/// Typed access to a scenario's "options", checked against the controller's specs: the
/// registry has already rejected unknown keys, wrong types and values out of range before a
/// factory runs, so a factory only reads (and checks what depends on the scenario, by fail()).
class OptionReader {
 public:
  /// Reads `options` (the scenario's, or its block for one controller: options_for) named
  /// `path` in messages ("options" or "options.orca").
  OptionReader(const Scenario& scenario, const std::vector<OptionSpec>& specs, std::string source,
               const nlohmann::json& options, std::string path = "options")
      : scenario_(scenario), options_(options), specs_(specs), source_(std::move(source)), path_(std::move(path)) {}
  OptionReader(const Scenario& scenario, const std::vector<OptionSpec>& specs, std::string source)
      : OptionReader(scenario, specs, std::move(source), scenario.options) {}
  bool has(const std::string& key) const { return options_.contains(key); }
  double number(const std::string& key, double fallback) const;
  std::string choice(const std::string& key) const;  ///< the spec's first choice if not given
  bool boolean(const std::string& key, bool fallback) const;
  /// Throws InputError for options.key with this reader's source.
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;
  /// Checks every given option against the specs (unknown key, type, range, choice).
  void check_all(const std::string& controller) const;

 private:
  /// Where --set (or another override) gave option `key` ("--set", "options.kappa"), or null.
  /// A flat --set on blocks is in every block (apply_setting): "options.KEY" counts too.
  const std::pair<std::string, std::string>* override_of(const std::string& key) const;
  const Scenario& scenario_;
  const nlohmann::json& options_;
  const std::vector<OptionSpec>& specs_;
  std::string source_;
  std::string path_;
};

/// The options a scenario gives controller `name`: a scenario's options are either one flat
/// object (for the controller it runs) or, where every key is a controller's name, one block
/// per controller ({"orca": {...}, "lbf": {...}}: a controller without a block takes its
/// defaults), so that one scenario can give each controller its own. `path` is set to where
/// they are ("options" or "options.NAME").
const nlohmann::json& options_for(const Scenario& scenario, const std::string& name, std::string& path);
/// Whether `name` is a controller's (built-in or registered).
bool is_controller(const std::string& name);
/// Whether `options` are blocks: not empty, every key a controller's name, every value an object.
bool options_are_blocks(const nlohmann::json& options);
/// The same without the path (for an option's bound that reads another option).
inline const nlohmann::json& options_for(const Scenario& scenario, const std::string& name) {
  std::string path;
  return options_for(scenario, name, path);
}

struct ControllerInfo {
  std::string name;
  std::string summary;               ///< one line for `ftnav controllers` and the docs
  std::vector<OptionSpec> options;   ///< the keys it accepts in the scenario's "options"
  /// Makes the controller for a scenario from its checked options.
  std::function<std::unique_ptr<Controller>(const Scenario&, const OptionReader&)> make;
};

/// Every controller ftnav has: the library's, by name, then any registered since.
const std::vector<ControllerInfo>& controllers();

/// Adds a controller to the table. Throws std::invalid_argument if the name is taken.
void register_controller(ControllerInfo info);

/// The controller called `name` for `scenario`. Throws InputError (naming `source`) for an
/// unknown name, an option the controller does not take, or a bad option value.
std::unique_ptr<Controller> make_controller(const std::string& name, const Scenario& scenario,
                                            const std::string& source = "command line");

}  // namespace ftnav
