// The paper's model-based observation P(z_t | v_t): for each volume bin, the liquid plane at the
// bin's fill height in the located container; a pixel that looks into the container is expected
// to see liquid if its ray meets that plane before the container's mesh (Embree). The observed
// labels are scored with the paper's table, summed over the inner pixels in log space.
//
// Each inner pixel's expectation is a threshold: liquid from some bin upward (the bin whose
// surface is above where the ray meets the container). So the masks are precomputed once per
// pose as one threshold per pixel, and a frame's likelihood over every bin costs one pass over
// the pixels and one prefix sum over the bins.
#pragma once

#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "decant/estimation/hmm.h"
#include "decant/geometry/container.h"
#include "decant/sensors/camera.h"

namespace decant::estimation {

// P(observed label | expected label); the paper's 90/10 and 20/80.
struct ObservationTable {
  double liquid_given_liquid = 0.9;  // (0, 1)
  double liquid_given_not = 0.2;     // (0, 1)

  void Validate() const;
};

class ModelBasedObserver {
 public:
  // `X_WR`: the located container; `rgb`: the camera whose pixels the labels are in.
  ModelBasedObserver(const geometry::Container& container, const Eigen::Isometry3d& X_WR,
                     const sensors::Camera& rgb, const VolumeBins& bins,
                     const ObservationTable& table = {});

  // `labels` in RGB pixels: CV_8UC1 (non-zero = liquid) or CV_32FC1 soft labels in [0, 1] (a
  // detection heatmap). Returns log P(labels | v = b) for every bin b, up to a constant. Throws
  // InputError for a label image of the wrong size or type; NaNs in soft labels count as no
  // information for that pixel.
  std::vector<double> LogLikelihood(const cv::Mat& labels) const;

  int inner_pixels() const { return static_cast<int>(pixel_.size()); }
  // The expected liquid mask for a bin (CV_8UC1, 255 = liquid), for display and tests.
  cv::Mat ExpectedMask(int bin) const;
  const VolumeBins& bins() const { return bins_; }

 private:
  VolumeBins bins_;
  ObservationTable table_;
  cv::Size size_;
  std::vector<int> pixel_;      // inner pixels, row-major index
  std::vector<int> first_bin_;  // expected liquid for bins >= this; bins.count = never
};

}  // namespace decant::estimation
