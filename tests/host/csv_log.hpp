#pragma once
// The scenario runner's CSV logs read back by the host tests: every column by its header name,
// every cell numeric; rows shorter than the header (none in a complete log) are skipped.
#include <doctest/doctest.h>

#include <cstddef>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace wbc::test {

struct CsvLog {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;

  /// The column called `name`; the test fails if there is none.
  const std::vector<double>& operator[](const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return columns[i];
    FAIL("no column " << name);
    return columns.front();
  }
};

inline std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) cells.push_back(cell);
  return cells;
}

inline CsvLog readCsvLog(const std::string& path) {
  CsvLog log;
  std::ifstream f(path);
  REQUIRE_MESSAGE(f.good(), "cannot read " << path);
  std::string line;
  std::getline(f, line);
  log.names = splitCsvLine(line);
  log.columns.resize(log.names.size());
  while (std::getline(f, line)) {
    const std::vector<std::string> cells = splitCsvLine(line);
    if (cells.size() < log.names.size()) continue;
    for (std::size_t i = 0; i < log.names.size(); ++i) log.columns[i].push_back(std::stod(cells[i]));
  }
  return log;
}

}  // namespace wbc::test
