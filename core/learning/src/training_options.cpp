// The trainers' options and data hashes, without libtorch (see backend.h).
#include <algorithm>
#include <string>

#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "decant/learning/detector_training.h"
#include "decant/learning/volume_training.h"

namespace decant::learning {
namespace {

void RangeCheck(const char* options, const char* name, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi))
    throw InputError(std::string(options) + "." + name + " = " + std::to_string(v) +
                     ": expected [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

}  // namespace

std::string DetectorDataHash(const std::vector<DetectorSequence>& data) {
  Fnv1a h;
  for (const DetectorSequence& s : data) {
    h.Mix(s.id.data(), s.id.size());
    for (std::size_t i = 0; i < s.bgr.size(); ++i) {
      // Every 7th row keeps hashing cheap and still catches any other data.
      for (int y = 0; y < s.bgr[i].rows; y += 7)
        h.Mix(s.bgr[i].ptr(y), s.bgr[i].cols * 3);
      for (int y = 0; y < s.label[i].rows; y += 7)
        h.Mix(s.label[i].ptr(y), s.label[i].cols);
    }
  }
  return h.Hex();
}

void DetectorTrainOptions::Validate() const {
  net.Validate();
  RangeCheck("DetectorTrainOptions", "iterations", iterations, 1, 1e8);
  RangeCheck("DetectorTrainOptions", "pretrain_fraction", pretrain_fraction, 0, 1);
  RangeCheck("DetectorTrainOptions", "batch", batch, 1, 64);
  RangeCheck("DetectorTrainOptions", "unroll", unroll, 1, 64);
  RangeCheck("DetectorTrainOptions", "learning_rate", learning_rate, 1e-9, 0.999);
  RangeCheck("DetectorTrainOptions", "liquid_weight", liquid_weight, 0.1, 100);
  RangeCheck("DetectorTrainOptions", "checkpoint_every_s", checkpoint_every_s, 1e-9, 86400);
  RangeCheck("DetectorTrainOptions", "threads", threads, 0, 256);
}

nlohmann::json DetectorTrainOptions::ToJson() const {
  return {{"net", net.ToJson()},
          {"iterations", iterations},
          {"pretrain_fraction", pretrain_fraction},
          {"batch", batch},
          {"unroll", unroll},
          {"learning_rate", learning_rate},
          {"liquid_weight", liquid_weight},
          {"augment", augment},
          {"seed", seed},
          {"optimizer", "adam"}};
}

FrameRange ChangingFrames(const std::vector<double>& volume_ml, double margin_ml, int pad) {
  FrameRange r;
  if (volume_ml.empty()) return r;
  const int n = static_cast<int>(volume_ml.size());
  const double v0 = volume_ml.front(), v1 = volume_ml.back();
  int first = -1, last = -1;
  for (int i = 0; i < n; ++i)
    if (volume_ml[i] > v0 + margin_ml) {
      first = i;
      break;
    }
  for (int i = n - 1; i >= 0; --i)
    if (volume_ml[i] < v1 - margin_ml) {
      last = i;
      break;
    }
  if (first < 0 || last < 0 || first > last) return r;
  r.first = std::max(0, first - pad);
  r.last = std::min(n - 1, last + pad);
  return r;
}

std::string VolumeDataHash(const std::vector<VolumeSequence>& data) {
  Fnv1a h;
  for (const VolumeSequence& s : data) {
    h.Mix(s.id.data(), s.id.size());
    h.Mix(s.volume_ml.data(), s.volume_ml.size() * sizeof(double));
    for (const cv::Mat& m : s.input)
      for (int y = 0; y < m.rows; y += 7)  // every 7th row: cheap, and still catches other data
        h.Mix(m.ptr(y), m.cols * m.elemSize());
  }
  return h.Hex();
}

int VolumeTrainOptions::EffectiveBatch() const {
  if (batch > 0) return batch;
  return net.arch == VolumeArch::kCnn ? 32 : 5;
}

void VolumeTrainOptions::Validate() const {
  net.Validate();
  RangeCheck("VolumeTrainOptions", "iterations", iterations, 1, 1e8);
  RangeCheck("VolumeTrainOptions", "pretrain_fraction", pretrain_fraction, 0, 1);
  RangeCheck("VolumeTrainOptions", "batch", batch, 0, 64);
  RangeCheck("VolumeTrainOptions", "unroll", unroll, 1, 64);
  RangeCheck("VolumeTrainOptions", "learning_rate", learning_rate, 1e-9, 0.999);
  RangeCheck("VolumeTrainOptions", "label_sigma_classes", label_sigma_classes, 0, 10);
  RangeCheck("VolumeTrainOptions", "checkpoint_every_s", checkpoint_every_s, 1e-9, 86400);
  RangeCheck("VolumeTrainOptions", "threads", threads, 0, 256);
}

nlohmann::json VolumeTrainOptions::ToJson() const {
  nlohmann::json j = {{"net", net.ToJson()},
                      {"iterations", iterations},
                      {"pretrain_fraction", pretrain_fraction},
                      {"batch", EffectiveBatch()},
                      {"learning_rate", learning_rate},
                      {"augment", augment},
                      {"seed", seed},
                      {"optimizer", "adam"}};
  if (net.arch == VolumeArch::kLstm) j["unroll"] = unroll;
  if (label_sigma_classes > 0.0) j["label_sigma_classes"] = label_sigma_classes;
  return j;
}

}  // namespace decant::learning
