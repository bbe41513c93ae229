#include "decant/calibration/thermal_to_rgb.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/sim/record.h"
#include "support/test_support.h"

namespace decant::calibration {
namespace {

// The simulator's heated-checkerboard views, rendered once for the suite, and the boards found in
// them once each way (finding them is most of a calibration's time): by the one-call calibration
// (the paper's affine model), and by DetectBoards alone, which the cases refit with Resolve.
class SimulatedPairs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    sim::CalibrationOptions o;
    o.views = 10;
    o.seed = 1;
    o.out = dir_->path();
    sim::RenderCalibrationViews(o);
    pairs_ = new std::vector<ImagePair>(LoadImagePairs(dir_->path()));
    affine_ =
        new ThermalCalibration(CalibrateThermalToRgb(*pairs_, Options(MappingModel::kAffine)));
    progress_ = new std::vector<std::pair<int, int>>;
    detected_ = new ThermalCalibration(
        DetectBoards(*pairs_, Options(MappingModel::kAffine),
                     [](int done, int total) { progress_->emplace_back(done, total); }));
  }
  static void TearDownTestSuite() {
    delete detected_;
    delete progress_;
    delete affine_;
    delete pairs_;
    delete dir_;
  }
  static ThermalCalibrationOptions Options(MappingModel model) {
    ThermalCalibrationOptions o;
    o.model = model;
    o.board = ParseBoard("8x6", 0.03);
    return o;
  }
  // Largest distance, over the table area, between where the recovered and the true mapping put
  // each RGB pixel's thermal point.
  static double WorstTableError(const ThermalCalibration& cal) {
    cv::FileStorage fs((dir_->path() / "true_mapping.yaml").string(), cv::FileStorage::READ);
    cv::Mat H;
    cv::Rect area;
    fs["H_thermal_to_rgb"] >> H;
    fs["table_area_rgb_px"] >> area;
    const cv::Matx33d truth_inv = cv::Matx33d(H).inv();
    double worst = 0.0;
    for (int v = area.y; v < area.y + area.height; v += 5) {
      for (int u = area.x; u < area.x + area.width; u += 5) {
        const cv::Vec3d t = truth_inv * cv::Vec3d(u, v, 1.0);
        const cv::Point2d back = cal.ThermalToRgb({t[0] / t[2], t[1] / t[2]});
        worst = std::max(worst, std::hypot(back.x - u, back.y - v));
      }
    }
    return worst;
  }
  static testing::TempDir* dir_;
  static std::vector<ImagePair>* pairs_;
  static ThermalCalibration* affine_;                  // CalibrateThermalToRgb, affine
  static ThermalCalibration* detected_;                // DetectBoards alone
  static std::vector<std::pair<int, int>>* progress_;  // DetectBoards' (done, total) calls
};
testing::TempDir* SimulatedPairs::dir_ = nullptr;
std::vector<ImagePair>* SimulatedPairs::pairs_ = nullptr;
ThermalCalibration* SimulatedPairs::affine_ = nullptr;
ThermalCalibration* SimulatedPairs::detected_ = nullptr;
std::vector<std::pair<int, int>>* SimulatedPairs::progress_ = nullptr;

TEST_F(SimulatedPairs, AffineMeetsThePapersAccuracy) {
  const ThermalCalibration& cal = *affine_;
  EXPECT_GE(cal.views_used(), 6);
  EXPECT_LE(cal.rms_px, 1.0);
  EXPECT_LE(WorstTableError(cal), 2.0);
  EXPECT_DOUBLE_EQ(cal.thermal_to_rgb(2, 0), 0.0);  // affine
  for (const auto& v : cal.views) {
    if (!v.used) {
      EXPECT_FALSE(v.reason.empty()) << v.name;
    }
  }
}

