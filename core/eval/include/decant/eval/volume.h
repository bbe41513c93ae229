// The model-free volume networks over recorded sequences: their inputs (a colour detector's
// detections, written beside the sequence by `decant-cli detect`, cropped around the located
// container with the colour or depth image when the network takes it) and their targets (the
// sequence's ground truth, groundtruth.csv; never the simulator's truth).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "decant/dataset/derived_files.h"
#include "decant/eval/pipeline.h"
#include "decant/learning/volume_training.h"
#include "decant/perception/liquid_detector.h"

namespace decant::eval {

// Every frame's network input (learning::MakeVolumeInput) from detections/<detections>/ and its
// ground-truth volume. Throws InputError naming what to run first when the detections or the
// ground truth are missing, or when they do not cover every frame.
//
// Cached beside the sequence, in SEQ/cache/volume-<detections>-<inputs>-<size>px.bin: one line
// of JSON (format "decant-volume-cache", version, inputs, size_px, roi, frames, signature), then
// every frame's input, then the volumes as doubles. The signature hashes meta.json, frames.csv,
// groundtruth.csv and the detections' detections.json: new detections or a new ground truth
// rebuild it.
learning::VolumeSequence LoadVolumeFrames(const SequenceContext& context,
                                          const std::string& detections,
                                          const learning::VolumeNetConfig& config,
                                          const perception::RoiOptions& roi = {},
                                          const std::function<void(int, int)>& progress = {},
                                          bool* cached = nullptr);
inline constexpr int kVolumeCacheVersion = 1;

// The paper's Figure 6: RMSE (ml) per method as bars, the model-based methods in a left panel
// and the model-free networks in a right one, coloured by their inputs (detections red, with
// colour green, with depth blue).
struct RmseBar {
  std::string method;  // "model-based-thermal", "mf-det", ...
  double rmse_ml = 0.0;
};
void WriteRmsePlot(const std::filesystem::path& png, const std::string& title,
                   const std::vector<RmseBar>& bars);

}  // namespace decant::eval
