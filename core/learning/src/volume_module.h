// Inside the learning module only: the volume networks' torch module, shared by the network and
// its trainer. Never included from a public header.
#pragma once

#include <deque>
#include <vector>

#include <torch/torch.h>

#include "decant/learning/volume_net.h"
#include "detector_module.h"

namespace decant::learning {

inline constexpr int kVolumeHidden = 256;  // the paper's fully connected and LSTM gate widths
inline constexpr double kVolumeDropout = 0.1;

struct VolumeModuleImpl : torch::nn::Module {
  explicit VolumeModuleImpl(const VolumeNetConfig& config);

  // Logits [B, T, classes] for clips [B, T, C, S, S]. The single-frame CNN sees each frame
  // alone; the LSTM-CNN runs the clip from zero state; the multi-frame CNN takes the clip as one
  // window (T = window, oldest first) and gives [B, 1, classes].
  torch::Tensor ForwardClip(const torch::Tensor& clip);

  struct State {
    torch::Tensor h, c;                // kLstm
    std::deque<torch::Tensor> recent;  // kMultiFrame: tower outputs, oldest first
  };
  // One frame [1, C, S, S] of a running sequence: logits [1, classes].
  torch::Tensor ForwardStep(const torch::Tensor& frame, State& state);

  torch::Tensor Fully(torch::Tensor x, bool skip_first);  // the 3 layers (or the last 2)

  VolumeNetConfig config;
  Tower tower{nullptr};
  torch::nn::Conv2d fuse{nullptr};    // kMultiFrame
  torch::nn::LSTMCell lstm{nullptr};  // kLstm, in place of fc1
  torch::nn::Linear fc1{nullptr}, fc2{nullptr}, fc3{nullptr};
  torch::nn::Dropout dropout{nullptr};
};
TORCH_MODULE(VolumeModule);

// The plugin's volume network (backend.h): its torch module, running state and confusion.
struct TorchVolumeNet final : VolumeNet::Impl {
  void Save(const std::filesystem::path& model_dir, const nlohmann::json& info) override;
  const VolumeNetConfig& config() const override { return config_; }
  const nlohmann::json& info() const override { return info_; }
  const std::vector<std::vector<double>>& confusion() const override { return confusion_; }
  void SetConfusion(std::vector<std::vector<double>> counts) override {
    confusion_ = std::move(counts);
  }
  std::vector<double> Step(const cv::Mat& input) override;
  void Reset() override { state = {}; }
  void CopyTowerFrom(const VolumeNet::Impl& other) override;
  std::int64_t parameter_count() const override;
  std::string WeightsHash() const override;

  VolumeNetConfig config_;
  VolumeModule module{nullptr};
  VolumeModuleImpl::State state;
  std::vector<std::vector<double>> confusion_;
  nlohmann::json info_ = nlohmann::json::object();
};
inline TorchVolumeNet& TorchOf(VolumeNet& net) {
  return static_cast<TorchVolumeNet&>(net.impl());
}

}  // namespace decant::learning
