// The volume networks' inputs and model files, without libtorch (see backend.h).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/learning/volume_net.h"
#include "model_file.h"

namespace decant::learning {
namespace fs = std::filesystem;

cv::Mat EncodeDepth(const cv::Mat& depth_mm) {
  DECANT_DEMAND(depth_mm.type() == CV_16UC1);
  std::vector<std::uint16_t> valid;
  valid.reserve(depth_mm.total());
  for (int y = 0; y < depth_mm.rows; ++y) {
    const auto* row = depth_mm.ptr<std::uint16_t>(y);
    for (int x = 0; x < depth_mm.cols; ++x)
      if (row[x] > 0) valid.push_back(row[x]);
  }
  cv::Mat out(depth_mm.size(), CV_8UC1, cv::Scalar(0));
  if (valid.empty()) return out;
  std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
  const double median = valid[valid.size() / 2];
  for (int y = 0; y < depth_mm.rows; ++y) {
    const auto* row = depth_mm.ptr<std::uint16_t>(y);
    auto* dst = out.ptr<unsigned char>(y);
    for (int x = 0; x < depth_mm.cols; ++x)
      if (row[x] > 0)
        dst[x] = static_cast<unsigned char>(
            std::clamp(std::lround(128.0 + (row[x] - median) / 2.0), 1L, 255L));
  }
  return out;
}

cv::Mat MakeVolumeInput(VolumeInputs inputs, int size_px, const cv::Rect& roi,
                        const cv::Mat& detection, const cv::Mat& bgr, const cv::Mat& depth_mm) {
  if (detection.empty() || (detection.type() != CV_32FC1 && detection.type() != CV_8UC1))
    throw InputError("volume input: the detection must be CV_32FC1 in [0, 1] or CV_8UC1");
  if ((roi & cv::Rect({0, 0}, detection.size())) != roi || roi.empty())
    throw InputError("volume input: the region of interest lies outside the detection (" +
                     std::to_string(detection.cols) + "x" + std::to_string(detection.rows) + ")");
  const cv::Size size(size_px, size_px);
  std::vector<cv::Mat> planes(1);
  cv::Mat det = detection(roi);
  if (det.type() == CV_32FC1) {
    cv::Mat scaled;
    det.convertTo(scaled, CV_8UC1, 255.0);  // saturating; NaN becomes 0
    det = scaled;
  }
  cv::resize(det, planes[0], size, 0, 0, cv::INTER_AREA);
  if (inputs == VolumeInputs::kDetectionRgb) {
    if (bgr.type() != CV_8UC3 || bgr.size() != detection.size())
      throw InputError("volume input: the colour image must be 8-bit BGR of the detection's size");
    cv::Mat colour;
    cv::resize(bgr(roi), colour, size, 0, 0, cv::INTER_AREA);
    std::vector<cv::Mat> bgr_planes;
    cv::split(colour, bgr_planes);
    planes.insert(planes.end(), bgr_planes.begin(), bgr_planes.end());
  } else if (inputs == VolumeInputs::kDetectionDepth) {
    if (depth_mm.type() != CV_16UC1 || depth_mm.size() != detection.size())
      throw InputError(
          "volume input: the depth image must be 16-bit millimetres registered to the colour "
          "image (of the detection's size)");
    cv::Mat small;
    cv::resize(depth_mm(roi), small, size, 0, 0, cv::INTER_NEAREST);  // no blend across edges
    planes.push_back(EncodeDepth(small));
  }
  cv::Mat out;
  cv::merge(planes, out);
  return out;
}

VolumeNetConfig VolumeNetConfig::Read(const fs::path& dir) {
  return FromJson(ReadModelJson(dir, "volume"), "'" + (dir / "model.json").string() + "'");
}

}  // namespace decant::learning
