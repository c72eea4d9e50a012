#include "ftnav/builtin.hpp"

#include "builtin_world.hpp"
#include "embedded.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>

#include "ftnav/error.hpp"
#include "ftnav/scenario_io.hpp"

namespace ftnav {

using nlohmann::json;

namespace {

// The paper's parameters (section V), shared by the families below.
json paper_parameters() {
  return json{{"dimension", 2}, {"R", 98.0},  {"r", 0.99},           {"d_c", 2.0},
              {"eps", 1e4},     {"alpha", 1.0 / 3.0}, {"k1", 10.0}, {"goal_tolerance", 1e-3},
              {"t_end", 60.0}};
}

// circle-N: N agents on a circle swapping to antipodes. The circle is R/2 = 49 m unless N
// agents need more room (neighbours 1.5 d_c apart); R grows to twice the circle.
json circle_family(long n) {
  json doc = paper_parameters();
  const double d_c = 2.0;
  const double needed = n > 1 ? 1.5 * d_c / (2.0 * std::sin(std::numbers::pi / static_cast<double>(n))) : 0.0;
  const double radius = std::max(49.0, needed);
  doc["name"] = "circle-" + std::to_string(n);
  doc["note"] = "Antipodal swap: " + std::to_string(n) +
                " agents evenly on a circle, each to the opposite point; paper parameters, k1 = 10.";
  doc["R"] = 2.0 * radius;
  doc["dt"] = 1e-3;
  doc["generator"] = {{"type", "circle"}, {"count", n}, {"radius", radius}};
  return doc;
}

// random-N(-SEED): N starts and goals uniform in the disk of R = max(98, 2.5 d_c sqrt(N)) m:
// the paper's disk while it holds N agents sparsely, a disk of the same sparseness beyond.
json random_family(long n, long seed) {
  json doc = paper_parameters();
  doc["name"] = "random-" + std::to_string(n) + "-" + std::to_string(seed);
  doc["note"] = "Random starts and goals, uniform in the disk, seed " + std::to_string(seed) +
                "; paper parameters, k1 = 10, dt = 2e-3 s as in Example 2.";
  doc["R"] = std::max(98.0, 2.5 * 2.0 * std::sqrt(static_cast<double>(n)));
  doc["seed"] = seed;
  doc["dt"] = 2e-3;
  doc["generator"] = {{"type", "random"}, {"count", n}};
  return doc;
}

// rvo2-circle-N: RVO2's Circle example (rvo2-circle, 250 agents on a circle of 200 m) at N
// agents: the circle's radius 0.8 N m keeps its spacing (5.03 m between neighbours), with its
// parameters: r = 1.5 m, dt = 0.25 s, max_speed 2 m/s for every controller, and for orca its
// neighbour search (10 within 15 m), horizons of 10 s and preferred speed 1 m/s. The work of
// RVO2's own benchmark, for `ftnav bench` (docs/performance.md).
json rvo2_circle_family(long n) {
  const double radius = 0.8 * static_cast<double>(n);
  json doc = {{"name", "rvo2-circle-" + std::to_string(n)},
              {"note", "RVO2's Circle example at " + std::to_string(n) + " agents: on a circle of radius " +
                           std::to_string(radius) + " m (0.8 N, the example's spacing), each to its antipode; "
                           "r = 1.5 m, d_c = 3.01 m, dt = 0.25 s, max_speed 2 m/s; orca with the example's "
                           "parameters (10 neighbours within 15 m, horizons 10 s, preferred speed 1 m/s)."},
              {"dimension", 2},
              {"R", radius + 10.0},
              {"r", 1.5},
              {"d_c", 3.01},
              {"goal_tolerance", 0.01},
              {"dt", 0.25},
              {"t_end", 1000.0},
              {"max_speed", 2.0},
              {"controller", "orca"},
              {"options",
               {{"orca",
                 {{"neighbor_dist", 15.0}, {"max_neighbors", 10}, {"time_horizon", 10.0},
                  {"time_horizon_obst", 10.0}, {"pref_speed", 1.0}}}}},
              {"fence", false},
              {"generator", {{"type", "circle"}, {"count", n}, {"radius", radius}}}};
  return doc;
}

}  // namespace

std::vector<BuiltinInfo> builtin_scenarios() {
  std::vector<BuiltinInfo> out;
  for (const auto& e : detail::embedded_scenarios()) {
    const json doc = json::parse(e.json);
    std::string note = doc.value("note", "");
    out.push_back({e.name, note.substr(0, note.find(':'))});
  }
  out.push_back({"circle-N", "N agents on a circle, each to its antipode (paper parameters)"});
  out.push_back({"rvo2-circle-N", "RVO2's Circle at N agents (radius 0.8 N m, its parameters; for ftnav bench)"});
  out.push_back({"random-N", "N random starts and goals in the disk, seed 1 (paper parameters)"});
  out.push_back({"random-N-SEED", "the same with the given seed"});
  out.push_back({"rvo2-blocks", "RVO2's Blocks: four groups of 25 cross four square blocks (its parameters)"});
  out.push_back({"rvo2-roadmap", "RVO2's Roadmap: the same with routes on the visibility graph"});
  out.push_back({"doorway-N", "two groups of N/2 swap sides through an 8 m door in a wall"});
  out.push_back({"corridor-N", "two opposing streams of N/2 in a 10 m wide corridor"});
  out.push_back({"pillars-N", "N agents of radii 0.3-1.5 m among N/5 random circular pillars, seed 1"});
  out.push_back({"pillars-N-SEED", "the same with the given seed"});
  out.push_back({"boxes-N", "3D: N agents of radii 0.3-1.5 m among N/5 random boxes, seed 1"});
  out.push_back({"boxes-N-SEED", "the same with the given seed"});
  return out;
}

std::optional<json> builtin_document(const std::string& name) {
  for (const auto& e : detail::embedded_scenarios())
    if (name == e.name) return json::parse(e.json);
  static const std::regex circle(R"(circle-([1-9][0-9]{0,8}))");
  static const std::regex rvo2_circle(R"(rvo2-circle-([1-9][0-9]{0,8}))");
  static const std::regex random(R"(random-([1-9][0-9]{0,8})(?:-([0-9]{1,18}))?)");
  static const std::regex world(R"((doorway|corridor)-([1-9][0-9]{0,5}))");
  static const std::regex field(R"((pillars|boxes)-([1-9][0-9]{0,5})(?:-([0-9]{1,18}))?)");
  std::smatch m;
  if (name == "rvo2-blocks" || name == "rvo2-roadmap") return world_document(name, 100, 1);
  if (std::regex_match(name, m, world)) return world_document(m[1], std::stol(m[2]), 1);
  if (std::regex_match(name, m, field)) {
    std::optional<json> doc = world_document(m[1], std::stol(m[2]), m[3].matched ? std::stol(m[3]) : 1);
    if (doc && doc->is_null())
      throw InputError(name, "", "no room found for every start and goal among the obstacles (try fewer agents)");
    if (doc && !m[3].matched) (*doc)["name"] = name;
    return doc;
  }
  if (std::regex_match(name, m, circle)) return circle_family(std::stol(m[1]));
  if (std::regex_match(name, m, rvo2_circle)) return rvo2_circle_family(std::stol(m[1]));
  if (std::regex_match(name, m, random)) {
    json doc = random_family(std::stol(m[1]), m[2].matched ? std::stol(m[2]) : 1);
    if (!m[2].matched) doc["name"] = name;
    return doc;
  }
  return std::nullopt;
}

namespace {

// The text of a scenario file, read in blocks: a NUL byte (never in JSON text: /dev/zero, a
// binary file) or more than kMaxScenarioBytes is refused at once, before the rest is read;
// a failed read is an IoError (exit 1), not malformed JSON.
std::string read_text(std::ifstream& in, const std::string& path) {
  constexpr std::size_t kBlock = 1 << 20;
  std::string text, block(kBlock, '\0');
  for (;;) {
    in.read(block.data(), static_cast<std::streamsize>(kBlock));
    const auto got = static_cast<std::size_t>(in.gcount());
    if (in.bad()) throw IoError(path + ": cannot read");
    const std::size_t nul = block.find('\0');
    if (nul < got)
      throw InputError(path, "", "not a JSON text: a NUL byte at offset " + std::to_string(text.size() + nul));
    text.append(block, 0, got);
    if (text.size() > kMaxScenarioBytes)
      throw InputError(path, "", "larger than " + std::to_string(kMaxScenarioBytes >> 20) + " MiB: not read");
    if (got < kBlock) break;
  }
  return text;
}

}  // namespace

json load_document(const std::string& name_or_path, std::string& source) {
  std::error_code ec;
  if (std::filesystem::is_directory(name_or_path, ec))
    throw IoError(name_or_path + ": is a directory, not a scenario file");
  std::ifstream in(name_or_path, std::ios::binary);
  if (in) {
    source = name_or_path;
    return parse_json(read_text(in, name_or_path), source);
  }
  if (auto doc = builtin_document(name_or_path)) {
    source = "built-in " + name_or_path;
    return *doc;
  }
  std::vector<std::string> names;
  for (const auto& b : builtin_scenarios()) names.push_back(b.name);
  const std::string hint = nearest_name(name_or_path, names);
  throw InputError(name_or_path, "", "no such file or built-in scenario" +
                                         (hint.empty() ? std::string(" (see: ftnav scenarios)")
                                                       : " (did you mean \"" + hint + "\"?)"));
}

// The one way in (scenario_io.hpp): the document of a file or built-in, resolved.
Scenario resolve_scenario(const std::string& name_or_path, const Overrides& overrides) {
  std::string source;
  return resolve_document(load_document(name_or_path, source), source, overrides);
}

}  // namespace ftnav
