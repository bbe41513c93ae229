// One row of the comma-separated files Decant writes (frames.csv, control.csv, groundtruth.csv,
// estimates): cells split at every comma, a trailing comma giving a last, empty cell. No quoting:
// Decant writes none.
#pragma once

#include <sstream>
#include <string>
#include <vector>

namespace decant {

inline std::vector<std::string> SplitCsvRow(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ','))
    cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

}  // namespace decant
