// labels_edited/scale_anchors.csv, the scale readings a person corrected.
#include "decant/dataset/label_layer.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Reset();
  scratch.Write("seq/labels_edited/scale_anchors.csv", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors([&] {
    const decant::dataset::LabelLayer layer(scratch.dir() / "seq");
    (void)layer.ScaleAnchors();
  });
  return 0;
}
