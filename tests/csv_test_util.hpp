// Reading the CSV text ftnav writes, for the tests of output.cpp and suite.cpp: fields of a
// line (no quoting: the tests' fields hold no comma) and lines of a text.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace ftnav::test {

inline std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

}  // namespace ftnav::test
