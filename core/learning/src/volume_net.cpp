#include "decant/learning/volume_net.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "checkpoint.h"
#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "model_file.h"
#include "volume_module.h"

namespace decant::learning {
namespace fs = std::filesystem;
namespace nn = torch::nn;

cv::Mat EncodeDepth(const cv::Mat& depth_mm) {
  DECANT_DEMAND(depth_mm.type() == CV_16UC1);
  std::vector<std::uint16_t> valid;
  valid.reserve(depth_mm.total());
  for (int y = 0; y < depth_mm.rows; ++y) {
    const auto* row = depth_mm.ptr<std::uint16_t>(y);
    for (int x = 0; x < depth_mm.cols; ++x)
      if (row[x] > 0) valid.push_back(row[x]);
  }
  cv::Mat out(depth_mm.size(), CV_8UC1, cv::Scalar(0));
  if (valid.empty()) return out;
  std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
  const double median = valid[valid.size() / 2];
  for (int y = 0; y < depth_mm.rows; ++y) {
    const auto* row = depth_mm.ptr<std::uint16_t>(y);
    auto* dst = out.ptr<unsigned char>(y);
    for (int x = 0; x < depth_mm.cols; ++x)
      if (row[x] > 0)
        dst[x] = static_cast<unsigned char>(
            std::clamp(std::lround(128.0 + (row[x] - median) / 2.0), 1L, 255L));
  }
  return out;
}

cv::Mat MakeVolumeInput(VolumeInputs inputs, int size_px, const cv::Rect& roi,
                        const cv::Mat& detection, const cv::Mat& bgr, const cv::Mat& depth_mm) {
  if (detection.empty() || (detection.type() != CV_32FC1 && detection.type() != CV_8UC1))
    throw InputError("volume input: the detection must be CV_32FC1 in [0, 1] or CV_8UC1");
  if ((roi & cv::Rect({0, 0}, detection.size())) != roi || roi.empty())
    throw InputError("volume input: the region of interest lies outside the detection (" +
                     std::to_string(detection.cols) + "x" + std::to_string(detection.rows) + ")");
  const cv::Size size(size_px, size_px);
  std::vector<cv::Mat> planes(1);
  cv::Mat det = detection(roi);
  if (det.type() == CV_32FC1) {
    cv::Mat scaled;
    det.convertTo(scaled, CV_8UC1, 255.0);  // saturating; NaN becomes 0
    det = scaled;
  }
  cv::resize(det, planes[0], size, 0, 0, cv::INTER_AREA);
  if (inputs == VolumeInputs::kDetectionRgb) {
    if (bgr.type() != CV_8UC3 || bgr.size() != detection.size())
      throw InputError("volume input: the colour image must be 8-bit BGR of the detection's size");
    cv::Mat colour;
    cv::resize(bgr(roi), colour, size, 0, 0, cv::INTER_AREA);
    std::vector<cv::Mat> bgr_planes;
    cv::split(colour, bgr_planes);
    planes.insert(planes.end(), bgr_planes.begin(), bgr_planes.end());
  } else if (inputs == VolumeInputs::kDetectionDepth) {
    if (depth_mm.type() != CV_16UC1 || depth_mm.size() != detection.size())
      throw InputError(
          "volume input: the depth image must be 16-bit millimetres registered to the colour "
          "image (of the detection's size)");
    cv::Mat small;
    cv::resize(depth_mm(roi), small, size, 0, 0, cv::INTER_NEAREST);  // no blend across edges
    planes.push_back(EncodeDepth(small));
  }
  cv::Mat out;
  cv::merge(planes, out);
  return out;
}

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

VolumeNet::VolumeNet(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

VolumeNet::VolumeNet(const VolumeNetConfig& config, std::uint64_t seed) {
  config.Validate();
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>();
  impl_->config = config;
  impl_->module = VolumeModule(config);
  impl_->module->eval();
}

VolumeNet::~VolumeNet() = default;
VolumeNet::VolumeNet(VolumeNet&&) noexcept = default;
VolumeNet& VolumeNet::operator=(VolumeNet&&) noexcept = default;

VolumeNetConfig VolumeNetConfig::Read(const fs::path& dir) {
  return FromJson(ReadModelJson(dir, "volume"), "'" + (dir / "model.json").string() + "'");
}

VolumeNet VolumeNet::Load(const fs::path& dir) {
  const fs::path meta = dir / "model.json";
  const fs::path weights = dir / "weights.pt";
  nlohmann::json j = ReadModelJson(dir, "volume");
  auto impl = std::make_unique<Impl>();
  impl->config = VolumeNetConfig::FromJson(j, "'" + meta.string() + "'");
  impl->module = VolumeModule(impl->config);
  impl->confusion = ReadConfusion(j, impl->config.classes, "'" + meta.string() + "'");
  if (!fs::is_regular_file(weights))
    throw InputError("model '" + dir.string() + "': no weights.pt");
  LoadWeights(*impl->module, weights,
              "a '" + impl->config.Name() + "' volume network of input " +
                  std::to_string(impl->config.input_size_px));
  impl->module->eval();
  impl->info = std::move(j);
  return VolumeNet(std::move(impl));
}

void VolumeNet::Save(const fs::path& dir, const nlohmann::json& info) const {
  fs::create_directories(dir);
  std::ostringstream bytes;
  torch::save(impl_->module, bytes);
  WriteFileAtomically(dir / "weights.pt", bytes.str());
  nlohmann::json j = info.is_object() ? info : nlohmann::json::object();
  const nlohmann::json config = impl_->config.ToJson();  // kept: items() views it
  for (const auto& [k, v] : config.items())
    j[k] = v;
  j["kind"] = "volume";
  j["variant"] = impl_->config.Name();
  j["format_version"] = kModelFormatVersion;
  j["normalisation"] = {{"channels", ToString(impl_->config.inputs)},
                        {"scale", 1.0 / 255.0},
                        {"mean", 0.5},
                        {"std", 0.25}};
  j["parameters"] = parameter_count();
  j["weights_hash"] = WeightsHash();
  if (!impl_->confusion.empty()) j["confusion"] = impl_->confusion;
  WriteJsonFile(dir / "model.json", j);
  impl_->info = std::move(j);
}

const VolumeNetConfig& VolumeNet::config() const {
  return impl_->config;
}
const nlohmann::json& VolumeNet::info() const {
  return impl_->info;
}
const std::vector<std::vector<double>>& VolumeNet::confusion() const {
  return impl_->confusion;
}
void VolumeNet::SetConfusion(std::vector<std::vector<double>> counts) {
  impl_->confusion = std::move(counts);
}

std::vector<double> VolumeNet::Step(const cv::Mat& input) {
  const VolumeNetConfig& c = impl_->config;
  const int channels = Channels(c.inputs);
  if (input.type() != CV_8UC(channels) || input.rows != c.input_size_px ||
      input.cols != c.input_size_px)
    throw InputError("volume network '" + c.Name() + "': expected an input of " +
                     std::to_string(channels) + " 8-bit channels, " +
                     std::to_string(c.input_size_px) + " px square (see MakeVolumeInput)");
  torch::NoGradGuard no_grad;
  const torch::Tensor logits =
      impl_->module->ForwardStep(ToInput({&input}, c.input_size_px, channels), impl_->state);
  const torch::Tensor p = torch::softmax(logits.to(torch::kDouble), 1).squeeze(0).contiguous();
  std::vector<double> out(p.data_ptr<double>(), p.data_ptr<double>() + p.numel());
  for (double v : out)
    if (!std::isfinite(v)) return std::vector<double>(out.size(), NAN);
  return out;
}

std::vector<std::vector<double>> ObservationCounts(const VolumeNet& net) {
  if (!net.confusion().empty()) return net.confusion();
  const auto k = static_cast<std::size_t>(net.config().classes);
  return std::vector<std::vector<double>>(k, std::vector<double>(k, 0.0));
}

void VolumeNet::CopyTowerFrom(const VolumeNet& other) {
  const VolumeNetConfig &a = impl_->config, &b = other.impl_->config;
  // The tower is convolutions alone, whose weights fit a crop of any size; the channels must
  // be the same.
  if (a.inputs != b.inputs)
    throw InputError("tower of '" + b.Name() + "': another input than this '" + a.Name() + "'");
  torch::NoGradGuard no_grad;
  const auto from = other.impl_->module->tower->named_parameters();
  for (auto& p : impl_->module->tower->named_parameters())
    p.value().copy_(from[p.key()]);
}

void VolumeNet::Reset() {
  impl_->state = {};
}

std::int64_t VolumeNet::parameter_count() const {
  std::int64_t n = 0;
  for (const auto& p : impl_->module->parameters())
    n += p.numel();
  return n;
}

std::string VolumeNet::WeightsHash() const {
  Fnv1a h;
  for (const auto& p : impl_->module->parameters()) {
    const torch::Tensor t = p.detach().contiguous();
    h.Mix(t.data_ptr(), static_cast<std::size_t>(t.numel()) * t.element_size());
  }
  return h.Hex();
}

}  // namespace decant::learning
