// frames.csv of a recorded sequence (and the writer's torn last line), beside a valid meta.json.
#include <fstream>
#include <iterator>

#include "decant/dataset/sequence.h"
#include "fuzz_support.h"

namespace {

// A real recording's meta.json, from the seed corpus of fuzz_meta_json.
std::string ValidMeta() {
  std::ifstream in(DECANT_FUZZ_SOURCE_DIR "/corpus/meta_json/recorded.json");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string meta = ValidMeta();
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Reset();
  scratch.Write("seq/meta.json", meta);
  scratch.Write("seq/frames.csv", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors([&] {
    const decant::dataset::SequenceReader reader(scratch.dir() / "seq");
    (void)reader.duration_s();
    (void)reader.FrameAtTime(1.0);
    (void)reader.has_truth();
  });
  return 0;
}
