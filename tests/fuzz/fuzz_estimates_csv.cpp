// estimates/<name>.csv, a volume estimate per frame: what the GUI's plot, the catalog and the
// label export read.
#include "decant/dataset/derived_files.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Fresh("seq/estimates/fuzz.csv", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors([&] {
    (void)decant::dataset::ReadEstimates(
        decant::dataset::EstimatesPath(scratch.dir() / "seq", "fuzz"));
  });
  return 0;
}
