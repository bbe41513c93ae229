// groundtruth.csv, the Viterbi ground truth that training and evaluation read their volumes from.
#include "decant/dataset/derived_files.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Fresh("seq/groundtruth.csv", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors(
      [&] { (void)decant::dataset::ReadGroundTruthVolumes(scratch.dir() / "seq"); });
  return 0;
}
