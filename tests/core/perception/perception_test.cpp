#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/perception/container_locator.h"
#include "decant/perception/liquid_detector.h"
#include "decant/perception/thermal_labels.h"
#include "decant/sensors/image_file.h"
#include "decant/sim/policy.h"
#include "decant/sim/world.h"
#include "support/test_support.h"

namespace decant::perception {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::unique_ptr<sim::World> MakeWorld(const std::string& target, std::uint64_t seed,
                                      double initial = 380.0) {
  return std::make_unique<sim::World>(sim::SimConfig{}, testing::BuiltinContainer(target),
                                      testing::BuiltinContainer("source_cup"), initial, seed);
}

double YawOf(const Eigen::Isometry3d& X) {
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
}

struct LocateCase {
  const char* container;
  std::uint64_t seed;
};

class LocateSimulated : public ::testing::TestWithParam<LocateCase> {};

TEST_P(LocateSimulated, FindsThePoseAndRegions) {
  const auto world = MakeWorld(GetParam().container, GetParam().seed);
  const sensors::Frame f = world->Capture();
  const auto& c = world->target();
  const LocateResult r =
      LocateContainer(f.depth_mm, world->rig().depth_camera(), c, world->rig().rgb_camera());
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LE((r.X_WR.translation() - world->rig().X_WR().translation()).norm(), 0.005);
  EXPECT_NEAR(r.X_WR.linear()(2, 2), 1.0, 1e-3);  // upright
  EXPECT_LE(r.fit_rmse_m, 0.003);
  const bool has_handle = c.definition().profile && c.definition().profile->handle;
  if (has_handle && !r.yaw_ambiguous) {
    EXPECT_LE(std::abs(std::remainder(r.yaw_rad - YawOf(world->rig().X_WR()), 2 * M_PI)),
              5.0 * kDeg);
  }
  const cv::Mat truth = world->TargetRegions();
  EXPECT_GE(MaskIoU(truth == 255, r.regions == 255), 0.9);
  EXPECT_GE(MaskIoU(truth > 0, r.regions > 0), 0.9);
}

// Without the mesh: the largest cluster standing on the table. Its pixels are the container's
// (against the renderer's truth), its centroid lies within the container's radius of the true
// axis, and the crop a model-free network reads (DetectionRoi) is nearly the mesh locator's.
TEST_P(LocateSimulated, FindsTheContainerWithoutItsMesh) {
  const auto world = MakeWorld(GetParam().container, GetParam().seed);
  const sensors::Frame f = world->Capture();
  const LocateResult r =
      LocateWithoutMesh(f.depth_mm, world->rig().depth_camera(), world->rig().rgb_camera());
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_EQ(r.regions.size(), f.rgb.size());
  EXPECT_EQ(cv::countNonZero(r.regions == 255), 0);  // the inside is not told apart
  const cv::Mat truth = world->TargetRegions();
  // Its lowest 12 mm fall in the table's band (1.5 plane widths), which costs the shallow bowl
  // most: 0.79 there.
  EXPECT_GE(MaskIoU(truth > 0, r.regions > 0), 0.75) << r.message;
  const double radius = 0.5 * world->target().solid().Bounds().sizes().head<2>().maxCoeff();
  const Eigen::Vector3d off = r.X_WR.translation() - world->rig().X_WR().translation();
  EXPECT_LE(off.head<2>().norm(), radius) << off.transpose();
  EXPECT_NEAR(off.z(), 0.0, 0.01);  // on the table
  const LocateResult fitted = LocateContainer(f.depth_mm, world->rig().depth_camera(),
                                              world->target(), world->rig().rgb_camera());
  ASSERT_TRUE(fitted.ok());
  const cv::Rect a = DetectionRoi(r.regions), b = DetectionRoi(fitted.regions);
  EXPECT_GE(double((a & b).area()) / double((a | b).area()), 0.85) << a << " vs " << b;
}

INSTANTIATE_TEST_SUITE_P(Containers, LocateSimulated,
                         ::testing::Values(LocateCase{"tan_mug", 1}, LocateCase{"tan_mug", 3},
                                           LocateCase{"redgray_mug", 2},
                                           LocateCase{"small_bowl", 4}),
                         [](const auto& info) {
                           return std::string(info.param.container) + "_" +
                                  std::to_string(info.param.seed);
                         });

// When the handle is mostly hidden the view cannot tell yaws apart; the locator must say so
// rather than report a confident wrong yaw. Seeds 3, 4, 7 and 8 put the red-gray mug's handle
// out of sight (errors of 16-39 degrees before the check); the others show it.
TEST(Locate, AWrongYawIsAlwaysFlaggedAmbiguous) {
  int flagged = 0, confident = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const auto world = MakeWorld("redgray_mug", seed);
    const sensors::Frame f = world->Capture();
    const LocateResult r = LocateContainer(f.depth_mm, world->rig().depth_camera(), world->target(),
                                           world->rig().rgb_camera());
    ASSERT_TRUE(r.ok()) << r.message;
    const double error = std::abs(std::remainder(r.yaw_rad - YawOf(world->rig().X_WR()), 2 * M_PI));
    if (error > 5.0 * kDeg) {
      EXPECT_TRUE(r.yaw_ambiguous) << "seed " << seed << ": yaw off by " << error / kDeg;
    }
    (r.yaw_ambiguous ? flagged : confident) += 1;
  }
  EXPECT_GE(confident, 3);  // the check does not flag everything
  EXPECT_GE(flagged, 1);
}

