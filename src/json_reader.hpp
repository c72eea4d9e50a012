// Private to the library: reading one JSON object of a scenario document with every field
// checked and every failure naming its field path (src/scenario_io.cpp, src/world_io.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ftnav/error.hpp"

namespace ftnav::json_reader {

using nlohmann::json;

inline std::string type_name(const json& j) {
  if (j.is_number()) return "a number";
  if (j.is_string()) {  // the value too: --set k1=nan gives the string "nan"
    const std::string text = j.dump();
    return "a string " + (text.size() > 40 ? text.substr(0, 36) + "...\"" : text);
  }
  if (j.is_boolean()) return "a boolean";
  if (j.is_array()) return "an array";
  if (j.is_object()) return "an object";
  return "null";
}

inline std::string fmt(double x) {
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

// One JSON object being read: checks that it has no field outside `known` (suggesting the
// nearest valid name) and reads typed fields with their path for messages.
class ObjectReader {
 public:
  ObjectReader(const json& obj, std::string path, const std::string& source,
               std::vector<std::string> known)
      : obj_(obj), path_(std::move(path)), source_(source), known_(std::move(known)) {
    if (!obj_.is_object()) fail(path_, "expected an object, got " + type_name(obj_));
    for (const auto& [key, value] : obj_.items()) {
      if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
      std::string hint = nearest_name(key, known_);
      fail(at(key), "unknown field" + (hint.empty() ? "" : " (did you mean \"" + hint + "\"?)"));
    }
  }

  bool has(const std::string& key) const { return obj_.contains(key) && !obj_[key].is_null(); }
  const json& raw(const std::string& key) const { return obj_[key]; }
  std::string at(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw InputError(source_, field, problem);
  }

  double number(const std::string& key, double fallback) const {
    if (!has(key)) return fallback;
    const json& j = obj_[key];
    if (!j.is_number()) fail(at(key), "expected a number, got " + type_name(j));
    const double x = j.get<double>();
    if (!std::isfinite(x)) fail(at(key), "must be finite, got " + fmt(x));
    return x;
  }

  long integer(const std::string& key, long fallback) const {
    if (!has(key)) return fallback;
    const double x = number(key, 0.0);
    if (x != std::floor(x) || std::abs(x) > 9e15) fail(at(key), "expected an integer, got " + fmt(x));
    return static_cast<long>(x);
  }

  std::string string(const std::string& key, const std::string& fallback) const {
    if (!has(key)) return fallback;
    const json& j = obj_[key];
    if (!j.is_string()) fail(at(key), "expected a string, got " + type_name(j));
    return j.get<std::string>();
  }

 private:
  const json& obj_;
  std::string path_;
  const std::string& source_;
  std::vector<std::string> known_;
};

// A point of `dim` finite numbers at field `path`.
inline void read_point(const json& j, int dim, const std::string& path, const std::string& source,
                std::vector<double>& out) {
  if (!j.is_array()) throw InputError(source, path, "expected " + std::to_string(dim) +
                                                        " numbers, got " + type_name(j));
  if (static_cast<int>(j.size()) != dim)
    throw InputError(source, path, "expected " + std::to_string(dim) + " numbers, got " +
                                       std::to_string(j.size()));
  for (std::size_t k = 0; k < j.size(); ++k) {
    if (!j[k].is_number())
      throw InputError(source, path + "[" + std::to_string(k) + "]",
                       "expected a number, got " + type_name(j[k]));
    const double x = j[k].get<double>();
    if (!std::isfinite(x))
      throw InputError(source, path + "[" + std::to_string(k) + "]", "must be finite");
    out.push_back(x);
  }
}

// An array of points of `dim` finite numbers each at field `path`, flat.
inline std::vector<double> read_points(const json& j, int dim, const std::string& path, const std::string& source) {
  if (!j.is_array()) throw InputError(source, path, "expected an array of points, got " + type_name(j));
  std::vector<double> out;
  for (std::size_t k = 0; k < j.size(); ++k) read_point(j[k], dim, path + "[" + std::to_string(k) + "]", source, out);
  return out;
}

inline void require(bool ok, const ObjectReader& r, const std::string& key, const std::string& problem) {
  if (!ok) r.fail(r.at(key), problem);
}

}  // namespace ftnav::json_reader
