// The colour detectors over recorded sequences: their training inputs (RGB crops around the
// located container with the effective labels: a person's correction where there is one, else the
// thermal label; never the simulator's truth), their detections written beside the sequence
// (detections/<model>/NNNNNN.png, P(liquid) as 8-bit, with detections.json for provenance), and
// the paper's precision-recall measures against the thermal labels and, when simulated, the true
// masks.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "decant/eval/pipeline.h"
#include "decant/learning/detector_net.h"
#include "decant/learning/detector_training.h"
#include "decant/perception/liquid_detector.h"

namespace decant::eval {

// The region the networks see in this sequence (from its located container); throws InputError
// with the locator's reason when the container was not found.
cv::Rect SequenceRoi(const SequenceContext& context, const perception::RoiOptions& options = {});

// Every frame's RGB crop (resized to `size_px` square) and its effective label, resized alike.
// Needs labels (throws InputError naming the file otherwise).
//
// The crops are made once and cached beside the sequence, in
// SEQ/cache/detector-<size>px.bin: one line of JSON (format "decant-detector-cache", version
// 1, size_px, roi [x, y, width, height], frames, signature) and then, for frame after frame,
// size² × 3 bytes of BGR, then frame after frame size² bytes of label (0 or 255). The signature
// hashes meta.json, frames.csv, labels/labels.json and labels_edited/edits.jsonl: re-labelling
// or correcting a frame rebuilds the cache, as does another region or size; a cache that cannot
// be read is made again. `cached` (optional) says whether the cache was used.
learning::DetectorSequence LoadDetectorFrames(const SequenceContext& context, int size_px,
                                              const perception::RoiOptions& roi = {},
                                              const std::function<void(int, int)>& progress = {},
                                              bool* cached = nullptr);
inline constexpr int kDetectorCacheVersion = 1;

// Per-pixel precision and recall of a score against a binary truth, over 256 score levels.
class PrecisionRecall {
 public:
  // `score`: CV_32FC1 in [0, 1] or CV_8UC1 (0-255); `truth`: CV_8UC1, non-zero = liquid.
  // `where` (optional, CV_8UC1): only its non-zero pixels count.
  void Add(const cv::Mat& score, const cv::Mat& truth, const cv::Mat& where = cv::Mat());
  // Area under the precision-recall curve (step-wise, as scikit-learn's average_precision);
  // nullopt without any positive pixel.
  std::optional<double> AveragePrecision() const;
  // IoU of score >= threshold with the truth.
  double IoU(double threshold = 0.5) const;
  struct Point {
    double threshold, precision, recall;
  };
  std::vector<Point> Curve() const;  // from the highest threshold down
  long long positives() const;
  void Merge(const PrecisionRecall& other);  // as if other's pixels had been added here

 private:
  std::vector<long long> pos_ = std::vector<long long>(256, 0);
  std::vector<long long> neg_ = std::vector<long long>(256, 0);
};

struct DetectionStats {
  int frames = 0;
  double ms_per_frame = 0.0;  // the network alone, crop and resize included
  std::optional<double> ap_vs_thermal, ap_vs_truth, iou_vs_truth;
  PrecisionRecall vs_thermal, vs_truth;
  std::filesystem::path dir;  // detections/<model>/ when written
};

// Runs the network over every frame, in order, from a reset state. With `write`, the detections
// go to detections/<name>/ (temporary names, then renamed; detections.json last, so a run killed
// midway leaves no provenance claiming it finished).
DetectionStats RunDetector(const SequenceContext& context, learning::DetectorNet& net,
                           const std::string& name, bool write,
                           const perception::RoiOptions& roi = {},
                           const std::function<void(int, int)>& progress = {});

// The thermal labels themselves scored against the true masks (one point, as a curve of one).
PrecisionRecall ThermalAgainstTruth(const SequenceContext& context);

// Writes the paper's Figure 5b: precision against recall per detector, as a PNG.
void WritePrecisionRecallPlot(
    const std::filesystem::path& png, const std::string& title,
    const std::vector<std::pair<std::string, const PrecisionRecall*>>& curves);

}  // namespace decant::eval
