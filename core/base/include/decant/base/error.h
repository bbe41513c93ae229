// Decant's two kinds of failure.
//
// InputError: bad input from a caller or a file (a missing mesh, a malformed JSON field, an
// option out of range). Its message names the file or field, the value, and what was expected;
// front ends report it and exit with status 3.
//
// DECANT_DEMAND: a broken invariant inside core, i.e. a bug. Always on; aborts with the
// condition, the file and the line.
#pragma once

#include <stdexcept>
#include <string>

namespace decant {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

[[noreturn]] void DemandFailed(const char* condition, const char* file, int line);

}  // namespace decant

#define DECANT_DEMAND(condition)                                              \
  do {                                                                        \
    if (!(condition)) ::decant::DemandFailed(#condition, __FILE__, __LINE__); \
  } while (false)
