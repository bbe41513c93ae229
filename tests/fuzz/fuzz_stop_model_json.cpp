// The learned stop model (train-stop's JSON), as `pour --stop-model` reads it.
#include "decant/control/stop_model.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path =
      decant::fuzz::Scratch::Get().Fresh("stop_model.json", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors([&] { (void)decant::control::StopModel::Load(path); });
  return 0;
}