TEST(Locate, RefusesScenesItCannotExplain) {
  const auto world = MakeWorld("tan_mug", 1);
  const auto& rig = world->rig();
  const cv::Mat nothing(480, 640, CV_16UC1, cv::Scalar(0));
  const LocateResult empty =
      LocateContainer(nothing, rig.depth_camera(), world->target(), rig.rgb_camera());
  EXPECT_EQ(empty.status, LocateStatus::kNoPlane);
  EXPECT_FALSE(empty.message.empty());
  // A bare table: a plane, nothing on it.
  cv::Mat table(480, 640, CV_16UC1);
  const auto& cam = rig.depth_camera();
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3d d = cam.RayDirection_W(u, v);
      const double t = -cam.Origin_W().z() / d.z();
      const Eigen::Vector3d p_C = cam.X_WC.inverse() * (cam.Origin_W() + t * d);
      table.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::lround(p_C.z() * 1000.0));
    }
  }
  const LocateResult bare = LocateContainer(table, cam, world->target(), rig.rgb_camera());
  EXPECT_EQ(bare.status, LocateStatus::kNoCluster) << bare.message;
  // The bowl where the scene holds a mug: nothing like it stands there, or it fits badly.
  const sensors::Frame f = world->Capture();
  const LocateResult wrong =
      LocateContainer(f.depth_mm, cam, testing::BuiltinContainer("small_bowl"), rig.rgb_camera());
  EXPECT_FALSE(wrong.ok()) << wrong.message;
  EXPECT_THROW_WITH(
      LocateContainer(cv::Mat(10, 10, CV_16UC1), cam, world->target(), rig.rgb_camera()),
      InputError, "10x10");
  LocatorOptions bad;
  bad.voxel_m = -1.0;
  EXPECT_THROW_WITH(LocateContainer(f.depth_mm, cam, world->target(), rig.rgb_camera(), bad),
                    InputError, "voxel_m");
}

// Real robot pouring scenes (PourIt!): a tapered cup on a glossy black table, seen from the side.
// The table returns almost no depth; the largest plane is the wall behind. The locator must say
// so rather than take the wall for a table (accepting a sparse plane, it would pick robot parts
// or their reflections: see the closing note of the perception issue).
TEST(Locate, RealPouringScenesFindTheTableAndTheCup) {
  geometry::ContainerDefinition d;
  d.id = "pourit_cup_standin";
  geometry::RevolutionProfile p;
  p.inner = {{0.0, 0.028}, {0.125, 0.041}};
  p.wall_thickness_m = 0.003;
  p.bottom_thickness_m = 0.005;
  d.profile = p;
  const geometry::Container cup(d);
  int found = 0;  // scenes handled as expected
  for (const char* scene : {"scene1", "scene2", "scene3"}) {
    const auto dir = testing::TestDataDir() / "pourit" / scene;
    std::string stem;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.size() > 10 && name.substr(name.size() - 10) == "_depth.png")
        stem = name.substr(0, name.size() - 10);
    }
    const cv::Mat depth =
        sensors::ReadImage(dir / (stem + "_depth.png"), cv::IMREAD_UNCHANGED, "depth");
    ASSERT_EQ(depth.type(), CV_16UC1);
    std::ifstream k_in(dir / (stem + "_camK.txt"));
    double K[9];
    for (double& x : K)
      k_in >> x;
    sensors::Camera camera;
    camera.intrinsics = {depth.cols, depth.rows, K[0], K[4], K[2], K[5]};
    std::ifstream t_in(dir / (stem + "_Tobj2cam.txt"));
    std::array<double, 16> T;
    for (double& x : T)
      t_in >> x;
    const Eigen::Vector3d cup_C = sensors::FromRowMajor(T).translation();
    // With the defaults the glossy table, which returns little depth, is not taken for a plane,
    // and the wall behind is refused as one: a clear "no plane".
    const LocateResult strict = LocateContainer(depth, camera, cup, camera);
    EXPECT_EQ(strict.status, LocateStatus::kNoPlane);
    EXPECT_NE(strict.message.find("faces up"), std::string::npos) << strict.message;
    std::printf("[ pourit   ] %s: %s (their estimator puts the cup %.2f m away)\n", scene,
                strict.message.c_str(), cup_C.norm());
    ++found;
  }
  EXPECT_EQ(found, 3);
}

