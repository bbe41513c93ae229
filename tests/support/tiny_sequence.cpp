// WriteTinySequence (declared in fixtures.h) on its own, so that tests of the recorded files link
// the dataset module alone, not the simulator and what it brings.
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/dataset/sequence.h"
#include "decant/sensors/image_file.h"
#include "support/fixtures.h"

namespace decant::testing {

std::filesystem::path WriteTinySequence(const std::filesystem::path& dir, const TinySequence& s) {
  dataset::SequenceMeta meta;
  meta.rgb.intrinsics = {32, 24, 30, 30, 15.5, 11.5};
  meta.depth = meta.rgb;
  meta.thermal = meta.rgb;
  meta.depth.name = "depth";
  meta.thermal.name = "thermal";
  meta.container_id = s.container;
  meta.source = s.source;
  meta.initial_volume_ml = s.initial_ml;
  meta.target_ml = s.target_ml;
  dataset::SequenceWriter w(dir, meta);
  for (int i = 0; i < s.frames; ++i) {
    sensors::Frame f;
    f.index = i;
    f.time_s = i / 30.0;
    f.wrist_angle_rad = i * s.wrist_rad_per_frame;
    f.wrist_velocity_rad_s = s.wrist_rad_per_frame * 30.0;
    f.rgb = cv::Mat::zeros(24, 32, CV_8UC3);
    f.depth_mm = cv::Mat::zeros(24, 32, CV_16UC1);
    f.thermal = cv::Mat::zeros(24, 32, CV_16UC1);
    if (i == s.frames - 1) f.scale_ml = s.last_scale_ml;
    if (!s.truth.empty()) f.truth = s.truth.at(static_cast<std::size_t>(i));
    w.Append(f);
  }
  std::filesystem::create_directories(dir / "labels");
  for (int i = 0; i < s.frames; ++i) {
    cv::Mat m = cv::Mat::zeros(24, 32, CV_8UC1);
    cv::rectangle(m, cv::Rect(5, 5, 4 + i, 3), cv::Scalar(255), cv::FILLED);
    sensors::WriteImage(dir / "labels" / dataset::FrameFileName(i), m);
  }
  return dir;
}

}  // namespace decant::testing
