#include "decant/learning/volume_net.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "checkpoint.h"
#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "model_file.h"
#include "volume_module.h"

namespace decant::learning {
namespace fs = std::filesystem;
namespace nn = torch::nn;

// The module.

namespace {
nn::Conv2d Conv(int in, int out, int kernel) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).padding(kernel / 2));
}
}  // namespace

VolumeModuleImpl::VolumeModuleImpl(const VolumeNetConfig& c) : config(c) {
  tower = register_module("tower", Tower(Channels(c.inputs)));
  const int side = c.input_size_px / 8;
  const int features = kTowerChannels * side * side;
  if (c.arch == VolumeArch::kMultiFrame)
    fuse = register_module("fuse", Conv(kTowerChannels * c.window, kTowerChannels, 5));
  if (c.arch == VolumeArch::kLstm)
    lstm = register_module("lstm", nn::LSTMCell(nn::LSTMCellOptions(features, kVolumeHidden)));
  else
    fc1 = register_module("fc1", nn::Linear(features, kVolumeHidden));
  fc2 = register_module("fc2", nn::Linear(kVolumeHidden, kVolumeHidden));
  fc3 = register_module("fc3", nn::Linear(kVolumeHidden, c.classes));
  dropout = register_module("dropout", nn::Dropout(nn::DropoutOptions(kVolumeDropout)));
}

torch::Tensor VolumeModuleImpl::Fully(torch::Tensor x, bool skip_first) {
  if (!skip_first) x = dropout(torch::relu(fc1(x.flatten(1))));
  x = dropout(torch::relu(fc2(x)));
  return fc3(x);
}

torch::Tensor VolumeModuleImpl::ForwardClip(const torch::Tensor& clip) {
  const auto b = clip.size(0), t = clip.size(1);
  const torch::Tensor features =
      tower(clip.reshape({b * t, clip.size(2), clip.size(3), clip.size(4)}));
  if (config.arch == VolumeArch::kCnn) return Fully(features, false).reshape({b, t, -1});
  if (config.arch == VolumeArch::kMultiFrame) {
    DECANT_DEMAND(t == config.window);
    // [B*T, 32, s, s] -> [B, T*32, s, s]: the window's frames side by side, oldest first.
    const torch::Tensor stacked =
        features.reshape({b, t * kTowerChannels, features.size(2), features.size(3)});
    return Fully(torch::relu(fuse(stacked)), false).reshape({b, 1, -1});
  }
  const torch::Tensor seq = features.reshape({b, t, -1});
  torch::Tensor h = torch::zeros({b, kVolumeHidden}), c = torch::zeros({b, kVolumeHidden});
  std::vector<torch::Tensor> logits;
  for (int64_t k = 0; k < t; ++k) {
    std::tie(h, c) = lstm(seq.select(1, k), std::make_tuple(h, c));
    logits.push_back(Fully(dropout(h), true));
  }
  return torch::stack(logits, 1);
}

torch::Tensor VolumeModuleImpl::ForwardStep(const torch::Tensor& frame, State& state) {
  const torch::Tensor features = tower(frame);
  if (config.arch == VolumeArch::kCnn) return Fully(features, false);
  if (config.arch == VolumeArch::kLstm) {
    if (!state.h.defined()) {
      state.h = torch::zeros({1, kVolumeHidden});
      state.c = torch::zeros({1, kVolumeHidden});
    }
    std::tie(state.h, state.c) = lstm(features.flatten(1), std::make_tuple(state.h, state.c));
    return Fully(state.h, true);
  }
  // The window's members are the newest frame and every stride-th before it: keep that span of
  // tower outputs, the first frame standing in for those before the sequence began.
  const std::size_t span = static_cast<std::size_t>((config.window - 1) * config.window_stride + 1);
  if (state.recent.empty())
    state.recent.assign(span, features);
  else {
    state.recent.push_back(features);
    state.recent.pop_front();
  }
  std::vector<torch::Tensor> window;
  for (std::size_t i = 0; i < span; i += config.window_stride)
    window.push_back(state.recent[i]);
  return Fully(torch::relu(fuse(torch::cat(window, 1))), false);
}

