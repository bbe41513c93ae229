#include "decant/sim/world.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/sim/renderer.h"
#include "support/test_support.h"

namespace decant::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::unique_ptr<World> MakeWorld(std::uint64_t seed, const SimConfig& config = {}) {
  return std::make_unique<World>(config, testing::BuiltinContainer("tan_mug"),
                                 testing::BuiltinContainer("source_cup"), 380.0, seed);
}

bool SameBytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

TEST(World, FramesHaveThePapersCameraSizes) {
  const auto world = MakeWorld(3);
  const sensors::Frame f = world->Capture();
  EXPECT_EQ(f.rgb.size(), cv::Size(640, 480));
  EXPECT_EQ(f.rgb.type(), CV_8UC3);
  EXPECT_EQ(f.depth_mm.size(), cv::Size(640, 480));
  EXPECT_EQ(f.depth_mm.type(), CV_16UC1);
  EXPECT_EQ(f.thermal.size(), cv::Size(640, 512));
  EXPECT_EQ(f.thermal.type(), CV_16UC1);
  EXPECT_EQ(f.truth_mask.size(), cv::Size(640, 480));
  ASSERT_TRUE(f.truth.has_value());
  EXPECT_DOUBLE_EQ(f.truth->source_ml, 380.0);
  // The room reads as about 22 C; nothing is hot yet except the source cup's warm wall.
  double lo = 0, hi = 0;
  cv::minMaxLoc(f.thermal, &lo, &hi);
  EXPECT_GT(lo * 0.01 - 273.15, 15.0);
  EXPECT_LT(hi * 0.01 - 273.15, 60.0);
  // A scale under an untouched target reads steady (about) zero.
  ASSERT_TRUE(f.scale_ml.has_value());
  EXPECT_NEAR(*f.scale_ml, 0.0, 5.0);
}

TEST(World, SameSeedSameBytesOtherSeedOtherBytes) {
  auto a = MakeWorld(11), b = MakeWorld(11), c = MakeWorld(12);
  for (int k = 0; k < 40; ++k) {
    for (World* w : {a.get(), b.get(), c.get()})
      w->Advance(k < 30 ? 2.5 : 0.3);
  }
  const sensors::Frame fa = a->Capture(), fb = b->Capture(), fc = c->Capture();
  EXPECT_TRUE(SameBytes(fa.rgb, fb.rgb));
  EXPECT_TRUE(SameBytes(fa.depth_mm, fb.depth_mm));
  EXPECT_TRUE(SameBytes(fa.thermal, fb.thermal));
  EXPECT_TRUE(SameBytes(fa.truth_mask, fb.truth_mask));
  EXPECT_FALSE(SameBytes(fa.rgb, fc.rgb));
}

// A colour-only rig (--no-thermal) renders no thermal image, and its RGB, depth and truth are
// those of the same world with a thermal camera, byte for byte: what a colour method sees does
// not depend on whether a thermal camera was there.
TEST(World, ARigWithNoThermalCameraSeesTheSameColourWithoutThermal) {
  SimConfig colour_only;
  colour_only.rig.has_thermal = false;
  auto with = MakeWorld(11), without = MakeWorld(11, colour_only);
  for (int k = 0; k < 40; ++k) {
    for (World* w : {with.get(), without.get()})
      w->Advance(k < 30 ? 2.5 : 0.3);
  }
  const sensors::Frame a = with->Capture(), b = without->Capture();
  EXPECT_FALSE(a.thermal.empty());
  EXPECT_TRUE(b.thermal.empty());
  EXPECT_TRUE(SameBytes(a.rgb, b.rgb));
  EXPECT_TRUE(SameBytes(a.depth_mm, b.depth_mm));
  EXPECT_TRUE(SameBytes(a.truth_mask, b.truth_mask));
  EXPECT_TRUE(with->Meta(150.0).has_thermal);
  EXPECT_FALSE(without->Meta(150.0).has_thermal);
}

// Pours into the target until it holds something, then returns the world.
std::unique_ptr<World> PouredWorld(std::uint64_t seed, const SimConfig& config = {}) {
  auto w = MakeWorld(seed, config);
  while (w->truth().target_ml < 120.0 && w->frame_index() < 900) {
    w->Advance(w->tilt_rad() < 84.0 * kDeg ? 1.0 : 0.0);
  }
  // Upright again and settled.
  for (int k = 0; k < 150; ++k)
    w->Advance(-std::clamp(5.0 * w->tilt_rad(), 0.0, 2.0));
  return w;
}

