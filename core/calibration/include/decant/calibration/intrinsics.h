// A single camera's intrinsics from checkerboard views (OpenCV's calibrateCamera), saved as a
// ROS camera_info YAML (the format camera_calibration_parsers reads), so a real rig can be set
// up with Decant alone.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

#include "decant/calibration/board.h"

namespace decant::calibration {

struct NamedImage {
  std::string name;
  cv::Mat image;
};

// Every PNG, JPEG or TIFF in `dir`, sorted by name. Throws InputError if none, or unreadable.
std::vector<NamedImage> LoadImages(const std::filesystem::path& dir);

struct IntrinsicsOptions {
  BoardSpec board;
  bool fix_aspect = false;  // fx = fy (OpenCV's CALIB_FIX_ASPECT_RATIO)
  int min_views = 3;
  // Half size of the sub-pixel corner window; 11 (a 23 x 23 window) is what OpenCV's
  // calibration sample uses, and what reproduces its published results.
  int subpixel_window = 11;
};

struct IntrinsicsResult {
  cv::Size image_size;
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Mat distortion;  // plumb_bob: k1 k2 p1 p2 k3
  double rms_px = 0.0;
  std::vector<std::string> used;
  std::vector<std::pair<std::string, std::string>> rejected;  // name, reason
  std::vector<double> per_view_rms_px;
};

// One image's board, found once and kept, so views can be excluded and the solve rerun.
struct IntrinsicsView {
  std::string name;
  cv::Size image_size;
  BoardDetection detection;
};

// `progress(done, total)` after each image.
std::vector<IntrinsicsView> DetectIntrinsicsViews(
    const std::vector<NamedImage>& images, const IntrinsicsOptions& options,
    const std::function<void(int, int)>& progress = {});

// calibrateCamera over the views found, less those named in `excluded` (reported as rejected
// "excluded by the user"). Throws InputError with each view's reason below min_views.
IntrinsicsResult SolveIntrinsics(const std::vector<IntrinsicsView>& views,
                                 const std::vector<std::string>& excluded,
                                 const IntrinsicsOptions& options);

// DetectIntrinsicsViews then SolveIntrinsics with nothing excluded.
IntrinsicsResult CalibrateIntrinsics(const std::vector<NamedImage>& images,
                                     const IntrinsicsOptions& options);

// ROS camera_info YAML: image size, camera_matrix, plumb_bob distortion, identity rectification,
// projection. Written through a temporary name.
void WriteCameraInfoYaml(const std::filesystem::path& path, const std::string& camera_name,
                         const IntrinsicsResult& r);

}  // namespace decant::calibration