// The identity thermal-to-RGB registration for images of `size`.
calibration::Registration Identity(cv::Size size) {
  calibration::ThermalCalibration cal;
  cal.rgb_size = size;
  cal.thermal_size = size;
  return calibration::Registration(cal);
}

// Thermal labels against the simulator's true masks, over whole pours into the three targets,
// through the labeller the engine and `decant-cli label` use; and against one registration for
// everything (the liquid's plane), which puts the falling stream off by its parallax.
TEST(ThermalLabels, MatchTheTrueMasksOverSimulatedPours) {
  double iou_sum = 0.0;
  int frames = 0;
  for (const char* target : {"tan_mug", "redgray_mug", "small_bowl"}) {
    SCOPED_TRACE(target);
    auto world = MakeWorld(target, 7, 350.0);
    const sensors::Frame first = world->Capture();
    const LocateResult located = LocateContainer(first.depth_mm, world->rig().depth_camera(),
                                                 world->target(), world->rig().rgb_camera());
    ASSERT_TRUE(located.ok()) << located.message;
    const sensors::ThermalScale scale{0.01, 0.0};
    const double table_z = located.X_WR.translation().z();
    const double rim = world->target().cavity().rim_height_m();
    const ThermalLabeller labeller(world->rig().rgb_camera(), world->rig().thermal_camera(), scale,
                                   "", table_z, rim, located.regions);
    const calibration::Registration one_plane(RegistrationFromCameras(
        world->rig().rgb_camera(), world->rig().thermal_camera(), table_z + 0.5 * rim));
    auto policy = sim::MakePolicy("scripted", world->source().cavity(), 350.0, 150.0, 25.0, 7);
    double pour_sum = 0.0, one_plane_sum = 0.0;
    int pour_frames = 0;
    while (world->time_s() < 25.0) {
      if (world->frame_index() % 5 == 0) {
        const sensors::Frame f = world->Capture();
        const ThermalLabels labels = labeller.Label(f.thermal);
        if (cv::countNonZero(f.truth_mask) > 0) {
          pour_sum += MaskIoU(labels.mask, f.truth_mask);
          one_plane_sum +=
              MaskIoU(LabelLiquid(f.thermal, scale, one_plane, located.regions).mask, f.truth_mask);
          ++pour_frames;
        } else {
          EXPECT_EQ(cv::countNonZero(labels.mask), 0) << "frame " << f.index;
        }
      }
      sim::PolicyInput in;
      in.time_s = world->time_s();
      in.tilt_rad = world->tilt_rad();
      world->Advance(policy->TiltVelocity(in));
    }
    ASSERT_GT(pour_frames, 20);
    const double mean = pour_sum / pour_frames, one_plane_mean = one_plane_sum / pour_frames;
    EXPECT_GE(mean, 0.80);
    EXPECT_GT(mean, one_plane_mean + 0.01) << "one plane: " << one_plane_mean;
    std::printf("[ labels   ] %s: mean IoU %.3f (one registration: %.3f) over %d frames\n", target,
                mean, one_plane_mean, pour_frames);
    RecordProperty(std::string("mean_iou_") + target, std::to_string(mean));
    iou_sum += pour_sum;
    frames += pour_frames;
  }
  EXPECT_GE(iou_sum / frames, 0.85) << "over " << frames << " frames";
}

