// The HMM's learned transition (train-transition's JSON), as `--transition` reads it.
#include "decant/estimation/hmm.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path =
      decant::fuzz::Scratch::Get().Fresh("transition.json", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors(
      [&] { (void)decant::estimation::TransitionModel::Load(path); });
  return 0;
}
