// The C library's allocator, set for a working set of camera images. Call it first thing in a
// program's main.
#pragma once

namespace decant {

// glibc's allocator by default gives a freed block over its mmap threshold, and the free top of
// its heap over its trim threshold, back to the system at once, so the next image of that size
// faults in fresh pages that the kernel zeroes. Finding checkerboards allocated and freed its
// images so often that half its time went there (ten simulated thermal views: 8.9 -> 4.5 s of
// CPU, 438 000 -> 30 000 page faults). Blocks under 32 MB now come from the heap, and the heap
// keeps up to 128 MB free at its top. The engine still returns what it can after each pour
// (malloc_trim). Returns false where the allocator is not glibc's, or did not take the settings
// (a sanitizer's).
bool TuneAllocator();

}  // namespace decant
