#include "support/csv_table.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "decant/base/csv.h"

namespace decant::testing {

CsvTable CsvTable::Read(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("csv '" + file.string() + "': cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return Parse(text.str(), "csv '" + file.string() + "'");
}

CsvTable CsvTable::Parse(const std::string& text, const std::string& what) {
  CsvTable t;
  t.what_ = what;
  std::istringstream in(text);
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (header) {
      t.header_ = SplitCsvRow(line);
      header = false;
    } else {
      t.rows_.push_back(SplitCsvRow(line));
    }
  }
  if (header) throw std::runtime_error(what + ": no header");
  return t;
}

bool CsvTable::Has(const std::string& column) const {
  for (const std::string& h : header_)
    if (h == column) return true;
  return false;
}

std::size_t CsvTable::Index(const std::string& column) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == column) return i;
  std::string names;
  for (const std::string& h : header_)
    names += (names.empty() ? "" : ",") + h;
  throw std::runtime_error(what_ + ": no column '" + column + "' in the header '" + names + "'");
}

const std::string& CsvTable::At(std::size_t row, const std::string& column) const {
  const std::size_t c = Index(column);
  if (row >= rows_.size())
    throw std::runtime_error(what_ + ": no data row " + std::to_string(row) + " (" +
                             std::to_string(rows_.size()) + " rows)");
  if (c >= rows_[row].size())
    throw std::runtime_error(what_ + ": data row " + std::to_string(row) + " has " +
                             std::to_string(rows_[row].size()) + " cells; no '" + column + "'");
  return rows_[row][c];
}

double CsvTable::Number(std::size_t row, const std::string& column) const {
  const std::string& cell = At(row, column);
  try {
    std::size_t used = 0;
    const double v = std::stod(cell, &used);
    if (used == cell.size()) return v;
  } catch (const std::exception&) {
  }
  throw std::runtime_error(what_ + ": data row " + std::to_string(row) + ", column '" + column +
                           "': '" + cell + "' is not a number");
}

const std::string& CsvTable::Last(const std::string& column) const {
  if (rows_.empty()) throw std::runtime_error(what_ + ": no data rows");
  return At(rows_.size() - 1, column);
}

double CsvTable::LastNumber(const std::string& column) const {
  if (rows_.empty()) throw std::runtime_error(what_ + ": no data rows");
  return Number(rows_.size() - 1, column);
}

std::vector<double> CsvTable::Numbers(const std::string& column) const {
  std::vector<double> values;
  values.reserve(rows_.size());
  for (std::size_t r = 0; r < rows_.size(); ++r)
    values.push_back(Number(r, column));
  return values;
}

}  // namespace decant::testing
