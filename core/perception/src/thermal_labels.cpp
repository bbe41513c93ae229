#include "decant/perception/thermal_labels.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/sensors/regions.h"

namespace decant::perception {

void ThermalLabelOptions::Validate() const {
  if (!(fraction >= 0.0 && fraction <= 1.0))
    throw InputError("fraction = " + std::to_string(fraction) + ": expected [0, 1]");
  if (!std::isfinite(offset_c)) throw InputError("offset_c: expected a finite number");
  if (!(min_contrast_c >= 0.0))
    throw InputError("min_contrast_c = " + std::to_string(min_contrast_c) + ": expected >= 0");
  if (edge_window_px < 1 || edge_window_px > 50) {
    throw InputError("edge_window_px = " + std::to_string(edge_window_px) + ": expected 1..50");
  }
  if (stream_width_px < 1 || stream_width_px > 50) {
    throw InputError("stream_width_px = " + std::to_string(stream_width_px) + ": expected 1..50");
  }
  if (!(hot_percentile > 50.0 && hot_percentile <= 100.0)) {
    throw InputError("hot_percentile = " + std::to_string(hot_percentile) + ": expected (50, 100]");
  }
}

namespace {

// The liquid pixels of a registered thermal image in Celsius, given the region's statistics.
cv::Mat HotMask(const cv::Mat& celsius, const cv::Mat& valid, const ThermalLabels& t,
                const ThermalLabelOptions& o) {
  // Where the liquid meets something only somewhat cooler (a wetted wall), the global threshold
  // cuts into the blurred edge; there the edge goes half way between the local extremes.
  cv::Mat local_max, local_min;
  const cv::Mat kernel = cv::getStructuringElement(
      cv::MORPH_RECT, cv::Size(2 * o.edge_window_px + 1, 2 * o.edge_window_px + 1));
  cv::dilate(celsius, local_max, kernel);
  cv::erode(celsius, local_min, kernel);
  const cv::Mat midpoint = 0.5 * (local_max + local_min);
  const double low = t.mean_c + 0.5 * o.fraction * (t.hot_c - t.mean_c) + o.offset_c;
  const cv::Mat edge = (local_max - local_min) > 0.25 * (t.hot_c - t.mean_c);
  const cv::Mat at_edge = edge & (celsius > low) & (celsius > midpoint + o.offset_c);
  const cv::Mat inside = ~edge & (celsius > t.threshold_c);
  return (at_edge | inside) & valid;
}

// The bounding box of the region map's non-zero pixels (the whole image when the map is empty or
// has none).
cv::Rect RegionBox(const cv::Mat& regions, cv::Size size) {
  const cv::Rect box = regions.empty() ? cv::Rect() : cv::boundingRect(regions);
  return box.empty() ? cv::Rect({0, 0}, size) : box;
}

// `box` grown by `margin` on every side, within the image.
cv::Rect Grown(const cv::Rect& box, int margin, cv::Size size) {
  return cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
         cv::Rect({0, 0}, size);
}

cv::Mat Celsius(const cv::Mat& counts, const sensors::ThermalScale& scale) {
  cv::Mat celsius;
  counts.convertTo(celsius, CV_32F, scale.kelvin_per_count, scale.offset_kelvin - 273.15);
  return celsius;
}

// Over the inside of the container a label is either the liquid's surface, a blob, or the
// falling stream, a thin curve well above it (no wider than 2 * stream_width_px + 1). The two
// were registered for their own heights: keep the blobs of `surface_mask` (with their edges) and
// the thin curves of `stream_mask` (away from its blobs).
cv::Mat SplitSurfaceAndStream(const cv::Mat& surface_mask, const cv::Mat& stream_mask,
                              const cv::Mat& inner, int stream_width_px) {
  const cv::Mat wide = cv::getStructuringElement(
      cv::MORPH_ELLIPSE, cv::Size(2 * stream_width_px + 1, 2 * stream_width_px + 1));
  const cv::Mat step = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  // What survives an opening wider than the stream, and the 2 px around it: nothing further than
  // that from the mask's pixels, so only their box and that margin are filtered (the opening's
  // erosion reading the mask beyond it, as it would over the whole).
  auto blobs_and_edges = [&](const cv::Mat& mask) {
    cv::Mat blobs = cv::Mat::zeros(mask.size(), CV_8UC1);
    const cv::Rect reach = Grown(cv::boundingRect(mask), stream_width_px + 2, mask.size());
    if (reach.empty()) return blobs;
    cv::Mat part;
    cv::morphologyEx(mask(reach), part, cv::MORPH_OPEN, wide);
    cv::dilate(part, part, step, {-1, -1}, 2);
    part.copyTo(blobs(reach));
    return blobs;
  };
  const cv::Mat surface = surface_mask & inner & blobs_and_edges(surface_mask & inner);
  return surface | (stream_mask & ~blobs_and_edges(stream_mask) & inner);
}

}  // namespace

ThermalLabels LabelLiquid(const cv::Mat& thermal_raw, const sensors::ThermalScale& scale,
                          const calibration::Registration& registration, const cv::Mat& regions,
                          const ThermalLabelOptions& o, const StreamRegistrations* stream) {
  o.Validate();
  if (thermal_raw.empty() || thermal_raw.type() != CV_16UC1) {
    throw InputError("thermal image: expected 16-bit single-channel counts");
  }
  const bool outside_too = stream != nullptr && stream->outside != nullptr && !regions.empty();
  // Off the container the outside registration's warp, over it the surface's.
  const calibration::Registration& off = outside_too ? *stream->outside : registration;
  const cv::Size size = off.calibration().rgb_size;
  if (size.empty()) throw InputError("registration: its calibration has no RGB image size");
  if (!regions.empty() && (regions.size() != size || regions.type() != CV_8UC1)) {
    throw InputError("container regions: expected an 8-bit map the size of the RGB image");
  }
  // The registered image over a box of the RGB image. Only the boxes that can hold a label are
  // warped (the container's, and the hot pixels'): a whole frame's warp was most of a frame's time.
  const auto warp = [&](const cv::Rect& box) {
    cv::Mat warped = off.WarpToRgb(thermal_raw, cv::INTER_LINEAR, box);
    if (outside_too) {
      registration.WarpToRgb(thermal_raw, cv::INTER_LINEAR, box).copyTo(warped, regions(box) != 0);
    }
    return warped;
  };
  const cv::Rect region_box = RegionBox(regions, size);
  // The region's temperatures: the box the median below reads, and the pixels to use within it.
  const cv::Rect box = Grown(region_box, 1, size);
  const cv::Mat box_warped = warp(box);
  const cv::Mat box_celsius = Celsius(box_warped, scale);
  cv::Mat use = box_warped > 0;
  if (!regions.empty()) use &= regions(box) > 0;
  std::vector<float> values;
  values.reserve(static_cast<std::size_t>(cv::countNonZero(use)));
  for (int v = 0; v < box_celsius.rows; ++v) {
    const float* row = box_celsius.ptr<float>(v);
    const uchar* u = use.ptr<uchar>(v);
    for (int x = 0; x < box_celsius.cols; ++x) {
      if (u[x]) values.push_back(row[x]);
    }
  }
  ThermalLabels out;
  out.mask = cv::Mat::zeros(size, CV_8UC1);
  if (values.size() < 10) return out;
  double sum = 0.0;
  for (float v : values)
    sum += v;
  out.mean_c = sum / values.size();
  const std::size_t k = std::min(
      values.size() - 1, static_cast<std::size_t>(o.hot_percentile / 100.0 * (values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  out.hot_c = values[k];
  // Liquid can be less of the region than the percentile leaves out (the first of the stream):
  // then the hot end is its hottest spot, noise and lone pixels aside.
  cv::Mat smoothed;
  cv::medianBlur(box_celsius, smoothed, 3);
  double hottest = 0.0;
  cv::minMaxLoc(smoothed, nullptr, &hottest, nullptr, nullptr, use);
  out.hot_c = std::max(out.hot_c, hottest);
  out.liquid_present = out.hot_c - out.mean_c >= o.min_contrast_c;
  out.threshold_c = out.mean_c + o.fraction * (out.hot_c - out.mean_c) + o.offset_c;
  if (!out.liquid_present) return out;
  // A label needs a registered pixel warmer than the lower of HotMask's two thresholds, so one of
  // the thermal pixels it is interpolated from (less a margin for rounding): only the RGB pixels
  // that read those can be labelled, and their neighbourhoods are all HotMask looks at.
  const double lowest =
      std::min(out.mean_c + 0.5 * o.fraction * (out.hot_c - out.mean_c) + o.offset_c,
               out.threshold_c) -
      1e-3;
  const cv::Rect warm = cv::boundingRect(Celsius(thermal_raw, scale) > lowest);
  // HotMask of `warped` (over the box `within`, where any filter stops) written into `mask` (over
  // `mask_box`), at the candidates alone: each reads no further than its window around them.
  const auto hot_mask = [&](const auto& warp_box, const cv::Rect& candidates,
                            const cv::Rect& within, cv::Mat mask, const cv::Rect& mask_box) {
    if (candidates.empty()) return;
    const cv::Rect reach = Grown(candidates, o.edge_window_px, size) & within;
    const cv::Mat warped = warp_box(reach);
    HotMask(Celsius(warped, scale), warped > 0, out, o)(candidates - reach.tl())
        .copyTo(mask(candidates - mask_box.tl()));
  };
  const cv::Rect all({0, 0}, size);
  cv::Rect candidates = off.RgbBoxReading(warm);
  if (outside_too) candidates |= registration.RgbBoxReading(warm) & region_box;
  hot_mask(warp, candidates, all, out.mask, all);
  if (stream != nullptr && stream->inside != nullptr && !regions.empty()) {
    // Over the container and as far around it as the filters below reach.
    const cv::Rect near = Grown(region_box, 2 * o.stream_width_px + o.edge_window_px + 4, size);
    const cv::Mat inner = regions(near) == sensors::kRegionInner;
    cv::Mat stream_mask = cv::Mat::zeros(near.size(), CV_8UC1);
    hot_mask(
        [&](const cv::Rect& box) {
          return stream->inside->WarpToRgb(thermal_raw, cv::INTER_LINEAR, box);
        },
        stream->inside->RgbBoxReading(warm) & near, near, stream_mask, near);
    cv::Mat mask_near = out.mask(near);
    const cv::Mat labelled_inside =
        SplitSurfaceAndStream(mask_near, stream_mask, inner, o.stream_width_px);
    mask_near.setTo(0, inner);
    mask_near |= labelled_inside;
  }
  if (!regions.empty()) out.mask(region_box).setTo(0, regions(region_box) == sensors::kRegionOuter);
  return out;
}

calibration::ThermalCalibration RegistrationFromCameras(const sensors::Camera& rgb,
                                                        const sensors::Camera& thermal,
                                                        double plane_height_m) {
  std::vector<cv::Point2f> from, to;
  for (int i = 0; i <= 8; ++i) {
    for (int j = 0; j <= 8; ++j) {
      const double u = thermal.intrinsics.width * i / 8.0, v = thermal.intrinsics.height * j / 8.0;
      const Eigen::Vector3d d = thermal.RayDirection_W(u, v);
      if (d.z() >= -1e-6) continue;  // looks up: never meets the plane
      const double t = (plane_height_m - thermal.Origin_W().z()) / d.z();
      const Eigen::Vector2d px = rgb.Project(thermal.Origin_W() + t * d);
      if (!px.allFinite()) continue;
      from.emplace_back(float(u), float(v));
      to.emplace_back(float(px.x()), float(px.y()));
    }
  }
  if (from.size() < 4)
    throw InputError("registration from cameras: the thermal camera does not see the plane");
  calibration::ThermalCalibration cal;
  cal.model = calibration::MappingModel::kHomography;
  cal.thermal_to_rgb = cv::Matx33d(cv::findHomography(from, to, 0));
  cal.rgb_size = cv::Size(rgb.intrinsics.width, rgb.intrinsics.height);
  cal.thermal_size = cv::Size(thermal.intrinsics.width, thermal.intrinsics.height);
  return cal;
}

double MaskIoU(const cv::Mat& a, const cv::Mat& b) {
  const int inter = cv::countNonZero((a > 0) & (b > 0));
  const int uni = cv::countNonZero((a > 0) | (b > 0));
  return uni == 0 ? 1.0 : static_cast<double>(inter) / uni;
}

namespace {

double SurfacePlaneHeight(double table_z_m, double rim_height_m) {
  return table_z_m + 0.5 * rim_height_m;
}

calibration::ThermalCalibration PickCalibration(const sensors::Camera& rgb,
                                                const sensors::Camera& thermal,
                                                const std::string& file, double table_z, double rim,
                                                std::string* description) {
  if (!file.empty()) {
    *description = file;
    return calibration::ThermalCalibration::Load(file);
  }
  char text[96];
  std::snprintf(text, sizeof text, "%s at z = %.4f m", kCameraGeometryRegistration.data(),
                SurfacePlaneHeight(table_z, rim));
  *description = text;
  return SurfaceRegistration(rgb, thermal, table_z, rim);
}

}  // namespace

calibration::ThermalCalibration SurfaceRegistration(const sensors::Camera& rgb,
                                                    const sensors::Camera& thermal,
                                                    double table_z_m, double rim_height_m) {
  return RegistrationFromCameras(rgb, thermal, SurfacePlaneHeight(table_z_m, rim_height_m));
}

// Where the falling stream is registered: outside the container well above its rim, over its
// inside (where it comes down toward the surface) a little above it. Chosen over simulated pours
// into the three built-in targets (README, "Thermal labels").
constexpr double kStreamOutsideAboveRimM = 0.08;
constexpr double kStreamInsideAboveRimM = 0.03;

ThermalLabeller::ThermalLabeller(const sensors::Camera& rgb, const sensors::Camera& thermal,
                                 const sensors::ThermalScale& scale,
                                 const std::string& calibration_file, double table_z_m,
                                 double rim_height_m, cv::Mat regions,
                                 const ThermalLabelOptions& options)
    : scale_(scale),
      registration_(
          PickCalibration(rgb, thermal, calibration_file, table_z_m, rim_height_m, &description_)),
      regions_(std::move(regions)),
      options_(options) {
  options_.Validate();
  if (calibration_file.empty()) {
    outside_.emplace(
        RegistrationFromCameras(rgb, thermal, table_z_m + rim_height_m + kStreamOutsideAboveRimM));
    inside_.emplace(
        RegistrationFromCameras(rgb, thermal, table_z_m + rim_height_m + kStreamInsideAboveRimM));
  }
}

ThermalLabels ThermalLabeller::Label(const cv::Mat& thermal_raw) const {
  const StreamRegistrations stream{outside_ ? &*outside_ : nullptr, inside_ ? &*inside_ : nullptr};
  return LabelLiquid(thermal_raw, scale_, registration_, regions_, options_, &stream);
}

}  // namespace decant::perception
