// weights.pt of a network's model directory, beside the shipped CNN detector's own model.json:
// what DetectorNet::Load hands to libtorch's torch::load (a zip archive of pickled tensors) and
// then checks against the architecture. VolumeNet::Load reads its weights the same way; its
// model.json is fuzzed by model_json. Seeds: the shipped detector-cnn directory. libtorch is not
// instrumented, so libFuzzer sees no coverage inside it: this target mutates the real weights
// blindly, which is what a truncated download or a flipped bit on disk would do.
#include <fstream>
#include <iterator>
#include <vector>

#include "decant/learning/detector_net.h"
#include "fuzz_support.h"

// The seed weights are 1.6 MB, over libFuzzer's default 1 MB limit: ask for 2 MB before libFuzzer
// reads its flags (it parses argv after this call). The replay build does not call this.
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  static std::vector<char*> args(*argv, *argv + *argc);
  static char max_len[] = "-max_len=2097152";
  args.insert(args.begin() + 1, max_len);
  args.push_back(nullptr);
  *argc = static_cast<int>(args.size()) - 1;
  *argv = args.data();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string model_json = [] {
    std::ifstream in(DECANT_FUZZ_MODEL_DIR "/model.json", std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }();
  static const bool threads = (decant::learning::SetThreads(1), true);
  (void)threads;
  const auto& scratch = decant::fuzz::Scratch::Get();
  scratch.Reset();
  scratch.Write("model/model.json", model_json);
  scratch.Write("model/weights.pt", decant::fuzz::Bytes(data, size));
  decant::fuzz::ExpectOnlyInputErrors(
      [&] { (void)decant::learning::DetectorNet::Load(scratch.dir() / "model"); });
  return 0;
}
