#include "support/fixtures.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/dataset/sequence.h"
#include "decant/sim/record.h"
#include "support/test_support.h"

namespace decant::testing {

double RecordPour(const std::filesystem::path& dir, const std::string& target, double initial_ml,
                  double seconds, std::uint64_t seed) {
  sim::RecordOptions r;
  r.target = BuiltinContainer(target);
  r.source = BuiltinContainer("source_cup");
  r.initial_ml = initial_ml;
  r.seconds = seconds;
  r.seed = seed;
  r.out = dir;
  return sim::RecordSequence(r).final_target_ml;
}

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
    f.rgb = cv::Mat::zeros(24, 32, CV_8UC3);
    f.depth_mm = cv::Mat::zeros(24, 32, CV_16UC1);
    f.thermal = cv::Mat::zeros(24, 32, CV_16UC1);
    if (i == s.frames - 1) f.scale_ml = s.last_scale_ml;
    w.Append(f);
  }
  std::filesystem::create_directories(dir / "labels");
  for (int i = 0; i < s.frames; ++i) {
    cv::Mat m = cv::Mat::zeros(24, 32, CV_8UC1);
    cv::rectangle(m, cv::Rect(5, 5, 4 + i, 3), cv::Scalar(255), cv::FILLED);
    cv::imwrite((dir / "labels" / dataset::FrameFileName(i)).string(), m);
  }
  return dir;
}

}  // namespace decant::testing