// The network.

std::unique_ptr<VolumeNet::Impl> TorchBackend::NewVolume(const VolumeNetConfig& config,
                                                         std::uint64_t seed) const {
  torch::manual_seed(seed);
  auto net = std::make_unique<TorchVolumeNet>();
  net->config_ = config;
  net->module = VolumeModule(config);
  net->module->eval();
  return net;
}

std::unique_ptr<VolumeNet::Impl> TorchBackend::LoadVolume(const fs::path& dir,
                                                          const VolumeNetConfig& config,
                                                          nlohmann::json model) const {
  const fs::path weights = dir / "weights.pt";
  auto net = std::make_unique<TorchVolumeNet>();
  net->config_ = config;
  net->module = VolumeModule(config);
  net->confusion_ = ReadConfusion(model, config.classes, "'" + (dir / "model.json").string() + "'");
  if (!fs::is_regular_file(weights))
    throw InputError("model '" + dir.string() + "': no weights.pt");
  LoadWeights(
      *net->module, weights,
      "a '" + config.Name() + "' volume network of input " + std::to_string(config.input_size_px));
  net->module->eval();
  net->info_ = std::move(model);
  return net;
}

void TorchVolumeNet::Save(const fs::path& dir, const nlohmann::json& info) {
  fs::create_directories(dir);
  std::ostringstream bytes;
  torch::save(module, bytes);
  WriteFileAtomically(dir / "weights.pt", bytes.str());
  nlohmann::json j = info.is_object() ? info : nlohmann::json::object();
  const nlohmann::json c = config_.ToJson();  // kept: items() views it
  for (const auto& [k, v] : c.items())
    j[k] = v;
  j["kind"] = "volume";
  j["variant"] = config_.Name();
  j["format_version"] = kModelFormatVersion;
  j["normalisation"] = {
      {"channels", ToString(config_.inputs)}, {"scale", 1.0 / 255.0}, {"mean", 0.5}, {"std", 0.25}};
  j["parameters"] = parameter_count();
  j["weights_hash"] = WeightsHash();
  if (!confusion_.empty()) j["confusion"] = confusion_;
  WriteJsonFile(dir / "model.json", j);
  info_ = std::move(j);
}

std::vector<double> TorchVolumeNet::Step(const cv::Mat& input) {
  const VolumeNetConfig& c = config_;
  const int channels = Channels(c.inputs);
  if (input.type() != CV_8UC(channels) || input.rows != c.input_size_px ||
      input.cols != c.input_size_px)
    throw InputError("volume network '" + c.Name() + "': expected an input of " +
                     std::to_string(channels) + " 8-bit channels, " +
                     std::to_string(c.input_size_px) + " px square (see MakeVolumeInput)");
  torch::NoGradGuard no_grad;
  const torch::Tensor logits =
      module->ForwardStep(ToInput({&input}, c.input_size_px, channels), state);
  const torch::Tensor p = torch::softmax(logits.to(torch::kDouble), 1).squeeze(0).contiguous();
  std::vector<double> out(p.data_ptr<double>(), p.data_ptr<double>() + p.numel());
  for (double v : out)
    if (!std::isfinite(v)) return std::vector<double>(out.size(), NAN);
  return out;
}

void TorchVolumeNet::CopyTowerFrom(const VolumeNet::Impl& other_impl) {
  const auto& other = static_cast<const TorchVolumeNet&>(other_impl);
  const VolumeNetConfig &a = config_, &b = other.config_;
  // The tower is convolutions alone, whose weights fit a crop of any size; the channels must
  // be the same.
  if (a.inputs != b.inputs)
    throw InputError("tower of '" + b.Name() + "': another input than this '" + a.Name() + "'");
  torch::NoGradGuard no_grad;
  const auto from = other.module->tower->named_parameters();
  for (auto& p : module->tower->named_parameters())
    p.value().copy_(from[p.key()]);
}

std::int64_t TorchVolumeNet::parameter_count() const {
  return ParameterCount(*module);
}

std::string TorchVolumeNet::WeightsHash() const {
  return ParametersHash(*module);
}

}  // namespace decant::learning
