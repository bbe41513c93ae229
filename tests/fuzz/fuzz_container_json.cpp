// container.json, read and built into a solid and a cavity as `decant-cli containers` does.
#include "decant/geometry/container.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Reset();
  scratch.Write("cup/container.json", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors([&] {
    auto definition = decant::geometry::ReadContainerDefinition(scratch.dir() / "cup");
    const decant::geometry::Container container(std::move(definition));
    (void)container.cavity().capacity_ml();
  });
  return 0;
}
