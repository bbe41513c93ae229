// Inside the plugin only: its backend (backend.h). Each part is defined beside what it runs:
// the networks in detector_net.cpp and volume_net.cpp, the trainers in detector_training.cpp and
// volume_training.cpp, the rest in torch_backend.cpp.
#pragma once

#include "backend.h"

namespace decant::learning {

class TorchBackend final : public Backend {
 public:
  std::unique_ptr<DetectorNet::Impl> NewDetector(const DetectorConfig& config,
                                                 std::uint64_t seed) const override;
  std::unique_ptr<DetectorNet::Impl> LoadDetector(const std::filesystem::path& model_dir,
                                                  const DetectorConfig& config,
                                                  nlohmann::json model) const override;
  std::unique_ptr<VolumeNet::Impl> NewVolume(const VolumeNetConfig& config,
                                             std::uint64_t seed) const override;
  std::unique_ptr<VolumeNet::Impl> LoadVolume(const std::filesystem::path& model_dir,
                                              const VolumeNetConfig& config,
                                              nlohmann::json model) const override;
  void SetThreads(int threads) const override;
  BlasReport CheckBlas() const override;
  DetectorTrainResult TrainDetector(
      DetectorNet& net, const std::vector<DetectorSequence>& data,
      const DetectorTrainOptions& options, const std::filesystem::path& model_dir, bool resume,
      const std::function<void(const DetectorTrainProgress&)>& progress,
      const std::atomic<bool>* cancel) const override;
  DetectorTrainResult TrainVolume(VolumeNet& net, const std::vector<VolumeSequence>& data,
                                  const VolumeTrainOptions& options,
                                  const std::filesystem::path& model_dir, bool resume,
                                  const std::function<void(const DetectorTrainProgress&)>& progress,
                                  const std::atomic<bool>* cancel) const override;
  VolumeRun RunVolumeNet(VolumeNet& net, const std::vector<VolumeSequence>& data,
                         const std::function<void(int, int)>& progress) const override;
};

}  // namespace decant::learning
