// Numbers as text, the two ways Decant writes them: Shortest for files that are read back (the
// fewest digits that read back as the same double: frames.csv, groundtruth.csv) and Fixed for
// people and logs (a set number of decimals: messages, control.csv). Both write "nan" for a NaN,
// which the readers take as missing, and "inf" / "-inf" for the infinities.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

namespace decant {

inline std::string NotFinite(double v) {
  return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
}

inline std::string Shortest(double v) {
  if (!std::isfinite(v)) return NotFinite(v);
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
  return std::string(buffer, end);
}

inline std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return NotFinite(v);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

}  // namespace decant
