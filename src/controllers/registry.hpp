// Private to the library: what each controller file provides to the registry.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ftnav/controller.hpp"

namespace ftnav {

/// Typed access to a scenario's "options" object, with field paths in errors.
class OptionReader {
 public:
  OptionReader(const nlohmann::json& options, std::string source)
      : options_(options), source_(std::move(source)) {}
  bool has(const std::string& key) const { return options_.contains(key); }
  /// A string option that must be one of `allowed`.
  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& allowed) const;
  /// A finite number option in [lo, hi].
  double number(const std::string& key, double fallback, double lo, double hi) const;
  bool boolean(const std::string& key, bool fallback) const;
  /// Throws InputError for options.key with this reader's source.
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

 private:
  const nlohmann::json& options_;
  std::string source_;
};

// One factory per controller file.
std::unique_ptr<Controller> make_lbf_paper(const Scenario&, const OptionReader&);
std::unique_ptr<Controller> make_gradient(const Scenario&, const OptionReader&);
std::unique_ptr<Controller> make_lbf(const Scenario&, const OptionReader&);
std::unique_ptr<Controller> make_orca(const Scenario&, const OptionReader&);
std::unique_ptr<Controller> make_cbf_qp(const Scenario&, const OptionReader&);
std::unique_ptr<Controller> make_apf(const Scenario&, const OptionReader&);

}  // namespace ftnav
