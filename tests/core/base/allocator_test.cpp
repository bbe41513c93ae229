#include "decant/base/allocator.h"

#include <malloc.h>

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

namespace decant {
namespace {

// An image's worth of memory (8 MB, over glibc's default mmap threshold of 128 kB) comes from the
// heap, and the heap keeps it once it is freed, for the next image to reuse without faulting in
// fresh pages. Without the settings it was mapped on its own and unmapped at its free.
TEST(Allocator, AnImagesMemoryComesFromTheHeapAndStaysThereOnceFreed) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sanitizer's allocator takes no settings";
#else
  ASSERT_TRUE(TuneAllocator());
  const struct mallinfo2 before = mallinfo2();
  constexpr std::size_t kBytes = 8u << 20;
  auto* block = static_cast<char*>(std::malloc(kBytes));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBytes);
  const struct mallinfo2 held = mallinfo2();
  EXPECT_EQ(held.hblkhd, before.hblkhd) << "the block was mapped on its own";
  EXPECT_GE(held.arena, before.arena + kBytes);
  std::free(block);
  const struct mallinfo2 after = mallinfo2();
  EXPECT_EQ(after.arena, held.arena) << "the heap gave the freed block back to the system";
  EXPECT_GE(after.fordblks, kBytes);
#endif
}

}  // namespace
}  // namespace decant