TEST(World, WaterIsAbsentFromDepthAndPresentInRgbAndThermal) {
  const auto poured_world = PouredWorld(5);
  const World& poured = *poured_world;
  ASSERT_GT(poured.truth().target_ml, 100.0);
  const sensors::Frame f = poured.Capture();
  const int liquid = cv::countNonZero(f.truth_mask);
  ASSERT_GT(liquid, 300);
  // Depth at liquid pixels is the container's inside, below the surface: deeper than the
  // surface's own depth would be.
  const auto& camera = poured.rig().rgb_camera();
  const double surface_z = poured.physics().TargetSurfaceHeightW();
  int checked = 0, below_surface = 0;
  for (int v = 0; v < f.truth_mask.rows; ++v) {
    for (int u = 0; u < f.truth_mask.cols; ++u) {
      if (!f.truth_mask.at<std::uint8_t>(v, u) || f.depth_mm.at<std::uint16_t>(v, u) == 0) continue;
      const double z_c = f.depth_mm.at<std::uint16_t>(v, u) * 0.001;
      const Eigen::Vector3d d_C((u - camera.intrinsics.cx) / camera.intrinsics.fx,
                                (v - camera.intrinsics.cy) / camera.intrinsics.fy, 1.0);
      const Eigen::Vector3d p_W = camera.X_WC * (d_C * z_c);
      ++checked;
      if (p_W.z() < surface_z - 0.004) ++below_surface;
    }
  }
  ASSERT_GT(checked, 200);
  EXPECT_GT(below_surface, 0.9 * checked) << "depth must see through water to the container";
  // And thermal sees it hot.
  double hi = 0;
  cv::minMaxLoc(f.thermal, nullptr, &hi);
  EXPECT_GT(hi * 0.01 - 273.15, 80.0);
}

TEST(World, ThermalIsOffsetFromRgbByTheConfiguredMount) {
  SimConfig config;
  const auto w = MakeWorld(1, config);
  const auto& rgb = w->rig().rgb_camera();
  const auto& th = w->rig().thermal_camera();
  const Eigen::Vector3d offset_C(config.rig.thermal_offset_C[0], config.rig.thermal_offset_C[1],
                                 config.rig.thermal_offset_C[2]);
  EXPECT_LT((th.X_WC.translation() - rgb.X_WC * offset_C).norm(), 1e-12);
  // The hot liquid's centroid in thermal pixels is far from its RGB centroid (they do not line
  // up without registration), and matches the RGB centroid carried through the thermal camera's
  // own projection of the same surface.
  const auto poured_world = PouredWorld(5, config);
  const World& poured = *poured_world;
  const sensors::Frame f = poured.Capture();
  const cv::Moments m_rgb = cv::moments(f.truth_mask, true);
  ASSERT_GT(m_rgb.m00, 300);
  const Eigen::Vector2d c_rgb(m_rgb.m10 / m_rgb.m00, m_rgb.m01 / m_rgb.m00);
  cv::Mat celsius;
  f.thermal.convertTo(celsius, CV_32F, 0.01, -273.15);
  const cv::Mat hot = celsius > 70.0f;
  const cv::Moments m_th = cv::moments(hot, true);
  ASSERT_GT(m_th.m00, 300);
  const Eigen::Vector2d c_th(m_th.m10 / m_th.m00, m_th.m01 / m_th.m00);
  // The same world point (the liquid centroid, on the surface plane) in both cameras.
  const double z = poured.physics().TargetSurfaceHeightW();
  const Eigen::Vector3d d = rgb.RayDirection_W(c_rgb.x(), c_rgb.y());
  const Eigen::Vector3d p = rgb.Origin_W() + d * ((z - rgb.Origin_W().z()) / d.z());
  const Eigen::Vector2d expected_th = th.Project(p);
  EXPECT_GT((c_th - c_rgb).norm(), 10.0);
  // The two cameras see slightly different parts of the surface past the rim: a few pixels.
  EXPECT_LT((c_th - expected_th).norm(), 5.0);

  // With the thermal camera mounted on the RGB camera's centre, looking the same way, with the
  // same lens, the two line up.
  SimConfig aligned = config;
  aligned.rig.thermal_offset_C = {0, 0, 0};
  aligned.rig.thermal_rotation_deg = {0, 0, 0};
  aligned.rig.thermal = aligned.rig.rgb;
  aligned.rig.thermal.height = 480;
  const auto same = MakeWorld(1, aligned);
  EXPECT_LT(
      (same->rig().thermal_camera().X_WC.matrix() - same->rig().rgb_camera().X_WC.matrix()).norm(),
      1e-12);
}

TEST(World, WristRespectsBaxterLimits) {
  auto w = MakeWorld(2);
  for (int k = 0; k < 60; ++k)
    w->Advance(100.0);  // far above the 4 rad/s limit
  EXPECT_LE(std::abs(w->wrist_velocity_rad_s()), 4.0 + 1e-9);
  for (int k = 0; k < 120; ++k)
    w->Advance(4.0);
  EXPECT_LE(std::abs(w->wrist_angle_rad()), 3.059 + 1e-9);
  w->Advance(std::nan(""));  // a NaN command is no motion, not a crash
  EXPECT_TRUE(std::isfinite(w->wrist_angle_rad()));
}

TEST(World, TargetRegionsCoverTheMugsInsideAndOutside) {
  const auto w = MakeWorld(4);
  const cv::Mat regions = w->TargetRegions();
  EXPECT_GT(cv::countNonZero(regions == 255), 1000);
  EXPECT_GT(cv::countNonZero(regions == 128), 1000);
}

}  // namespace
}  // namespace decant::sim
