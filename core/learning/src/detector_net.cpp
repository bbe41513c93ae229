#include "decant/learning/detector_net.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "checkpoint.h"
#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/dataset/sequence.h"
#include "detector_module.h"
#include "model_file.h"

namespace decant::learning {
namespace fs = std::filesystem;
namespace nn = torch::nn;

namespace {

nn::Conv2d Conv(int in, int out, int kernel) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).padding(kernel / 2));
}

}  // namespace

TowerImpl::TowerImpl(int in_channels) {
  c1 = register_module("c1", Conv(in_channels, kTowerChannels, 5));
  c2 = register_module("c2", Conv(kTowerChannels, kTowerChannels, 5));
  c3 = register_module("c3", Conv(kTowerChannels, kTowerChannels, 5));
  c4 = register_module("c4", Conv(kTowerChannels, kTowerChannels, 5));
  c5 = register_module("c5", Conv(kTowerChannels, kTowerChannels, 17));
}

torch::Tensor TowerImpl::forward(torch::Tensor x) {
  x = torch::max_pool2d(torch::relu(c1(x)), 2, 2);
  x = torch::max_pool2d(torch::relu(c2(x)), 2, 2);
  x = torch::max_pool2d(torch::relu(c3(x)), 2, 2);
  x = torch::relu(c4(x));
  return torch::relu(c5(x));
}

DetectorModuleImpl::DetectorModuleImpl(const DetectorConfig& c) : config(c) {
  tower = register_module("tower", Tower());
  int head_in = kTowerChannels;
  if (c.arch == DetectorArch::kLstm) {
    r1 = register_module("r1", Conv(kLstmChannels, kLstmChannels, 5));
    r2 = register_module("r2", Conv(kLstmChannels, kLstmChannels, 5));
    r3 = register_module("r3", Conv(kLstmChannels, kLstmChannels, 5));
    gates = register_module("gates", nn::Conv2d(nn::Conv2dOptions(kTowerChannels + kLstmChannels,
                                                                  4 * kLstmChannels, 1)));
    head_in = kLstmChannels;
  } else if (c.arch == DetectorArch::kMultiFrame) {
    fuse = register_module("fuse", Conv(kTowerChannels * c.window, kTowerChannels, 5));
  }
  fc = register_module("fc", nn::Conv2d(nn::Conv2dOptions(head_in, 64, 1)));
  deconv = register_module(
      "deconv", nn::ConvTranspose2d(nn::ConvTranspose2dOptions(64, 2, 16).stride(8).padding(4)));
}

torch::Tensor DetectorModuleImpl::Head(const torch::Tensor& features) {
  return deconv(torch::relu(fc(features)));
}

torch::Tensor DetectorModuleImpl::LstmCell(const torch::Tensor& features, torch::Tensor& h,
                                           torch::Tensor& c) {
  const torch::Tensor r = torch::relu(r3(torch::relu(r2(torch::relu(r1(h))))));
  const auto g = gates(torch::cat({features, r}, 1)).chunk(4, 1);
  const torch::Tensor i = torch::sigmoid(g[0]), f = torch::sigmoid(g[1]), o = torch::sigmoid(g[2]),
                      u = torch::tanh(g[3]);
  c = f * c + i * u;
  h = o * torch::tanh(c);
  return h;
}

torch::Tensor DetectorModuleImpl::ForwardClip(const torch::Tensor& clip) {
  const auto b = clip.size(0), t = clip.size(1);
  const torch::Tensor flat = clip.reshape({b * t, clip.size(2), clip.size(3), clip.size(4)});
  const torch::Tensor features = tower(flat);
  const auto fs_ = features.size(2);
  const torch::Tensor seq = features.reshape({b, t, kTowerChannels, fs_, features.size(3)});
  std::vector<torch::Tensor> logits;
  logits.reserve(t);
  if (config.arch == DetectorArch::kCnn) {
    const torch::Tensor out = Head(features);
    return out.reshape({b, t, 2, out.size(2), out.size(3)});
  }
  if (config.arch == DetectorArch::kLstm) {
    torch::Tensor h = torch::zeros({b, kLstmChannels, fs_, features.size(3)});
    torch::Tensor c = torch::zeros_like(h);
    for (int64_t k = 0; k < t; ++k)
      logits.push_back(Head(LstmCell(seq.select(1, k), h, c)));
  } else {
    for (int64_t k = 0; k < t; ++k) {
      std::vector<torch::Tensor> window;
      for (int w = config.window - 1; w >= 0; --w)
        window.push_back(seq.select(1, std::max<int64_t>(0, k - w)));
      logits.push_back(Head(torch::relu(fuse(torch::cat(window, 1)))));
    }
  }
  return torch::stack(logits, 1);
}

