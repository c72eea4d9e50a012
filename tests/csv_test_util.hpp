// Reading the CSV text ftnav writes, for the tests of output.cpp and suite.cpp: fields of a
// line (split: no quoting, for fields without a comma; split_quoted: RFC 4180, as
// suite.cpp's tables quote "random-20, 5 m/s"), lines of a text, rows as column -> value.
#pragma once

#include <map>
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

// fields of one line, a quoted field holding commas and doubled quotes
inline std::vector<std::string> split_quoted(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t k = 0; k < line.size(); ++k) {
    const char c = line[k];
    if (c == '"' && quoted && k + 1 < line.size() && line[k + 1] == '"') out.back() += line[++k];
    else if (c == '"') quoted = !quoted;
    else if (c == ',' && !quoted) out.emplace_back();
    else out.back() += c;
  }
  return out;
}

// every data row of a CSV text (header first) as column -> value
inline std::vector<std::map<std::string, std::string>> csv_rows(const std::string& csv) {
  const std::vector<std::string> lines = lines_of(csv);
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  const std::vector<std::string> header = split_quoted(lines[0]);
  for (std::size_t l = 1; l < lines.size(); ++l) {
    const std::vector<std::string> cells = split_quoted(lines[l]);
    auto& row = rows.emplace_back();
    for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k) row[header[k]] = cells[k];
  }
  return rows;
}

}  // namespace ftnav::test
