// What every fuzz target shares (tests/fuzz/README.md). A target writes the fuzzer's bytes to
// the file a loader reads, in a scratch folder of its own, and calls the loader as a user's
// file would reach it. Decant's documented refusal (InputError: exit status 3 in the front
// ends) is the expected way out; any other exception escaping a loader is a finding, reported
// as a crash so that libFuzzer keeps the input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>

#include "decant/base/error.h"

namespace decant::fuzz {

// A folder for this process's inputs, made once, emptied between inputs by Reset().
class Scratch {
 public:
  static Scratch& Get();
  const std::filesystem::path& dir() const { return dir_; }
  // Removes everything inside the folder.
  void Reset() const;
  // Writes `bytes` to `dir()/name` (making sub-folders), returns the path.
  std::filesystem::path Write(const std::string& name, std::string_view bytes) const;
  // Reset(), then Write(): the one file a single-file loader reads.
  std::filesystem::path Fresh(const std::string& name, std::string_view bytes) const {
    Reset();
    return Write(name, bytes);
  }

 private:
  Scratch();
  std::filesystem::path dir_;
};

inline std::string_view Bytes(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// Runs `load`; InputError is the documented refusal. Anything else aborts with its message.
template <typename F>
void ExpectOnlyInputErrors(F&& load) {
  try {
    load();
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: a loader threw something other than InputError: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz: a loader threw a non-exception\n");
    std::abort();
  }
}

}  // namespace decant::fuzz
