// Registering the thermal camera to the RGB camera from heated-checkerboard image pairs, as the
// paper does: corners found in both images of each pair, matched, and a mapping from thermal
// pixels to RGB pixels fitted robustly (RANSAC, then least squares on the inliers). The paper's
// model is affine, valid where the scene lies near one depth (the pour); a homography is the
// option for a plane seen at a slant.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

#include "decant/calibration/board.h"

namespace decant::calibration {

enum class MappingModel { kAffine, kHomography };
MappingModel ParseMappingModel(const std::string& text);  // "affine" | "homography"
std::string ToString(MappingModel model);

struct ImagePair {
  std::string name;
  cv::Mat rgb;
  cv::Mat thermal;
};

// DIR/rgb/NAME.png with DIR/thermal/NAME.png (also .jpg), sorted by name. Throws InputError if
// the folders are missing, an image is unreadable, or no pair matches.
std::vector<ImagePair> LoadImagePairs(const std::filesystem::path& dir);

struct ThermalCalibrationOptions {
  MappingModel model = MappingModel::kAffine;
  BoardSpec board;
  double ransac_threshold_px = 2.0;  // (0, 20]
  double max_view_rms_px = 2.0;      // views fitting worse are rejected; (0, 50]
  double outlier_factor = 3.0;       // ... and views worse than this times the median; >= 1
  int min_views = 2;                 // [1, 1000]

  void Validate() const;
};

struct ViewReport {
  std::string name;
  bool used = false;
  std::string reason;  // why it was rejected
  bool rgb_found = false;
  bool thermal_found = false;
  std::string thermal_method;
  double rms_px = -1.0;  // residual in RGB pixels under the final mapping; -1 if no corners
  std::vector<cv::Point2f> rgb_corners;
  std::vector<cv::Point2f> thermal_corners;  // matched to rgb_corners, same order
  // The thermal corners as found, also when the RGB board was not (for display).
  std::vector<cv::Point2f> thermal_detected;
};

struct ThermalCalibration {
  MappingModel model = MappingModel::kAffine;
  cv::Matx33d thermal_to_rgb = cv::Matx33d::eye();  // homogeneous; last row 0 0 1 for affine
  cv::Size rgb_size;
  cv::Size thermal_size;
  double rms_px = 0.0;  // over the inlier corners of the used views, RGB pixels
  std::vector<ViewReport> views;

  int views_used() const;
  int views_rejected() const;
  cv::Point2d ThermalToRgb(const cv::Point2d& p) const;
  // Sets every view's rms_px to its residual under thermal_to_rgb (-1 without matched corners),
  // e.g. after taking a mapping loaded from a file onto these views.
  void RecomputeResiduals();
  cv::Point2d RgbToThermal(const cv::Point2d& p) const;

  // OpenCV FileStorage YAML, written through a temporary name and read back with yaml-cpp. Load
  // throws InputError naming the file and the field for anything malformed.
  void Save(const std::filesystem::path& path) const;
  static ThermalCalibration Load(const std::filesystem::path& path);
};

// Finds the board in both images of every pair and matches the corners, without fitting: each
// view is `used` when both were found (the mapping is still the identity). What a panel shows
// before solving, and what Resolve fits. `progress(done, total)` is called after each pair.
ThermalCalibration DetectBoards(const std::vector<ImagePair>& pairs,
                                const ThermalCalibrationOptions& options,
                                const std::function<void(int, int)>& progress = {});

// DetectBoards, then the fit. Throws InputError when fewer than min_views views are usable (with
// each view's reason).
ThermalCalibration CalibrateThermalToRgb(const std::vector<ImagePair>& pairs,
                                         const ThermalCalibrationOptions& options);

// Refits after the caller excludes views (by name), keeping the detections already made.
ThermalCalibration Resolve(const ThermalCalibration& previous,
                           const std::vector<std::string>& excluded,
                           const ThermalCalibrationOptions& options);

// Warps thermal images (or anything in thermal pixels: masks, temperature maps) into RGB pixels.
// Where each RGB pixel reads the thermal image is worked out once, at construction (OpenCV's
// fixed-point maps, 6 bytes an RGB pixel), so that a linear warp is only the interpolation and a
// box of the RGB image is exactly that part of the whole warp.
class Registration {
 public:
  explicit Registration(const ThermalCalibration& calibration);
  // Pixels with no thermal source are 0. Masks: use cv::INTER_NEAREST. `rgb_box` (optional):
  // only that box of the RGB image (clipped to it), as an image of its size.
  cv::Mat WarpToRgb(const cv::Mat& thermal_image, int interpolation = 1 /* cv::INTER_LINEAR */,
                    const cv::Rect& rgb_box = {}) const;
  // A box of the RGB image outside which no pixel of a linear warp reads any pixel of
  // `thermal_box` (the whole image where the mapping folds over there).
  cv::Rect RgbBoxReading(const cv::Rect& thermal_box) const;
  const ThermalCalibration& calibration() const { return calibration_; }

 private:
  ThermalCalibration calibration_;
  cv::Matx33d thermal_to_rgb_;  // as the warps read it (an affine's two rows; a homography signed)
  cv::Mat map_xy_;  // CV_16SC2: the thermal pixel at or up and left of each RGB pixel's source
  cv::Mat map_a_;   // CV_16UC1: its 1/32-pixel fractions, as cv::convertMaps writes them
};

}  // namespace decant::calibration
