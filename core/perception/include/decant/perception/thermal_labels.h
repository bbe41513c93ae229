// Liquid labels from the thermal camera, in RGB pixels: the paper's ground-truth labeller.
//
// The thermal frame is registered into RGB pixels and turned into Celsius. Its threshold adapts to
// the scene through the mean temperature of the pixels associated with the target container
// (the region the locator found, liquid included): liquid is what is hotter than
//   mean + fraction * (hot - mean) + offset_c,
// hot being a high percentile of the same region. Near an edge (a strong local contrast), where
// liquid meets something only somewhat cooler such as a wetted wall and that global level would
// cut into the blurred edge, the edge goes half way between the local extremes instead (still
// above half the global level). A container with no hot spot (hot - mean below min_contrast_c)
// has no liquid, so a room-temperature scene is never labelled.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include <opencv2/core/mat.hpp>

#include "decant/calibration/thermal_to_rgb.h"
#include "decant/sensors/camera.h"
#include "decant/sensors/frame.h"

namespace decant::perception {

struct ThermalLabelOptions {
  double fraction = 0.65;        // [0, 1]: where between the mean and the hot end the edge goes
  double offset_c = 0.0;         // a person's adjustment, in degrees
  double min_contrast_c = 8.0;   // >= 0
  double hot_percentile = 99.0;  // (50, 100]
  int edge_window_px = 4;        // half size of the window for the local half-way edge; [1, 50]
  // Over the inside of the container, hot structure thinner than this (half width, RGB pixels)
  // is the falling stream rather than the liquid's surface; [1, 50]
  int stream_width_px = 5;

  void Validate() const;
};

struct ThermalLabels {
  cv::Mat mask;  // CV_8UC1 in RGB pixels, 255 = liquid
  double mean_c = 0.0;
  double hot_c = 0.0;
  double threshold_c = 0.0;
  bool liquid_present = false;
};

// `regions` is the locator's CV_8UC1 map in RGB pixels: 255 where the camera sees into the target
// container, 128 where it sees the container's outside, 0 elsewhere. The mean is taken over both;
// nothing is labelled on the outside, which hides whatever is behind it (the thermal camera,
// mounted higher, sees a sliver of liquid past the near rim that the RGB camera cannot). An empty
// map means the whole image. The hot end is the region's hot_percentile, or the maximum of its 3x3
// median when that is hotter: liquid can be less of the region than the percentile leaves out
// (the first of the stream), and a warm source cup must not pass for it.
//
// One mapping for the liquid's surface and for the falling stream, well above it, would put the
// stream several pixels off (parallax between the two cameras). `stream` (optional) registers it
// for its own height: `outside` for every pixel outside the container, and `inside` for the thin
// hot curves over its inside, where the blobs (the surface) keep `registration`.
struct StreamRegistrations {
  const calibration::Registration* outside = nullptr;
  const calibration::Registration* inside = nullptr;
};
ThermalLabels LabelLiquid(const cv::Mat& thermal_raw, const sensors::ThermalScale& scale,
                          const calibration::Registration& registration, const cv::Mat& regions,
                          const ThermalLabelOptions& options = {},
                          const StreamRegistrations* stream = nullptr);

// A registration from known camera geometry: the homography that maps thermal pixels to RGB
// pixels for points on the plane z_W = plane_height_m. For sequences whose cameras are known
// (the simulator's, a calibrated robot's) when no checkerboard calibration is at hand.
calibration::ThermalCalibration RegistrationFromCameras(const sensors::Camera& rgb,
                                                        const sensors::Camera& thermal,
                                                        double plane_height_m);

// The registration the labeller uses for the liquid's surface when no calibration file is given:
// the cameras' geometry for the plane half way up the container (`table_z_m` + half
// `rim_height_m`). Liquid above or below it is drawn a few pixels off where the RGB camera sees it
// (parallax), which a model-based observer told the labelling camera (estimation::LabelCamera)
// expects.
calibration::ThermalCalibration SurfaceRegistration(const sensors::Camera& rgb,
                                                    const sensors::Camera& thermal,
                                                    double table_z_m, double rim_height_m);
// How a registration from the cameras' geometry is described (ThermalLabeller's
// calibration_description() and labels.json's "calibration" begin with it).
inline constexpr std::string_view kCameraGeometryRegistration = "camera geometry";

// Intersection over union of two masks (non-zero = set); 1 when both are empty.
double MaskIoU(const cv::Mat& a, const cv::Mat& b);

}  // namespace decant::perception

namespace decant::perception {

// LabelLiquid with its registration chosen once for a located container: a thermal-to-RGB
// calibration file when one is given, otherwise the cameras' known geometry for the liquid's
// plane (half way up the container) and the stream's (8 cm above the rim outside the container,
// 3 cm above it over its inside). Used by the offline labeller and by the engine, so both label
// alike.
class ThermalLabeller {
 public:
  // `calibration`: a YAML (see calibration::ThermalCalibration::Save) or empty. `regions`: the
  // locator's map (empty: the whole image). `table_z_m` and `rim_height_m` place the planes.
  ThermalLabeller(const sensors::Camera& rgb, const sensors::Camera& thermal,
                  const sensors::ThermalScale& scale, const std::string& calibration,
                  double table_z_m, double rim_height_m, cv::Mat regions,
                  const ThermalLabelOptions& options = {});
  ThermalLabels Label(const cv::Mat& thermal_raw) const;
  // Where the registration came from, for provenance.
  const std::string& calibration_description() const { return description_; }
  // The thermal-to-RGB mapping used for the liquid's plane (for display overlays).
  const cv::Matx33d& thermal_to_rgb() const { return registration_.calibration().thermal_to_rgb; }

 private:
  std::string description_;  // first: the registration's initialiser sets it
  sensors::ThermalScale scale_;
  calibration::Registration registration_;
  std::optional<calibration::Registration> outside_;  // the stream's, outside the container
  std::optional<calibration::Registration> inside_;   // and over its inside
  cv::Mat regions_;
  ThermalLabelOptions options_;
};

}  // namespace decant::perception
