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

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "decant/estimation/hmm.h"
#include "decant/geometry/container.h"
#include "decant/sensors/camera.h"

namespace decant::estimation {

// P(observed label | expected label); the paper's 90/10 and 20/80.
//
// A label is rarely sharp where the liquid's visible edge is: the thermal image's blur, its
// coarser pixels and the registration widen what it calls liquid by a pixel or two all round,
// which the paper's two rows read as a fuller container (about one 20 ml bin in the mugs here).
// With edge_px > 0, an inner pixel within edge_px of a bin's expected liquid (but not in it) is
// an edge pixel of that bin, scored with liquid_given_edge instead of liquid_given_not.
struct ObservationTable {
  double liquid_given_liquid = 0.9;  // (0, 1)
  double liquid_given_not = 0.2;     // (0, 1)
  int edge_px = 0;                   // [0, 10]; 0: the paper's two rows
  double liquid_given_edge = 0.5;    // (0, 1); used when edge_px > 0
  std::string provenance = "the paper's table";

  void Validate() const;  // throws InputError naming the field
  nlohmann::json ToJson() const;
  // Throws InputError naming `what` and the field for a malformed or out-of-range table.
  static ObservationTable FromJson(const nlohmann::json& j, const std::string& what);
  void Save(const std::filesystem::path& path) const;  // atomically
  static ObservationTable Load(const std::filesystem::path& path);
};

// Labelled pixels per expected class (0: not liquid, 1: edge, 2: liquid), counted over frames:
// what a table is fitted to.
struct LabelRates {
  std::array<double, 3> pixels{};    // inner pixels of each class
  std::array<double, 3> labelled{};  // of those, labelled liquid (soft labels add their P)
  int frames = 0;
  void Add(const LabelRates& other);
  // P(labelled liquid | class) as a table with `edge_px`, each rate kept inside [0.01, 0.99];
  // throws InputError when a class has no pixels.
  ObservationTable Table(int edge_px, const std::string& provenance) const;
};

// Labels that another camera saw (the thermal one), mapped into RGB pixels by a homography for
// one plane (the labeller's registration, half way up the container): the label at an RGB pixel
// p is what that camera saw along its ray through to_rgb^-1 p. A surface below or above the plane
// lands a few pixels off where the RGB camera sees it; at the back of a mug holding 30 ml here,
// 2 to 3 pixels above it, which the paper's table reads as a bin more. Given the labelling
// camera, a bin's expected liquid is where that camera's rays meet its surface.
struct LabelCamera {
  sensors::Camera camera;
  cv::Matx33d to_rgb = cv::Matx33d::eye();
};

class ModelBasedObserver {
 public:
  // `X_WR`: the located container; `rgb`: the camera whose pixels the labels are in; `labelled_by`
  // (optional): the camera that saw them, when it is not `rgb` (thermal labels).
  ModelBasedObserver(const geometry::Container& container, const Eigen::Isometry3d& X_WR,
                     const sensors::Camera& rgb, const VolumeBins& bins,
                     const ObservationTable& table = {}, const LabelCamera* labelled_by = nullptr);

  // `labels` in RGB pixels: CV_8UC1 (non-zero = liquid) or CV_32FC1 soft labels in [0, 1] (a
  // detection heatmap). Returns log P(labels | v = b) for every bin b, up to a constant. Throws
  // InputError for a label image of the wrong size or type; NaNs in soft labels count as no
  // information for that pixel.
  std::vector<double> LogLikelihood(const cv::Mat& labels) const;

  int inner_pixels() const { return static_cast<int>(pixel_.size()); }
  // Adds this frame's inner pixels, by their class at `bin`, and how many were labelled liquid.
  void CountLabels(const cv::Mat& labels, int bin, LabelRates& rates) const;
  // The expected liquid mask for a bin (CV_8UC1, 255 = liquid), for display and tests.
  cv::Mat ExpectedMask(int bin) const;
  const VolumeBins& bins() const { return bins_; }

 private:
  VolumeBins bins_;
  ObservationTable table_;
  cv::Size size_;
  std::vector<int> pixel_;      // inner pixels, row-major index
  std::vector<int> first_bin_;  // expected liquid for bins >= this; bins.count = never
  std::vector<int> edge_bin_;   // an edge pixel for bins in [edge_bin_, first_bin_)
};

}  // namespace decant::estimation
