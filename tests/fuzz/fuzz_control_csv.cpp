// control.csv of a recorded pour, as its error budget reads it, beside the pour's own meta.json
// and frames.csv (tests/fuzz/fixtures/pour/, a simulated pour).
#include <fstream>
#include <iterator>

#include "decant/eval/pour_budget.h"
#include "fuzz_support.h"

namespace {

std::string Fixture(const char* name) {
  std::ifstream in(std::string(DECANT_FUZZ_SOURCE_DIR "/fixtures/pour/") + name, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string meta = Fixture("meta.json"), frames = Fixture("frames.csv");
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Reset();
  scratch.Write("seq/meta.json", meta);
  scratch.Write("seq/frames.csv", frames);
  scratch.Write("seq/control.csv", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors(
      [&] { (void)decant::eval::ComputePourBudget(scratch.dir() / "seq"); });
  return 0;
}
