// The CSV files Decant writes (frames.csv, control.csv, groundtruth.csv, estimates/*.csv), read
// by their header's column names, so that a test does not break, or silently read another
// column, when a column is added. Comma-separated, no quoting (Decant writes none).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace decant::testing {

class CsvTable {
 public:
  // The first line is the header; empty lines are skipped. Throws std::runtime_error naming the
  // file when it cannot be read or has no header.
  static CsvTable Read(const std::filesystem::path& file);
  static CsvTable Parse(const std::string& text, const std::string& what = "csv");

  const std::vector<std::string>& header() const { return header_; }
  bool Has(const std::string& column) const;
  // Data rows, the header not counted.
  std::size_t size() const { return rows_.size(); }
  bool empty() const { return rows_.empty(); }

  // The cell of data row `row` (0 is the first after the header) in `column`. Throws
  // std::runtime_error naming the file, the column and the header when there is no such column,
  // and the row when it has no such cell.
  const std::string& At(std::size_t row, const std::string& column) const;
  // The same cell as a number; throws std::runtime_error when it is not one.
  double Number(std::size_t row, const std::string& column) const;
  // The last row's cell, as text and as a number.
  const std::string& Last(const std::string& column) const;
  double LastNumber(const std::string& column) const;
  // A whole column as numbers.
  std::vector<double> Numbers(const std::string& column) const;

 private:
  std::size_t Index(const std::string& column) const;

  std::string what_;
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace decant::testing
