// Training the colour detectors on thermal labels (the paper's section V-B): softmax loss per
// pixel, Adam with the paper's learning rate 1e-4, first pre-training on crops of liquid, then on
// the whole input. The LSTM-CNN is unrolled over clips of consecutive frames from zero state; the
// multi-frame CNN sees each frame with the window before it; the single-frame CNN sees frames.
//
// The samples are in memory, already cropped and resized to the network's input (see
// eval::LoadDetectorFrames). Training checkpoints every few minutes into the model directory
// (checkpoint.pt, checkpoint_optimizer.pt, checkpoint.json), and a run resumed from a checkpoint
// ends with the same weights as one that was never interrupted (same seed, same data, same
// thread count). A cancel flag (Ctrl-C in decant-cli) stops at the next iteration with a
// checkpoint written.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "decant/learning/detector_net.h"

namespace decant::learning {

// One sequence's frames at the network's input size: BGR (CV_8UC3) and the label (CV_8UC1,
// non-zero = liquid), in order.
struct DetectorSequence {
  std::string id;
  std::vector<cv::Mat> bgr;
  std::vector<cv::Mat> label;
};

struct DetectorTrainOptions {
  DetectorConfig net;
  int iterations = 2000;            // in all, pre-training included; >= 1
  double pretrain_fraction = 0.25;  // of the iterations, on crops of liquid; [0, 1]
  int batch = 4;                    // clips (or frames, single-frame CNN) per iteration; [1, 64]
  int unroll = 8;                   // frames per clip for the LSTM-CNN and multi-frame CNN; [1, 64]
  double learning_rate = 1e-4;      // Adam's, the paper's; (0, 1)
  double liquid_weight = 1.0;       // the loss's weight on liquid pixels; [0.1, 100]
  // Each clip mirrored left-right half the time, and its colours scaled per channel by a gain
  // in [0.75, 1.25] and shifted by [-24, 24] levels (the same for every frame of the clip): the
  // simulator draws light and colours per pour, so this widens what a few pours show.
  bool augment = true;
  std::uint64_t seed = 1;
  double checkpoint_every_s = 180.0;  // (0, 86400]
  int threads = 0;                    // 0: the machine's cores

  void Validate() const;
  nlohmann::json ToJson() const;
};

struct DetectorTrainProgress {
  int iteration = 0;  // done
  int iterations = 0;
  double loss = 0.0;  // running mean over the last 20 iterations
  double iterations_per_s = 0.0;
  double eta_s = 0.0;
  bool pretraining = false;
};

struct DetectorTrainResult {
  int iterations = 0;    // done, across resumes
  double seconds = 0.0;  // training time, across resumes
  bool cancelled = false;
  bool resumed = false;
  int resumed_from = 0;      // the checkpoint's iteration
  std::vector<double> loss;  // per iteration, across resumes
  double seconds_per_iteration = 0.0;
};

// Trains `net` in place. With `resume`, continues from the checkpoint in `model_dir` (refused
// with the reason when there is none or its options differ); otherwise starts from `net`'s
// weights. Checkpoints go to `model_dir`. Throws InputError for options out of range or no
// usable data.
DetectorTrainResult TrainDetector(
    DetectorNet& net, const std::vector<DetectorSequence>& data,
    const DetectorTrainOptions& options, const std::filesystem::path& model_dir, bool resume,
    const std::function<void(const DetectorTrainProgress&)>& progress = {},
    const std::atomic<bool>* cancel = nullptr);

// A stable hash of training data (ids and pixels), recorded with a model and its checkpoints.
std::string DetectorDataHash(const std::vector<DetectorSequence>& data);

// The BLAS libtorch multiplies with (the resolved path of libblas.so.3 as loaded in this process),
// and how long a 512x12800 by 12800x256 product takes (ms).
struct BlasReport {
  std::string library;
  bool optimised = false;  // OpenBLAS, BLIS or MKL rather than the reference BLAS
  double matmul_ms = 0.0;
};
BlasReport CheckBlas();

}  // namespace decant::learning
