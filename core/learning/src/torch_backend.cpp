// The libtorch plugin's backend (backend.h), and the one symbol libdecant_learning_torch.so
// exports.
#include <algorithm>
#include <thread>

#include <torch/torch.h>

#include "backend.h"
#include "detector_module.h"
#include "volume_module.h"

namespace decant::learning {
namespace {

class TorchBackend final : public Backend {
 public:
  std::unique_ptr<DetectorNet::Impl> NewDetector(const DetectorConfig& config,
                                                 std::uint64_t seed) const override {
    return NewTorchDetector(config, seed);
  }
  std::unique_ptr<DetectorNet::Impl> LoadDetector(
      const std::filesystem::path& model_dir) const override {
    return LoadTorchDetector(model_dir);
  }
  std::unique_ptr<VolumeNet::Impl> NewVolume(const VolumeNetConfig& config,
                                             std::uint64_t seed) const override {
    return NewTorchVolume(config, seed);
  }
  std::unique_ptr<VolumeNet::Impl> LoadVolume(
      const std::filesystem::path& model_dir) const override {
    return LoadTorchVolume(model_dir);
  }
  void SetThreads(int threads) const override {
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    torch::set_num_threads(threads);
  }
  BlasReport CheckBlas() const override { return TorchCheckBlas(); }
  DetectorTrainResult TrainDetector(
      DetectorNet& net, const std::vector<DetectorSequence>& data,
      const DetectorTrainOptions& options, const std::filesystem::path& model_dir, bool resume,
      const std::function<void(const DetectorTrainProgress&)>& progress,
      const std::atomic<bool>* cancel) const override {
    return TorchTrainDetector(net, data, options, model_dir, resume, progress, cancel);
  }
  DetectorTrainResult TrainVolume(VolumeNet& net, const std::vector<VolumeSequence>& data,
                                  const VolumeTrainOptions& options,
                                  const std::filesystem::path& model_dir, bool resume,
                                  const std::function<void(const DetectorTrainProgress&)>& progress,
                                  const std::atomic<bool>* cancel) const override {
    return TorchTrainVolume(net, data, options, model_dir, resume, progress, cancel);
  }
  VolumeRun RunVolumeNet(VolumeNet& net, const std::vector<VolumeSequence>& data,
                         const std::function<void(int, int)>& progress) const override {
    return TorchRunVolumeNet(net, data, progress);
  }
};

}  // namespace

const Backend& TheBackend() {
  static const TorchBackend backend;
  return backend;
}

}  // namespace decant::learning

extern "C" __attribute__((visibility("default"))) const decant::learning::Backend*
decant_learning_torch_backend(int* version) {
  *version = decant::learning::kBackendVersion;
  return &decant::learning::TheBackend();
}
