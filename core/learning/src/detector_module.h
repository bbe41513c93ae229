// Inside the learning module only: the detectors' torch modules, shared by the network and its
// trainer. Never included from a public header.
#pragma once

#include <deque>
#include <vector>

#include <torch/torch.h>

#include "decant/learning/detector_net.h"
#include "torch_backend.h"

namespace decant::learning {

// Conv 5x5 x4 (pooling after the first three) and a 17x17: 32 channels at 1/8 of the input.
// The detectors see BGR (3 channels); the volume networks 1, 2 or 4 (see volume_net.h).
struct TowerImpl : torch::nn::Module {
  explicit TowerImpl(int in_channels = 3);
  torch::Tensor forward(torch::Tensor x);
  torch::nn::Conv2d c1{nullptr}, c2{nullptr}, c3{nullptr}, c4{nullptr}, c5{nullptr};
};
TORCH_MODULE(Tower);

struct DetectorModuleImpl : torch::nn::Module {
  explicit DetectorModuleImpl(const DetectorConfig& config);

  // Logits [B, T, 2, H, W] for clips [B, T, 3, H, W], from zero state (the LSTM) or with the
  // first frame repeated before the clip (the multi-frame window).
  torch::Tensor ForwardClip(const torch::Tensor& clip);
  // One frame [B, 3, H, W] of a running sequence; the state lives in `state`.
  struct State {
    torch::Tensor h, c;                // kLstm
    std::deque<torch::Tensor> window;  // kMultiFrame: tower outputs, oldest first
  };
  torch::Tensor ForwardStep(const torch::Tensor& frame, State& state);

  torch::Tensor Head(const torch::Tensor& features);
  torch::Tensor LstmCell(const torch::Tensor& features, torch::Tensor& h, torch::Tensor& c);

  DetectorConfig config;
  Tower tower{nullptr};
  torch::nn::Conv2d r1{nullptr}, r2{nullptr}, r3{nullptr}, gates{nullptr};  // kLstm
  torch::nn::Conv2d fuse{nullptr};                                          // kMultiFrame
  torch::nn::Conv2d fc{nullptr};
  torch::nn::ConvTranspose2d deconv{nullptr};
};
TORCH_MODULE(DetectorModule);

// The plugin's detector network (backend.h): its torch module and running state.
struct TorchDetectorNet final : DetectorNet::Impl {
  void Save(const std::filesystem::path& model_dir, const nlohmann::json& info) override;
  const DetectorConfig& config() const override { return config_; }
  const nlohmann::json& info() const override { return info_; }
  cv::Mat Step(const cv::Mat& bgr) override;
  void Reset() override { state = {}; }
  std::int64_t parameter_count() const override;
  std::string WeightsHash() const override;

  DetectorConfig config_;
  DetectorModule module{nullptr};
  DetectorModuleImpl::State state;
  nlohmann::json info_ = nlohmann::json::object();
};
// What the trainer works on: a DetectorNet's impl is always the plugin's.
inline TorchDetectorNet& TorchOf(DetectorNet& net) {
  return static_cast<TorchDetectorNet&>(net.impl());
}

// 8-bit images of `channels` channels (already at the input size) as a normalised float tensor
// [N, channels, S, S]: (v / 255 - 0.5) / 0.25.
torch::Tensor ToInput(const std::vector<const cv::Mat*>& images, int size, int channels = 3);

inline constexpr int kTowerChannels = 32;
inline constexpr int kLstmChannels = 20;

}  // namespace decant::learning