TEST_F(SimulatedPairs, HomographyOptionAndResolveWithExclusion) {
  // Finding the boards does not depend on the model (DetectingOnceThenResolvingGivesTheSameFit
  // shows the two paths agree): the homography is fitted to the boards found once.
  const ThermalCalibration cal = Resolve(*detected_, {}, Options(MappingModel::kHomography));
  EXPECT_EQ(cal.model, MappingModel::kHomography);
  // The one-call calibration fits the model it is asked for too: on the first eight pairs, what
  // Resolve fits to the boards found once with the other views left out.
  const std::vector<ImagePair> eight(pairs_->begin(), pairs_->begin() + 8);
  const ThermalCalibration direct =
      CalibrateThermalToRgb(eight, Options(MappingModel::kHomography));
  std::vector<std::string> others;
  for (std::size_t k = 8; k < detected_->views.size(); ++k)
    others.push_back(detected_->views[k].name);
  const ThermalCalibration same = Resolve(*detected_, others, Options(MappingModel::kHomography));
  EXPECT_EQ(direct.model, MappingModel::kHomography);
  EXPECT_NE(direct.thermal_to_rgb(2, 0), 0.0) << "a homography, not an affine map";
  EXPECT_LT(cv::norm(cv::Mat(direct.thermal_to_rgb), cv::Mat(same.thermal_to_rgb)), 1e-9);
  EXPECT_LE(cal.rms_px, 1.0);
  // Its extra freedom fits the boards' plane and extrapolates less well over the whole table
  // than the paper's affine model does.
  EXPECT_LE(WorstTableError(cal), 4.0);
  std::string first_used;
  for (const auto& v : cal.views) {
    if (v.used) {
      first_used = v.name;
      break;
    }
  }
  const ThermalCalibration again = Resolve(cal, {first_used}, Options(MappingModel::kHomography));
  EXPECT_EQ(again.views_used(), cal.views_used() - 1);
  for (const auto& v : again.views) {
    if (v.name == first_used) {
      EXPECT_FALSE(v.used);
      EXPECT_EQ(v.reason, "excluded by the user");
    }
  }
}

TEST_F(SimulatedPairs, DetectingOnceThenResolvingGivesTheSameFit) {
  const int total = static_cast<int>(pairs_->size());
  ASSERT_EQ(detected_->views.size(), pairs_->size());
  ASSERT_FALSE(progress_->empty());
  EXPECT_EQ(progress_->front().first, 0);
  EXPECT_EQ(progress_->back().first, total);
  for (const auto& [done, of] : *progress_)
    EXPECT_EQ(of, total);
  for (const auto& v : detected_->views) {
    EXPECT_EQ(v.used, v.rgb_found && v.thermal_found) << v.name;
    EXPECT_EQ(v.thermal_detected.empty(), !v.thermal_found) << v.name;
  }
  const ThermalCalibration resolved = Resolve(*detected_, {}, Options(MappingModel::kAffine));
  EXPECT_LT(cv::norm(cv::Mat(affine_->thermal_to_rgb), cv::Mat(resolved.thermal_to_rgb)), 1e-9);
  EXPECT_DOUBLE_EQ(affine_->rms_px, resolved.rms_px);
}

TEST_F(SimulatedPairs, SavesAndLoadsThroughYaml) {
  const ThermalCalibration& cal = *affine_;
  testing::TempDir out;
  cal.Save(out / "cal.yaml");
  const ThermalCalibration back = ThermalCalibration::Load(out / "cal.yaml");
  EXPECT_EQ(back.model, cal.model);
  EXPECT_LT(cv::norm(cv::Mat(back.thermal_to_rgb), cv::Mat(cal.thermal_to_rgb)), 1e-9);
  EXPECT_EQ(back.rgb_size, cal.rgb_size);
  EXPECT_EQ(back.thermal_size, cal.thermal_size);
  ASSERT_EQ(back.views.size(), cal.views.size());
  for (std::size_t i = 0; i < cal.views.size(); ++i) {
    EXPECT_EQ(back.views[i].name, cal.views[i].name);
    EXPECT_EQ(back.views[i].used, cal.views[i].used);
    EXPECT_DOUBLE_EQ(back.views[i].rms_px, cal.views[i].rms_px);
    EXPECT_EQ(back.views[i].reason, cal.views[i].reason);
  }
  EXPECT_DOUBLE_EQ(back.rms_px, cal.rms_px);
  // OpenCV's spelling of a NaN, and a view's reason with quotes in it, come back as written.
  ThermalCalibration odd = cal;
  odd.views.front().rms_px = std::numeric_limits<double>::quiet_NaN();
  odd.views.front().reason = "the \"first pair's\" size";
  odd.Save(out / "odd.yaml");
  const ThermalCalibration odd_back = ThermalCalibration::Load(out / "odd.yaml");
  EXPECT_TRUE(std::isnan(odd_back.views.front().rms_px));
  EXPECT_EQ(odd_back.views.front().reason, odd.views.front().reason);
}

