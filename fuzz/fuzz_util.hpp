// What the fuzz targets share (fuzz/*_fuzz.cpp, docs/reliability.md).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "ftnav/error.hpp"

namespace ftnav::fuzz {

// Documents that are valid but merely big (10^8 generated agents, a fence of 10^6) are slow,
// not wrong: the target skips large generators and gives a large automatic fence a small
// explicit count instead, so that runs measure the reader, not allocation. Beyond 10^8 fence
// agents the document is left as it is: the reader must refuse it before making any.
inline double number_or(const nlohmann::json& doc, const char* key, double fallback) {
  return doc.contains(key) && doc[key].is_number() ? doc[key].get<double>() : fallback;
}

inline bool shrink(nlohmann::json& doc) {
  if (!doc.is_object()) return true;
  auto big = [](const nlohmann::json& obj, const char* key, double limit) {
    return obj.is_object() && obj.contains(key) && obj[key].is_number() && obj[key].get<double>() > limit;
  };
  if (doc.contains("generator") && big(doc["generator"], "count", 64)) return false;
  if (doc.contains("fence") && big(doc["fence"], "count", 64)) return false;
  const bool automatic = !doc.contains("fence") || doc["fence"] == true ||
                         (doc["fence"].is_object() && !doc["fence"].contains("count"));
  if (automatic) {
    // about 2 pi R / w fence agents in 2D, 4 pi R^2 / (0.63 w^2) in 3D, w = d_c + 2 radius
    const double r = number_or(doc, "r", 0.99);
    const double radius = doc.contains("fence") && doc["fence"].is_object() ? number_or(doc["fence"], "radius", r) : r;
    const double ratio = number_or(doc, "R", 98.0) / (number_or(doc, "d_c", 2.0) + 2.0 * radius);
    const double estimate = number_or(doc, "dimension", 2) == 3 ? 20.0 * ratio * ratio : 6.3 * ratio;
    if (estimate > 64 && estimate < 2e8) {
      if (doc.contains("fence") && doc["fence"].is_object()) doc["fence"]["count"] = 16;
      else doc["fence"] = {{"count", 16}};
    }
  }
  return true;
}

[[noreturn]] inline void fail(const char* target, const char* what, const std::string& detail) {
  std::fprintf(stderr, "%s: %s\n%s\n", target, what, detail.c_str());
  std::abort();
}

// An InputError must be the CLI's one line: "<source>: <field>: <problem>".
inline void one_line(const char* target, const InputError& e) {
  const std::string what = e.what();
  if (what.find('\n') != std::string::npos) fail(target, "multi-line InputError", what);
}

// The input cut at its NUL bytes: at most `parts` pieces, the last holding the rest.
inline std::vector<std::string_view> split_nul(std::string_view input, std::size_t parts) {
  std::vector<std::string_view> out;
  while (out.size() + 1 < parts) {
    const std::size_t nul = input.find('\0');
    if (nul == std::string_view::npos) break;
    out.push_back(input.substr(0, nul));
    input.remove_prefix(nul + 1);
  }
  out.push_back(input);
  return out;
}

// '\n'-separated lines (settings).
inline std::vector<std::string> lines(std::string_view rest) {
  std::vector<std::string> out;
  while (!rest.empty()) {
    const std::size_t nl = rest.find('\n');
    out.emplace_back(rest.substr(0, nl));
    if (nl == std::string_view::npos) break;
    rest.remove_prefix(nl + 1);
  }
  return out;
}

}  // namespace ftnav::fuzz
