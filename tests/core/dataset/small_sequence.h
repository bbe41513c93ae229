// A tiny sequence for the dataset module's tests: a 32×24 rig and frames of noise that no coder
// can shrink, so that a round trip that loses a bit shows.
#pragma once

#include <opencv2/core.hpp>

#include "decant/dataset/sequence.h"

namespace decant::dataset::testing_small {

inline SequenceMeta SmallMeta() {
  SequenceMeta m;
  m.source = "sim";
  m.software_version = "test";
  m.container_id = "tan_mug";
  m.rgb.intrinsics = {32, 24, 30.0, 30.0, 15.5, 11.5};
  m.depth.intrinsics = m.rgb.intrinsics;
  m.thermal.intrinsics = {32, 26, 35.0, 35.0, 15.5, 12.5};
  m.initial_volume_ml = 350;
  m.target_ml = 150;
  m.seed = 7;
  return m;
}

inline sensors::Frame SmallFrame(int index, bool truth = true) {
  sensors::Frame f;
  f.index = index;
  f.time_s = index / 30.0;
  f.wrist_angle_rad = 0.01 * index;
  f.rgb = cv::Mat(24, 32, CV_8UC3);
  f.depth_mm = cv::Mat(24, 32, CV_16UC1);
  f.thermal = cv::Mat(26, 32, CV_16UC1);
  cv::RNG rng(index + 1);
  rng.fill(f.rgb, cv::RNG::UNIFORM, 0, 256);
  rng.fill(f.depth_mm, cv::RNG::UNIFORM, 0, 65536);
  rng.fill(f.thermal, cv::RNG::UNIFORM, 29000, 37000);
  if (truth) {
    f.truth_mask = cv::Mat(24, 32, CV_8UC1, cv::Scalar(0));
    f.truth_mask(cv::Rect(3, 4, 10, 5)).setTo(255);
    f.truth = sensors::FrameTruth{350.0 - index, 0.5, index - 0.5, 0.0};
  }
  if (index % 2 == 0) f.scale_ml = index * 1.0;
  return f;
}

}  // namespace decant::dataset::testing_small