TEST(ThermalCalibration, MalformedFilesFailClearly) {
  testing::TempDir dir;
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "missing.yaml"), InputError, "no such file");
  testing::WriteText(dir / "garbage.yaml", "{{{{ not yaml");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "garbage.yaml"), InputError, "garbage.yaml");
  testing::WriteText(dir / "nomodel.yaml", "%YAML:1.0\n---\nrms_px: 1.0\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "nomodel.yaml"), InputError, "model");
  testing::WriteText(dir / "badmatrix.yaml",
                     "%YAML:1.0\n---\nmodel: affine\nthermal_to_rgb: !!opencv-matrix\n   rows: 2\n "
                     "  cols: 2\n   dt: d\n   "
                     "data: [1, 0, 0, 1]\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "badmatrix.yaml"), InputError, "thermal_to_rgb",
                    "3x3");
  const std::string head =
      "%YAML:1.0\n---\nmodel: homography\nthermal_to_rgb: !!opencv-matrix\n   rows: 3\n   cols: "
      "3\n   dt: d\n   data: [ 2., 0., 5., 0., 2., 7., 0., 0., 1. ]\n";
  testing::WriteText(dir / "good.yaml", head +
                                            "rgb_size: [ 640, 480 ]\nthermal_size: [ 320, 240 ]\n"
                                            "views:\n   - { name: \"0001\", used: 1 }\n");
  const ThermalCalibration good = ThermalCalibration::Load(dir / "good.yaml");
  EXPECT_EQ(good.model, MappingModel::kHomography);
  EXPECT_DOUBLE_EQ(good.thermal_to_rgb(1, 2), 7.0);
  EXPECT_EQ(good.thermal_size, cv::Size(320, 240));
  ASSERT_EQ(good.views.size(), 1u);
  EXPECT_EQ(good.views[0].name, "0001");  // kept as written, not read as the number 1
  EXPECT_TRUE(good.views[0].used);
  testing::WriteText(dir / "noviews.yaml",
                     head + "rgb_size: [ 640, 480 ]\nthermal_size: [ 320, 240 ]\n");
  EXPECT_TRUE(ThermalCalibration::Load(dir / "noviews.yaml").views.empty());
  testing::WriteText(dir / "badsize.yaml", head + "rgb_size: [ 640, wide ]\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "badsize.yaml"), InputError, "rgb_size", "wide");
  testing::WriteText(dir / "nosize.yaml", head + "rgb_size: [ 640, 480 ]\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "nosize.yaml"), InputError, "thermal_size");
  testing::WriteText(dir / "nan.yaml",
                     "model: affine\nthermal_to_rgb: { rows: 3, cols: 3, data: [ "
                     "1, 0, 0, 0, .nan, 0, 0, 0, 1 ] }\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "nan.yaml"), InputError, "not finite");
  testing::WriteText(dir / "badview.yaml",
                     head +
                         "rgb_size: [ 640, 480 ]\nthermal_size: [ 320, 240 ]\nviews:\n   - "
                         "{ name: a, used: maybe }\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "badview.yaml"), InputError, "used", "maybe");
  testing::WriteText(dir / "flowview.yaml", head +
                                                "rgb_size: [ 640, 480 ]\nthermal_size: [ 320, "
                                                "240 ]\nviews:\n   - { name:a, used:1 }\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "flowview.yaml"), InputError, "without a name");
  testing::WriteText(dir / "list.yaml", "- 1\n- 2\n");
  EXPECT_THROW_WITH(ThermalCalibration::Load(dir / "list.yaml"), InputError, "mapping");
}

// The CI fuzz run's input that made OpenCV's YAML parser loop for ever (the fourth such file
// kept in tests/data/fuzz/calibration_yaml): every one of them is now a prompt, clear refusal.
TEST(ThermalCalibration, InputsThatHungOpenCvAreRefused) {
  const auto dir = testing::TestDataDir() / "fuzz" / "calibration_yaml";
  int hangs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind("timeout-", 0) != 0) continue;
    ++hangs;
    const std::string name = entry.path().filename().string();
    EXPECT_THROW_WITH(ThermalCalibration::Load(entry.path()), InputError, name.c_str());
  }
  EXPECT_EQ(hangs, 4);
}

TEST(ThermalCalibration, BlankPairsAreRejectedWithReasons) {
  std::vector<ImagePair> pairs{{"blank", cv::Mat(480, 640, CV_8UC3, cv::Scalar(100, 100, 100)),
                                cv::Mat(512, 640, CV_16UC1, cv::Scalar(29500))}};
  ThermalCalibrationOptions o;
  o.board = ParseBoard("8x6", 0.03);
  EXPECT_THROW_WITH(CalibrateThermalToRgb(pairs, o), InputError, "0 usable view(s)", "blank",
                    "RGB");
  EXPECT_THROW_WITH(LoadImagePairs("/nonexistent"), InputError, "rgb/");
}

TEST(Registration, WarpsThermalPixelsToWhereTheMappingSays) {
  ThermalCalibration cal;
  cal.model = MappingModel::kAffine;
  cal.thermal_to_rgb = cv::Matx33d(0.9, 0.0, 12.0, 0.0, 0.9, -20.0, 0, 0, 1);
  cal.rgb_size = {640, 480};
  cal.thermal_size = {640, 512};
  cv::Mat thermal(512, 640, CV_16UC1, cv::Scalar(0));
  cv::circle(thermal, {300, 300}, 6, cv::Scalar(36000), -1);
  const cv::Mat warped = Registration(cal).WarpToRgb(thermal);
  const cv::Moments m = cv::moments(warped > 30000, true);
  ASSERT_GT(m.m00, 10);
  EXPECT_NEAR(m.m10 / m.m00, 0.9 * 300 + 12, 0.5);
  EXPECT_NEAR(m.m01 / m.m00, 0.9 * 300 - 20, 0.5);
  EXPECT_EQ(warped.size(), cv::Size(640, 480));
  const cv::Point2d round_trip = cal.RgbToThermal(cal.ThermalToRgb({123.0, 45.0}));
  EXPECT_NEAR(round_trip.x, 123.0, 1e-9);
  // A box of the RGB image is exactly that part of the whole warp, for either model; one partly
  // outside the image is clipped to it.
  for (const MappingModel model : {MappingModel::kAffine, MappingModel::kHomography}) {
    cal.model = model;
    cal.thermal_to_rgb(2, 0) = model == MappingModel::kHomography ? 1e-5 : 0.0;
    const Registration registration(cal);
    const cv::Mat whole = registration.WarpToRgb(thermal);
    const cv::Rect box(250, 230, 60, 40);
    const cv::Mat part = registration.WarpToRgb(thermal, cv::INTER_LINEAR, box);
    ASSERT_EQ(part.size(), box.size());
    EXPECT_EQ(cv::norm(part, whole(box), cv::NORM_INF), 0.0);
    EXPECT_GT(cv::countNonZero(part > 30000), 10);
    EXPECT_EQ(registration.WarpToRgb(thermal, cv::INTER_LINEAR, {600, 470, 100, 100}).size(),
              cv::Size(40, 10));
  }
}

// The RGB box that reads a box of thermal pixels holds every RGB pixel the warp gives a value
// from them, and little more; a mapping that folds the box behind the camera gives the whole image.
TEST(Registration, TheBoxReadingAThermalBoxHoldsEveryPixelWarpedFromIt) {
  ThermalCalibration cal;
  cal.model = MappingModel::kHomography;
  cal.rgb_size = {640, 480};
  cal.thermal_size = {320, 240};
  for (const cv::Matx33d& H : {cv::Matx33d(1.9, 0.1, 20.0, -0.05, 2.1, 10.0, 0, 0, 1),
                               cv::Matx33d(2.0, 0.0, 5.0, 0.0, 2.0, -7.0, 2e-4, -1e-4, 1.0)}) {
    cal.thermal_to_rgb = H;
    const Registration registration(cal);
    for (const cv::Rect& box : {cv::Rect(100, 80, 1, 1), cv::Rect(2, 6, 7, 3),
                                cv::Rect(150, 100, 60, 40), cv::Rect(310, 230, 10, 10)}) {
      SCOPED_TRACE(box);
      cv::Mat thermal(240, 320, CV_16UC1, cv::Scalar(0));
      thermal(box).setTo(60000);
      const cv::Mat read = registration.WarpToRgb(thermal) > 0;
      const cv::Rect reading = registration.RgbBoxReading(box);
      ASSERT_GT(cv::countNonZero(read), 0);
      EXPECT_EQ(cv::countNonZero(read), cv::countNonZero(read(reading)));
      // Within a few pixels of what was read: a thermal pixel is about two RGB pixels here.
      const cv::Rect tight = cv::boundingRect(read);
      EXPECT_LE(reading.width, tight.width + 8);
      EXPECT_LE(reading.height, tight.height + 8);
    }
    EXPECT_TRUE(registration.RgbBoxReading({}).empty());
  }
  cal.thermal_to_rgb = cv::Matx33d(1, 0, 0, 0, 1, 0, -0.01, 0, 1);  // the horizon at x = 100
  EXPECT_EQ(Registration(cal).RgbBoxReading({90, 10, 20, 20}), cv::Rect(0, 0, 640, 480));
}

// The warp reads a file's mapping as OpenCV's warps did: an affine model by its first two rows
// (whatever its third says), a homography up to its scale, of either sign.
TEST(Registration, ReadsAnAffineByItsRowsAndAHomographyUpToItsScale) {
  ThermalCalibration cal;
  cal.rgb_size = {320, 240};
  cal.thermal_size = {320, 240};
  cv::Mat thermal(240, 320, CV_16UC1);
  cv::randu(thermal, 1000, 60000);
  cal.model = MappingModel::kAffine;
  cal.thermal_to_rgb = cv::Matx33d(1.1, 0.05, -8.0, -0.02, 0.95, 6.0, 0, 0, 1);
  const cv::Mat affine = Registration(cal).WarpToRgb(thermal);
  cal.thermal_to_rgb(2, 0) = 1e-3;  // a third row the affine model does not read
  cal.thermal_to_rgb(2, 2) = 2.0;
  EXPECT_EQ(cv::norm(Registration(cal).WarpToRgb(thermal), affine, cv::NORM_INF), 0.0);
  cal.model = MappingModel::kHomography;
  cal.thermal_to_rgb = cv::Matx33d(1.1, 0.05, -8.0, -0.02, 0.95, 6.0, 1e-4, -2e-4, 1.0);
  const Registration plain(cal);
  const cv::Mat homography = plain.WarpToRgb(thermal);
  EXPECT_GT(cv::countNonZero(homography), 320 * 240 / 2);
  cal.thermal_to_rgb = -2.0 * cal.thermal_to_rgb;
  const Registration negative(cal);
  EXPECT_LE(cv::norm(negative.WarpToRgb(thermal), homography, cv::NORM_INF), 1.0);
  EXPECT_EQ(negative.RgbBoxReading({100, 80, 20, 20}), plain.RgbBoxReading({100, 80, 20, 20}));
}

}  // namespace
}  // namespace decant::calibration
