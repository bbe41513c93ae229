// The provenance files beside derived images: labels/labels.json (how the thermal labels were
// made) and detections/<model>/detections.json (a colour detector's run), the same bytes to both.
#include "decant/dataset/derived_files.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  const auto bytes = decant::fuzz::Bytes(data, size);
  scratch.Fresh("seq/labels/labels.json", bytes);
  scratch.Write("seq/detections/fuzz/detections.json", bytes);
  const auto seq = scratch.dir() / "seq";
  decant::fuzz::ExpectOnlyInputErrors([&] { (void)decant::dataset::ReadLabelsProvenance(seq); });
  decant::fuzz::ExpectOnlyInputErrors(
      [&] { (void)decant::dataset::ReadDetectionsProvenance(seq, "fuzz"); });
  return 0;
}
