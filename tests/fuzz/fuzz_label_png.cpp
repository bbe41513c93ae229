// A label PNG (labels/ or labels_edited/), read as the labels panel and `dataset export` read it.
#include "decant/dataset/label_layer.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Reset();
  scratch.Write("seq/labels/000000.png", decant::fuzz::Bytes(data, size));
  scratch.Write("seq/labels_edited/000001.png", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors([&] {
    const decant::dataset::LabelLayer layer(scratch.dir() / "seq");
    (void)layer.Original(0);
    (void)layer.Effective(1);
  });
  return 0;
}