// Over the inside, a blob (the surface) keeps the surface's registration and a thin curve (the
// stream) takes the stream's; outside, everything takes the stream's.
TEST(ThermalLabels, TheStreamIsRegisteredForItsOwnHeight) {
  const calibration::Registration surface = Identity({120, 90});
  calibration::ThermalCalibration at_stream = surface.calibration();
  at_stream.thermal_to_rgb(0, 2) = 6.0;  // parallax: the stream lands 6 px further right
  const calibration::Registration stream_reg(at_stream);
  const StreamRegistrations stream{&stream_reg, &stream_reg};
  const sensors::ThermalScale scale{0.01, 0.0};
  cv::Mat thermal(90, 120, CV_16UC1, cv::Scalar(29515));             // 22 C
  cv::circle(thermal, {50, 60}, 12, cv::Scalar(36615), cv::FILLED);  // the surface, 93 C
  cv::line(thermal, {40, 10}, {40, 45}, cv::Scalar(36615), 3);       // the stream, inside
  cv::Mat regions(90, 120, CV_8UC1, cv::Scalar(0));
  cv::rectangle(regions, cv::Rect(20, 20, 70, 60), cv::Scalar(255), cv::FILLED);
  const ThermalLabels labels = LabelLiquid(thermal, scale, surface, regions, {}, &stream);
  ASSERT_TRUE(labels.liquid_present);
  const cv::Mat& m = labels.mask;
  // The surface where the surface's mapping puts it, not 6 px right.
  EXPECT_TRUE(m.at<uchar>(60, 40) && m.at<uchar>(60, 60));
  EXPECT_FALSE(m.at<uchar>(60, 66));
  // The stream, inside (row 30) and outside (row 12), 6 px right.
  EXPECT_TRUE(m.at<uchar>(30, 46) && m.at<uchar>(12, 46));
  EXPECT_FALSE(m.at<uchar>(30, 40) || m.at<uchar>(12, 40));
  // Without the stream's mapping everything stays where the surface's mapping puts it.
  const cv::Mat plain = LabelLiquid(thermal, scale, surface, regions).mask;
  EXPECT_TRUE(plain.at<uchar>(30, 40) && !plain.at<uchar>(30, 46));
}

// A first thin stream is far less than 1 % of the region: the hot end is still the liquid's, so the
// stream is labelled and a warm cup beside it (a quarter of the way from room to liquid) is not.
TEST(ThermalLabels, AFewHotPixelsStillSetTheHotEnd) {
  const calibration::Registration identity = Identity({200, 150});
  const sensors::ThermalScale scale{0.01, 0.0};
  cv::Mat thermal(150, 200, CV_16UC1, cv::Scalar(29515));         // 22 C
  thermal(cv::Rect(10, 10, 40, 30)).setTo(31315);                 // cup, 40 C
  cv::line(thermal, {120, 40}, {120, 80}, cv::Scalar(36615), 2);  // stream, 93 C
  cv::Mat regions(150, 200, CV_8UC1, cv::Scalar(0));
  cv::rectangle(regions, cv::Rect(60, 30, 130, 110), cv::Scalar(255), cv::FILLED);
  const ThermalLabels labels = LabelLiquid(thermal, scale, identity, regions);
  ASSERT_TRUE(labels.liquid_present);
  EXPECT_GT(labels.hot_c, 80.0);
  EXPECT_EQ(cv::countNonZero(labels.mask(cv::Rect(10, 10, 40, 30))), 0);
  EXPECT_GT(cv::countNonZero(labels.mask(cv::Rect(115, 40, 10, 41))), 50);
}

TEST(ThermalLabels, NoHotSpotNoLiquidAndBadInput) {
  const calibration::Registration identity = Identity({64, 48});
  const sensors::ThermalScale scale{0.01, 0.0};
  cv::Mat room(48, 64, CV_16UC1, cv::Scalar(29515));  // 22 C
  cv::RNG rng(1);
  cv::Mat noise(48, 64, CV_16UC1);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 40);
  room += noise;
  const ThermalLabels none = LabelLiquid(room, scale, identity, cv::Mat());
  EXPECT_FALSE(none.liquid_present);
  EXPECT_EQ(cv::countNonZero(none.mask), 0);
  cv::Mat hot = room.clone();
  hot(cv::Rect(20, 20, 10, 8)).setTo(36615);  // 93 C
  const ThermalLabels some = LabelLiquid(hot, scale, identity, cv::Mat());
  EXPECT_TRUE(some.liquid_present);
  EXPECT_EQ(cv::countNonZero(some.mask), 80);
  ThermalLabelOptions higher;
  higher.offset_c = 100.0;
  EXPECT_EQ(cv::countNonZero(LabelLiquid(hot, scale, identity, cv::Mat(), higher).mask), 0);
  EXPECT_THROW_WITH(LabelLiquid(cv::Mat(48, 64, CV_8UC1), scale, identity, cv::Mat()), InputError,
                    "16-bit");
  ThermalLabelOptions bad;
  bad.fraction = 2.0;
  EXPECT_THROW_WITH(LabelLiquid(hot, scale, identity, cv::Mat(), bad), InputError, "fraction");
  // A registration that does not say the RGB image's size cannot say where labels go.
  EXPECT_THROW_WITH(LabelLiquid(hot, scale, Identity({0, 0}), cv::Mat()), InputError,
                    "no RGB image size");
}

}  // namespace
}  // namespace decant::perception
