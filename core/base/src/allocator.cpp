#include "decant/base/allocator.h"

#if __has_include(<malloc.h>)
#include <malloc.h>  // defines __GLIBC__ (through features.h) where the C library is glibc
#endif

namespace decant {

bool TuneAllocator() {
#if defined(__GLIBC__)
  constexpr int kMmapThreshold = 32 << 20;   // glibc's own ceiling for its moving threshold
  constexpr int kTrimThreshold = 128 << 20;  // 64 MB was enough for the checkerboards, 32 not
  return mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1 &&
         mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1;
#else
  return false;
#endif
}

}  // namespace decant
