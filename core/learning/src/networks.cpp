// The networks' public functions, without libtorch: each forwards to the plugin (backend.h).
#include <utility>

#include "backend.h"
#include "decant/base/error.h"
#include "model_file.h"

namespace decant::learning {
namespace fs = std::filesystem;

BlasReport CheckBlas() {
  return TheBackend().CheckBlas();
}

// The detector.

DetectorNet::DetectorNet(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DetectorNet::DetectorNet(const DetectorConfig& config, std::uint64_t seed) {
  config.Validate();
  impl_ = TheBackend().NewDetector(config, seed);
}

DetectorNet::~DetectorNet() = default;
DetectorNet::DetectorNet(DetectorNet&&) noexcept = default;
DetectorNet& DetectorNet::operator=(DetectorNet&&) noexcept = default;

namespace {
// model.json is read here, before the plugin is loaded: a directory that is not a model, or not of
// the architecture asked for, is refused without loading libtorch (0.5 s of CPU).
std::pair<nlohmann::json, DetectorConfig> ReadDetector(const fs::path& dir) {
  nlohmann::json model = ReadModelJson(dir, "detector");
  DetectorConfig config =
      DetectorConfig::FromJson(model, "'" + (dir / "model.json").string() + "'");
  return {std::move(model), std::move(config)};
}
}  // namespace

DetectorConfig DetectorNet::ReadConfig(const fs::path& dir) {
  return ReadDetector(dir).second;
}

DetectorNet DetectorNet::Load(const fs::path& dir) {
  auto [model, config] = ReadDetector(dir);
  return DetectorNet(TheBackend().LoadDetector(dir, config, std::move(model)));
}

DetectorNet DetectorNet::Load(const fs::path& dir, DetectorArch expected) {
  auto [model, config] = ReadDetector(dir);
  if (config.arch != expected)
    throw InputError("model '" + dir.string() + "': a '" + ToString(config.arch) +
                     "' detector; expected '" + ToString(expected) + "'");
  return DetectorNet(TheBackend().LoadDetector(dir, config, std::move(model)));
}

void DetectorNet::Save(const fs::path& dir, const nlohmann::json& info) const {
  impl_->Save(dir, info);
}
const DetectorConfig& DetectorNet::config() const {
  return impl_->config();
}
const nlohmann::json& DetectorNet::info() const {
  return impl_->info();
}
cv::Mat DetectorNet::Step(const cv::Mat& bgr) {
  return impl_->Step(bgr);
}
void DetectorNet::Reset() {
  impl_->Reset();
}
std::int64_t DetectorNet::parameter_count() const {
  return impl_->parameter_count();
}
std::string DetectorNet::WeightsHash() const {
  return impl_->WeightsHash();
}

// The volume network.

VolumeNet::VolumeNet(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

VolumeNet::VolumeNet(const VolumeNetConfig& config, std::uint64_t seed) {
  config.Validate();
  impl_ = TheBackend().NewVolume(config, seed);
}

VolumeNet::~VolumeNet() = default;
VolumeNet::VolumeNet(VolumeNet&&) noexcept = default;
VolumeNet& VolumeNet::operator=(VolumeNet&&) noexcept = default;

VolumeNetConfig VolumeNet::ReadConfig(const fs::path& dir) {
  return VolumeNetConfig::FromJson(ReadModelJson(dir, "volume"),
                                   "'" + (dir / "model.json").string() + "'");
}

VolumeNet VolumeNet::Load(const fs::path& dir) {
  nlohmann::json model = ReadModelJson(dir, "volume");
  const VolumeNetConfig config =
      VolumeNetConfig::FromJson(model, "'" + (dir / "model.json").string() + "'");
  return VolumeNet(TheBackend().LoadVolume(dir, config, std::move(model)));
}

void VolumeNet::Save(const fs::path& dir, const nlohmann::json& info) const {
  impl_->Save(dir, info);
}
const VolumeNetConfig& VolumeNet::config() const {
  return impl_->config();
}
const nlohmann::json& VolumeNet::info() const {
  return impl_->info();
}
const std::vector<std::vector<double>>& VolumeNet::confusion() const {
  return impl_->confusion();
}
void VolumeNet::SetConfusion(std::vector<std::vector<double>> counts) {
  impl_->SetConfusion(std::move(counts));
}
std::vector<double> VolumeNet::Step(const cv::Mat& input) {
  return impl_->Step(input);
}
void VolumeNet::Reset() {
  impl_->Reset();
}
void VolumeNet::CopyTowerFrom(const VolumeNet& other) {
  impl_->CopyTowerFrom(*other.impl_);
}
std::int64_t VolumeNet::parameter_count() const {
  return impl_->parameter_count();
}
std::string VolumeNet::WeightsHash() const {
  return impl_->WeightsHash();
}

std::vector<std::vector<double>> ObservationCounts(const VolumeNet& net) {
  if (!net.confusion().empty()) return net.confusion();
  const auto k = static_cast<std::size_t>(net.config().classes);
  return std::vector<std::vector<double>>(k, std::vector<double>(k, 0.0));
}

// Training.

DetectorTrainResult TrainDetector(DetectorNet& net, const std::vector<DetectorSequence>& data,
                                  const DetectorTrainOptions& options, const fs::path& model_dir,
                                  bool resume,
                                  const std::function<void(const DetectorTrainProgress&)>& progress,
                                  const std::atomic<bool>* cancel) {
  return TheBackend().TrainDetector(net, data, options, model_dir, resume, progress, cancel);
}

DetectorTrainResult TrainVolume(VolumeNet& net, const std::vector<VolumeSequence>& data,
                                const VolumeTrainOptions& options, const fs::path& model_dir,
                                bool resume,
                                const std::function<void(const DetectorTrainProgress&)>& progress,
                                const std::atomic<bool>* cancel) {
  return TheBackend().TrainVolume(net, data, options, model_dir, resume, progress, cancel);
}

VolumeRun RunVolumeNet(VolumeNet& net, const std::vector<VolumeSequence>& data,
                       const std::function<void(int, int)>& progress) {
  return TheBackend().RunVolumeNet(net, data, progress);
}

}  // namespace decant::learning