torch::Tensor DetectorModuleImpl::ForwardStep(const torch::Tensor& frame, State& state) {
  const torch::Tensor features = tower(frame);
  if (config.arch == DetectorArch::kCnn) return Head(features);
  if (config.arch == DetectorArch::kLstm) {
    if (!state.h.defined()) {
      state.h = torch::zeros({frame.size(0), kLstmChannels, features.size(2), features.size(3)});
      state.c = torch::zeros_like(state.h);
    }
    return Head(LstmCell(features, state.h, state.c));
  }
  if (state.window.empty())
    for (int w = 0; w < config.window; ++w)
      state.window.push_back(features);
  else {
    state.window.push_back(features);
    state.window.pop_front();
  }
  return Head(torch::relu(
      fuse(torch::cat(std::vector<torch::Tensor>(state.window.begin(), state.window.end()), 1))));
}

torch::Tensor ToInput(const std::vector<const cv::Mat*>& images, int size, int channels) {
  torch::Tensor out = torch::empty({static_cast<int64_t>(images.size()), channels, size, size});
  float* dst = out.data_ptr<float>();
  const std::size_t plane = static_cast<std::size_t>(size) * size;
  for (std::size_t n = 0; n < images.size(); ++n) {
    const cv::Mat& m = *images[n];
    DECANT_DEMAND(m.type() == CV_8UC(channels) && m.rows == size && m.cols == size);
    float* base = dst + n * channels * plane;
    for (int y = 0; y < size; ++y) {
      const unsigned char* row = m.ptr<unsigned char>(y);
      for (int x = 0; x < size; ++x)
        for (int k = 0; k < channels; ++k)
          base[k * plane + static_cast<std::size_t>(y) * size + x] =
              (row[x * channels + k] / 255.0f - 0.5f) / 0.25f;
    }
  }
  return out;
}

std::unique_ptr<DetectorNet::Impl> TorchBackend::NewDetector(const DetectorConfig& config,
                                                             std::uint64_t seed) const {
  torch::manual_seed(seed);
  auto net = std::make_unique<TorchDetectorNet>();
  net->config_ = config;
  net->module = DetectorModule(config);
  net->module->eval();
  return net;
}

std::unique_ptr<DetectorNet::Impl> TorchBackend::LoadDetector(const fs::path& dir,
                                                              const DetectorConfig& config,
                                                              nlohmann::json model) const {
  const fs::path weights = dir / "weights.pt";
  auto net = std::make_unique<TorchDetectorNet>();
  net->config_ = config;
  net->module = DetectorModule(config);
  if (!fs::is_regular_file(weights))
    throw InputError("model '" + dir.string() + "': no weights.pt");
  LoadWeights(*net->module, weights,
              std::string("a '") + ToString(config.arch) + "' detector of input " +
                  std::to_string(config.input_size_px));
  net->module->eval();
  net->info_ = std::move(model);
  return net;
}

void TorchDetectorNet::Save(const fs::path& dir, const nlohmann::json& info) {
  fs::create_directories(dir);
  std::ostringstream bytes;
  torch::save(module, bytes);
  dataset::WriteFileAtomically(dir / "weights.pt", bytes.str());
  nlohmann::json j = info.is_object() ? info : nlohmann::json::object();
  const nlohmann::json c = config_.ToJson();
  for (const auto& [k, v] : c.items())
    j[k] = v;
  j["kind"] = "detector";
  j["format_version"] = kModelFormatVersion;
  j["normalisation"] = {{"channels", "bgr"}, {"scale", 1.0 / 255.0}, {"mean", 0.5}, {"std", 0.25}};
  j["parameters"] = parameter_count();
  j["weights_hash"] = WeightsHash();
  dataset::WriteFileAtomically(dir / "model.json", j.dump(2) + "\n");
  info_ = std::move(j);
}

cv::Mat TorchDetectorNet::Step(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw InputError("detector input: expected an 8-bit BGR image");
  const int s = config_.input_size_px;
  cv::Mat resized;
  if (bgr.rows == s && bgr.cols == s)
    resized = bgr;
  else
    cv::resize(bgr, resized, {s, s}, 0, 0, cv::INTER_AREA);
  torch::NoGradGuard no_grad;
  const torch::Tensor logits = module->ForwardStep(ToInput({&resized}, s), state);
  const torch::Tensor p = torch::softmax(logits, 1).select(1, 1).squeeze(0).contiguous();
  cv::Mat out(s, s, CV_32FC1);
  std::memcpy(out.data, p.data_ptr<float>(), sizeof(float) * s * s);
  return out;
}

std::int64_t TorchDetectorNet::parameter_count() const {
  return ParameterCount(*module);
}

std::string TorchDetectorNet::WeightsHash() const {
  return ParametersHash(*module);
}

}  // namespace decant::learning
