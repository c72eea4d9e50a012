// The table of controllers. A new controller is one new file and one line here.
#include "controllers/registry.hpp"

#include <cmath>

#include "ftnav/error.hpp"

namespace ftnav {

namespace {

using Factory = std::unique_ptr<Controller> (*)(const Scenario&, const OptionReader&);

struct Entry {
  const char* name;
  const char* summary;
  std::vector<std::string> options;
  Factory make;
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> all = {
      {"lbf-paper", "the paper's controller (eq. 5), literally: gradient term + gamma v_j",
       {"neighbor_velocity"}, make_lbf_paper},
      {"gradient", "the paper's gradient term alone, -k1 ||g||^(alpha-1) g (ablation)", {},
       make_gradient},
      {"lbf", "well-posed: the paper's barrier and rate as constraints, exact neighbour velocities",
       {"neighbor_velocity", "kappa", "v_max", "max_speed", "deadlock_window", "deadlock_progress", "nominal", "clearance_radius"}, make_lbf},
      {"orca", "Optimal Reciprocal Collision Avoidance (van den Berg et al. 2011), as RVO2",
       {"neighbor_dist", "max_neighbors", "time_horizon", "time_horizon_obst", "max_speed", "pref_speed", "radius"},
       make_orca},
      {"cbf-qp", "safety barrier certificates (Wang, Ames, Egerstedt 2017): per-agent QP, -2 dx^T u <= gamma h^3",
       {"k_nom", "max_speed", "gamma", "exponent", "sensing_radius", "discrete_guard",
        "deadlock_window", "detour_angle", "detour_spread"}, make_cbf_qp},
      {"apf", "artificial potential field (Khatib 1986): attraction to the goal, repulsion within rho0",
       {"k_att", "attractive_radius", "k_rep", "rho0", "rho_floor", "max_speed"}, make_apf},
  };
  return all;
}

std::string quoted_list(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "\"" : ", \"") + x + "\"";
  return s;
}

}  // namespace

std::string OptionReader::choice(const std::string& key, const std::string& fallback,
                                 const std::vector<std::string>& allowed) const {
  if (!has(key)) return fallback;
  const auto& j = options_[key];
  if (!j.is_string()) throw InputError(source_, "options." + key, "expected a string");
  const std::string value = j.get<std::string>();
  if (std::find(allowed.begin(), allowed.end(), value) == allowed.end())
    throw InputError(source_, "options." + key,
                     "\"" + value + "\" is not one of " + quoted_list(allowed));
  return value;
}

double OptionReader::number(const std::string& key, double fallback, double lo, double hi) const {
  if (!has(key)) return fallback;
  const auto& j = options_[key];
  if (!j.is_number()) throw InputError(source_, "options." + key, "expected a number");
  const double x = j.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi)
    throw InputError(source_, "options." + key,
                     "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

void OptionReader::fail(const std::string& key, const std::string& problem) const {
  throw InputError(source_, "options." + key, problem);
}

bool OptionReader::boolean(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const auto& j = options_[key];
  if (!j.is_boolean()) throw InputError(source_, "options." + key, "expected true or false");
  return j.get<bool>();
}

const std::vector<ControllerInfo>& controllers() {
  static const std::vector<ControllerInfo> all = [] {
    std::vector<ControllerInfo> out;
    for (const Entry& e : entries()) {
      out.push_back({e.name, e.summary, e.options, [f = e.make](const Scenario& s) {
                       return f(s, OptionReader(s.options, "scenario"));
                     }});
    }
    return out;
  }();
  return all;
}

std::unique_ptr<Controller> make_controller(const std::string& name, const Scenario& scenario,
                                            const std::string& source) {
  std::vector<std::string> names;
  for (const Entry& e : entries()) {
    names.push_back(e.name);
    if (name != e.name) continue;
    for (const auto& [key, value] : scenario.options.items()) {
      if (std::find(e.options.begin(), e.options.end(), key) != e.options.end()) continue;
      const std::string hint = nearest_name(key, e.options);
      throw InputError(source, "options." + key,
                       "not an option of controller " + name +
                           (hint.empty() ? (e.options.empty() ? " (it takes none)"
                                                              : " (options: " + quoted_list(e.options) + ")")
                                         : " (did you mean \"" + hint + "\"?)"));
    }
    return e.make(scenario, OptionReader(scenario.options, source));
  }
  const std::string hint = nearest_name(name, names);
  throw InputError(source, "controller",
                   "unknown controller \"" + name + "\"" +
                       (hint.empty() ? " (known: " + quoted_list(names) + ")"
                                     : " (did you mean \"" + hint + "\"?)"));
}

}  // namespace ftnav
