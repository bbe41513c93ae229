// model.json of a network's model directory: what DetectorNet::Load and VolumeNet::Load read
// before the weights (the header, the configuration, a volume model's confusion counts). The
// input's first byte picks the kind: 'V' a volume network, anything else a detector. The weights
// themselves go to libtorch, which this build cannot link (tests/fuzz/README.md).
#include "decant/learning/detector_net.h"
#include "decant/learning/volume_net.h"
#include "fuzz_support.h"
#include "model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace l = decant::learning;
  const bool volume = size > 0 && data[0] == 'V';
  const auto& scratch = decant::fuzz::Scratch::Get();
  const std::string_view bytes = decant::fuzz::Bytes(data, size);
  const auto file = scratch.Fresh("model/model.json", bytes.substr(size > 0 ? 1 : 0));
  decant::fuzz::ExpectOnlyInputErrors([&] {
    const nlohmann::json j = l::ReadModelJson(file.parent_path(), volume ? "volume" : "detector");
    const std::string where = "'" + file.string() + "'";
    if (volume) {
      const l::VolumeNetConfig config = l::VolumeNetConfig::FromJson(j, where);
      (void)l::ReadConfusion(j, config.classes, where);
    } else {
      (void)l::DetectorConfig::FromJson(j, where);
    }
  });
  return 0;
}
