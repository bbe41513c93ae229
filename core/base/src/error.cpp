#include "decant/base/error.h"

#include <cstdio>
#include <cstdlib>

namespace decant {

void DemandFailed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "decant: internal error: DECANT_DEMAND(%s) failed at %s:%d\n", condition,
               file, line);
  std::abort();
}

}  // namespace decant
