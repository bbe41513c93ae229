// The liquid detector stage: per-pixel liquid detections in RGB pixels, one frame at a time.
//
// Its implementations are the thermal labeller (perception::ThermalLabeller behind this
// interface, in the engine) and the colour networks (learning::NetworkDetector). A detector may
// keep state from frame to frame (the LSTM-CNN's recurrent state, the multi-frame CNN's window):
// Reset() starts a new sequence.
//
// The region of interest: networks see the container's image box grown to hold the stream above
// it, not the whole frame (the LSTM-CNN costs about 100 ms a frame at 400x300 on two cores, a few
// ms on a crop). DetectionRoi computes it from the locator's region map.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>

#include "decant/sensors/frame.h"
#include "decant/sensors/regions.h"

namespace decant::perception {

// The detector stage's choices: the thermal labeller, or one of the paper's colour networks
// (learning::DetectorNet's architectures), each read from a model directory.
enum class DetectorKind { kThermal, kLstm, kCnn, kMultiFrame };
const char* ToString(DetectorKind kind);  // "thermal", "lstm", "cnn", "mf": the one place
// Throws InputError naming the spelling and the choices.
DetectorKind DetectorKindFromString(const std::string& name);
std::vector<std::string> DetectorKindNames();
inline bool IsNetwork(DetectorKind kind) {
  return kind != DetectorKind::kThermal;
}

class LiquidDetector {
 public:
  LiquidDetector() = default;
  virtual ~LiquidDetector() = default;
  LiquidDetector(const LiquidDetector&) = delete;
  LiquidDetector& operator=(const LiquidDetector&) = delete;

  // Liquid in RGB pixels, the frame's RGB size: CV_8UC1 (non-zero = liquid) or CV_32FC1
  // P(liquid) in [0, 1]. Empty when the frame lacks what the detector needs (no thermal image).
  virtual cv::Mat Detect(const sensors::Frame& frame) = 0;
  // Forgets what earlier frames left (a new sequence starts).
  virtual void Reset() {}
  // The thermal-to-RGB homography this detector registers with, when it has one (overlays).
  virtual cv::Matx33d ThermalToRgb() const { return cv::Matx33d::zeros(); }
  // Which frame channels it reads (dataset::Channel bits: 1 RGB, 2 depth, 4 thermal).
  virtual unsigned channels() const { return 1u | 2u | 4u; }
};

struct RoiOptions {
  // The box grows up by this many box heights, for the stream falling from the source's lip (in
  // the simulated rig it starts about a quarter of the mug's height above its rim); [0, 4]
  double grow_up = 0.4;
  double grow_side = 0.25;  // and by this many box widths on each side; [0, 2]
  double grow_down = 0.1;   // and down by this many box heights; [0, 1]
  bool square = true;       // widened to a square (the networks' input is square)

  void Validate() const;
};

// The box, in RGB pixels and inside the image, that holds the located container and the stream
// falling into it. `regions` is LocateResult::regions; throws InputError when it shows no
// container.
cv::Rect DetectionRoi(const cv::Mat& regions, const RoiOptions& options = {});

}  // namespace decant::perception
