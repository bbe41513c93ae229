// Training the model-free volume networks (the paper's section V-C): softmax loss over the volume
// classes, Adam with the paper's learning rate 1e-4, first pre-training on the middle of each
// sequence, where the volume changes, then on frames from the whole sequence. The single-frame
// CNN sees frames, the multi-frame CNN each frame with its window, the LSTM-CNN clips of
// consecutive frames from zero state. Targets are the reference volumes given (the ground truth,
// never the simulator's truth: see eval::LoadVolumeFrames).
//
// Checkpoints, resume and cancel as the detectors' (see detector_training.h): a run resumed from
// a checkpoint ends with the same weights as one that was never interrupted.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "decant/learning/detector_training.h"
#include "decant/learning/volume_net.h"

namespace decant::learning {

// One sequence: the network's input per frame (MakeVolumeInput's) and its reference volume.
struct VolumeSequence {
  std::string id;
  std::vector<cv::Mat> input;
  std::vector<double> volume_ml;
};

struct VolumeTrainOptions {
  VolumeNetConfig net;
  int iterations = 2000;            // in all, pre-training included; >= 1
  double pretrain_fraction = 0.25;  // of the iterations, on the frames where the volume changes
  // Frames (single-frame CNN), windows (multi-frame) or clips (LSTM) per iteration; 0 takes the
  // paper's: 32 frames, 5 windows, 5 clips. [0, 64]
  int batch = 0;
  int unroll = 32;  // the LSTM's clip length, the paper's 32; [1, 64]
  double learning_rate = 1e-4;
  // 0: the paper's softmax loss on the volume's class. > 0: the same loss against a Gaussian of
  // this many classes around it, so that a class next to the right one costs less than one far
  // off (the classes are ordered; this learns faster). [0, 10]
  double label_sigma_classes = 0.0;
  // Every sample mirrored left-right half the time (the colour input also jittered in gain and
  // level, as the detectors' training does).
  bool augment = true;
  std::uint64_t seed = 1;
  double checkpoint_every_s = 180.0;
  int threads = 0;

  int EffectiveBatch() const;
  void Validate() const;
  nlohmann::json ToJson() const;
};

// Trains `net` in place (see TrainDetector for `resume`, checkpoints, progress and cancel). The
// progress is DetectorTrainProgress, with `pretraining` meaning the middles of the sequences.
DetectorTrainResult TrainVolume(
    VolumeNet& net, const std::vector<VolumeSequence>& data, const VolumeTrainOptions& options,
    const std::filesystem::path& model_dir, bool resume,
    const std::function<void(const DetectorTrainProgress&)>& progress = {},
    const std::atomic<bool>* cancel = nullptr);

std::string VolumeDataHash(const std::vector<VolumeSequence>& data);

// The frames of a sequence where the volume is changing: from the first that is `margin_ml`
// above the first frame's to the last that is `margin_ml` below the last frame's, widened by
// `pad` frames; empty (first > last) when it never changes.
struct FrameRange {
  int first = 0, last = -1;
};
FrameRange ChangingFrames(const std::vector<double>& volume_ml, double margin_ml = 3.0,
                          int pad = 15);

// What the network says over whole sequences, run as it runs live (from a reset, frame after
// frame): per sequence the expected volume per frame, and over all frames the soft confusion
// counts[k][j] (network class k, reference class j) that VolumeNet::SetConfusion keeps.
struct VolumeRun {
  std::vector<std::vector<double>> expected_ml;  // per sequence, per frame
  std::vector<std::vector<double>> confusion;
  double rmse_ml = 0.0;  // of the expected volume against the reference, over all frames
  double ms_per_frame = 0.0;
};
VolumeRun RunVolumeNet(VolumeNet& net, const std::vector<VolumeSequence>& data,
                       const std::function<void(int, int)>& progress = {});

}  // namespace decant::learning
