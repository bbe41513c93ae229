// The provenance hash, pinned: it is recorded in files (meshes' hashes in meta.json, models'
// weights and data hashes, checkpoints that --resume compares), so it must stay this function,
// bit for bit, on every platform and in every version.
//
// It is not quite the published FNV-1a 64: its offset basis is 1469598103934665603, the published
// 14695981039346656037 (0xcbf29ce484222325) without its last digit, so "" hashes to
// 14650fb0739d0383, not cbf29ce484222325, and "a" to 44bd8ad473cd9906, not af63dc4c8601ec8c. The
// prime is FNV's. Changing the basis now would change every hash already recorded, so the values
// below are today's; a change to them must be deliberate (and say what it does to recorded hashes).
#include "decant/base/hash.h"

#include <cstdint>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

namespace decant {
namespace {

std::string HashOf(const std::string& s) {
  Fnv1a h;
  h.Mix(s.data(), s.size());
  return h.Hex();
}

constexpr std::uint64_t kBasis = 1469598103934665603ull;  // see above
constexpr std::uint64_t kPrime = 1099511628211ull;        // FNV's 64-bit prime, 2^40 + 2^8 + 0xb3

TEST(Fnv1a, IsPinnedToTheValuesAlreadyRecorded) {
  EXPECT_EQ(Fnv1a().Hex(), "fnv1a64:14650fb0739d0383");  // the offset basis: nothing mixed
  EXPECT_EQ(HashOf(""), "fnv1a64:14650fb0739d0383");
  EXPECT_EQ(HashOf("a"), "fnv1a64:44bd8ad473cd9906");
  EXPECT_EQ(HashOf("foobar"), "fnv1a64:88fad7c0a8ff07f2");
  static_assert(kPrime == (1ull << 40) + (1ull << 8) + 0xb3);
}

TEST(Fnv1a, IsTheSameInPiecesAsAtOnceAndSeesEveryByte) {
  Fnv1a pieces;
  pieces.Mix("foo", 3);
  pieces.Mix("bar", 3);
  EXPECT_EQ(pieces.Hex(), HashOf("foobar"));
  EXPECT_NE(HashOf("foobar"), HashOf("foobaz"));
  EXPECT_NE(HashOf("ab"), HashOf("ba"));
  // Bytes above 127 are mixed as unsigned: 0xFF is not sign-extended.
  const unsigned char ff = 0xFF;
  Fnv1a h;
  h.Mix(&ff, 1);
  // FNV-1a's step, by hand: xor the byte in, then multiply, mod 2^64.
  const std::uint64_t expected = (kBasis ^ 0xFFull) * kPrime;
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(expected));
  EXPECT_EQ(h.Hex(), buf);
  EXPECT_EQ(h.Hex().size(), 8u + 16u);
}

}  // namespace
}  // namespace decant
