// Inside the learning module only: the border between what every program links (torch-free) and
// the libtorch plugin (libdecant_learning_torch.so), which is loaded with dlopen the first time
// a network is made, loaded or trained. A program that never runs a network never loads
// libtorch: that costs 0.6 s of start-up and about 280 shared libraries a process.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "decant/learning/detector_net.h"
#include "decant/learning/detector_training.h"
#include "decant/learning/volume_net.h"
#include "decant/learning/volume_training.h"

namespace decant::learning {

// A detector network's weights and state, held in the plugin.
struct DetectorNet::Impl {
  virtual ~Impl() = default;
  virtual void Save(const std::filesystem::path& model_dir, const nlohmann::json& info) = 0;
  virtual const DetectorConfig& config() const = 0;
  virtual const nlohmann::json& info() const = 0;
  virtual cv::Mat Step(const cv::Mat& bgr) = 0;
  virtual void Reset() = 0;
  virtual std::int64_t parameter_count() const = 0;
  virtual std::string WeightsHash() const = 0;
};

// A volume network's, likewise.
struct VolumeNet::Impl {
  virtual ~Impl() = default;
  virtual void Save(const std::filesystem::path& model_dir, const nlohmann::json& info) = 0;
  virtual const VolumeNetConfig& config() const = 0;
  virtual const nlohmann::json& info() const = 0;
  virtual const std::vector<std::vector<double>>& confusion() const = 0;
  virtual void SetConfusion(std::vector<std::vector<double>> counts) = 0;
  virtual std::vector<double> Step(const cv::Mat& input) = 0;
  virtual void Reset() = 0;
  virtual void CopyTowerFrom(const Impl& other) = 0;  // `other` is the plugin's too
  virtual std::int64_t parameter_count() const = 0;
  virtual std::string WeightsHash() const = 0;
};

// What the plugin does; the public functions of the same names forward here, having made the
// checks that need no libtorch (a model's model.json and configuration are read by the caller).
class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::unique_ptr<DetectorNet::Impl> NewDetector(const DetectorConfig& config,
                                                         std::uint64_t seed) const = 0;
  // `model` is the directory's model.json, `config` read from it.
  virtual std::unique_ptr<DetectorNet::Impl> LoadDetector(const std::filesystem::path& model_dir,
                                                          const DetectorConfig& config,
                                                          nlohmann::json model) const = 0;
  virtual std::unique_ptr<VolumeNet::Impl> NewVolume(const VolumeNetConfig& config,
                                                     std::uint64_t seed) const = 0;
  virtual std::unique_ptr<VolumeNet::Impl> LoadVolume(const std::filesystem::path& model_dir,
                                                      const VolumeNetConfig& config,
                                                      nlohmann::json model) const = 0;
  virtual void SetThreads(int threads) const = 0;
  virtual BlasReport CheckBlas() const = 0;
  virtual DetectorTrainResult TrainDetector(
      DetectorNet& net, const std::vector<DetectorSequence>& data,
      const DetectorTrainOptions& options, const std::filesystem::path& model_dir, bool resume,
      const std::function<void(const DetectorTrainProgress&)>& progress,
      const std::atomic<bool>* cancel) const = 0;
  virtual DetectorTrainResult TrainVolume(
      VolumeNet& net, const std::vector<VolumeSequence>& data, const VolumeTrainOptions& options,
      const std::filesystem::path& model_dir, bool resume,
      const std::function<void(const DetectorTrainProgress&)>& progress,
      const std::atomic<bool>* cancel) const = 0;
  virtual VolumeRun RunVolumeNet(VolumeNet& net, const std::vector<VolumeSequence>& data,
                                 const std::function<void(int, int)>& progress) const = 0;
};

// The plugin's backend. In a program: the plugin, loaded on the first call (backend_loader.cpp;
// throws InputError naming the file and the loader's reason when it cannot be loaded, or when it
// is of another build). Inside the plugin: its own.
const Backend& TheBackend();
// The backend if it is loaded already, without loading it; nullptr otherwise.
const Backend* LoadedBackend();

// The plugin's one exported symbol, a `const Backend* (*)(const char** build)`
// (decant/base/plugin.h, LoadBuiltPlugin). It gives the build of this border it was made with (the
// version and a hash of these headers, DECANT_BACKEND_ID, set by the build): a plugin of another
// build, whose classes may be laid out otherwise, is refused.
inline constexpr const char* kBackendSymbol = "decant_learning_torch_backend";

}  // namespace decant::learning
