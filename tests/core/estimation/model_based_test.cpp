#include "decant/estimation/model_based.h"

#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/perception/thermal_labels.h"
#include "decant/sim/world.h"
#include "support/test_support.h"

namespace decant::estimation {
namespace {

// A mug holding a known amount, its true liquid mask, and an observer at its true pose.
struct Poured {
  std::unique_ptr<sim::World> world;
  sensors::Frame frame;
};

Poured PourInto(const std::string& target, double until_ml) {
  Poured p;
  p.world = std::make_unique<sim::World>(sim::SimConfig{}, testing::BuiltinContainer(target),
                                         testing::BuiltinContainer("source_cup"), 380.0, 21);
  while (p.world->truth().target_ml < until_ml && p.world->frame_index() < 1500) {
    p.world->Advance(p.world->tilt_rad() < 1.45 ? 1.0 : 0.0);
  }
  for (int k = 0; k < 120; ++k)
    p.world->Advance(-std::clamp(5.0 * p.world->tilt_rad(), 0.0, 2.0));
  p.frame = p.world->Capture();
  return p;
}

TEST(ModelBasedObserver, PeaksAtTheTrueVolumeOnTrueLabels) {
  for (const char* target : {"tan_mug", "small_bowl"}) {
    SCOPED_TRACE(target);
    const Poured p = PourInto(target, 150.0);
    const double truth = p.world->truth().target_ml;
    const VolumeBins bins{0.0, 400.0, 80};
    const ModelBasedObserver observer(p.world->target(), p.world->rig().X_WR(),
                                      p.world->rig().rgb_camera(), bins);
    EXPECT_GT(observer.inner_pixels(), 1000);
    const auto ll = observer.LogLikelihood(p.frame.truth_mask);
    const int best = static_cast<int>(std::max_element(ll.begin(), ll.end()) - ll.begin());
    EXPECT_NEAR(bins.centre_ml(best), truth, 2.0 * bins.width_ml());
    // The expected mask at that bin is the true mask.
    EXPECT_GE(perception::MaskIoU(observer.ExpectedMask(best), p.frame.truth_mask), 0.9);
    // Soft labels of exactly 0 and 1 say the same as hard ones.
    cv::Mat soft;
    p.frame.truth_mask.convertTo(soft, CV_32F, 1.0 / 255.0);
    const auto ll_soft = observer.LogLikelihood(soft);
    for (int b = 0; b < bins.count; ++b)
      EXPECT_NEAR(ll_soft[b] - ll_soft[best], ll[b] - ll[best], 1e-6);
  }
}

// As PourInto, tilting slowly and turning back as soon as the first of `until_ml` is in: low
// fills.
Poured PourGentlyInto(const std::string& target, double until_ml) {
  Poured p;
  p.world = std::make_unique<sim::World>(sim::SimConfig{}, testing::BuiltinContainer(target),
                                         testing::BuiltinContainer("source_cup"), 380.0, 21);
  while (p.world->truth().target_ml + p.world->truth().in_flight_ml < 0.6 * until_ml &&
         p.world->frame_index() < 3000) {
    p.world->Advance(p.world->tilt_rad() < 1.2 ? 0.6 : 0.05);
  }
  for (int k = 0; k < 150; ++k)
    p.world->Advance(-std::clamp(5.0 * p.world->tilt_rad(), 0.0, 2.0));
  p.frame = p.world->Capture();
  return p;
}

// Thermal labels are registered for one plane, half way up the mug: a surface below it lands a
// few pixels up the back wall (parallax), which an observer of the RGB camera's rays reads as a
// bin more. Told the thermal camera that saw them, the observer expects the labels where they
// fall, and its best bin is within 10 ml of the truth at every fill; the RGB camera's observer
// leads. (Measured over 21 to 129 ml in the tan mug, 4 ml bins: a lead of 15.5 ml as the RGB
// camera sees it, 4.2 ml as the thermal camera did; the rest is the blur.)
TEST(ModelBasedObserver, ThermalLabelsAreExpectedWhereTheThermalCameraSawThem) {
  const VolumeBins bins{0.0, 400.0, 100};  // 4 ml: the lead in ml, not in 20 ml steps
  double thermal_lead_ml = 0.0, rgb_lead_ml = 0.0;
  for (double fill : {30.0, 50.0, 70.0, 90.0, 130.0, 200.0}) {
    SCOPED_TRACE(fill);
    const Poured p = PourGentlyInto("tan_mug", fill);
    const double truth = p.world->truth().target_ml;
    const sim::Rig& rig = p.world->rig();
    const double table_z = rig.X_WR().translation().z();
    const double rim = p.world->target().cavity().rim_height_m();
    const perception::ThermalLabeller labeller(rig.rgb_camera(), rig.thermal_camera(), {0.01, 0.0},
                                               "", table_z, rim, p.world->TargetRegions());
    const cv::Mat labels = labeller.Label(p.frame.thermal).mask;
    const LabelCamera thermal{rig.thermal_camera(), labeller.thermal_to_rgb()};
    const ModelBasedObserver by_thermal(p.world->target(), rig.X_WR(), rig.rgb_camera(), bins, {},
                                        &thermal);
    const ModelBasedObserver by_rgb(p.world->target(), rig.X_WR(), rig.rgb_camera(), bins);
    // Every fill here is below the labeller's plane, so the thermal camera's view of a bin's
    // surface lands further up the back wall: more expected pixels than along the RGB rays.
    EXPECT_GT(cv::countNonZero(by_thermal.ExpectedMask(bins.BinOf(truth))),
              cv::countNonZero(by_rgb.ExpectedMask(bins.BinOf(truth))));
    auto best = [&](const ModelBasedObserver& o) {
      const auto ll = o.LogLikelihood(labels);
      return static_cast<int>(std::max_element(ll.begin(), ll.end()) - ll.begin());
    };
    const double thermal_ml = bins.centre_ml(best(by_thermal)) - truth;
    const double rgb_ml = bins.centre_ml(best(by_rgb)) - truth;
    std::printf(
        "[ parallax ] %.1f ml: led by %+.1f ml as the thermal camera saw it, %+.1f ml as "
        "the RGB camera\n",
        truth, thermal_ml, rgb_ml);
    EXPECT_LT(std::abs(thermal_ml), 10.0) << "truth " << truth << " ml";
    thermal_lead_ml += thermal_ml / 6.0;
    rgb_lead_ml += rgb_ml / 6.0;
    // Where the thermal observer expects liquid at the true bin is where the labels are.
    EXPECT_GE(perception::MaskIoU(by_thermal.ExpectedMask(bins.BinOf(truth)),
                                  labels & (p.world->TargetRegions() == 255)),
              0.85);
  }
  std::printf("[ parallax ] mean lead %+.1f ml (thermal camera), %+.1f ml (RGB camera)\n",
              thermal_lead_ml, rgb_lead_ml);
  EXPECT_LT(std::abs(thermal_lead_ml), 6.0);
  EXPECT_GT(rgb_lead_ml, thermal_lead_ml + 8.0);
}

TEST(ModelBasedObserver, ExpectedMasksGrowWithVolumeAndBadLabelsAreRefused) {
  const Poured p = PourInto("redgray_mug", 10.0);
  const VolumeBins bins;
  const ModelBasedObserver observer(p.world->target(), p.world->rig().X_WR(),
                                    p.world->rig().rgb_camera(), bins);
  int last = -1;
  for (int b = 0; b < bins.count; ++b) {
    const int n = cv::countNonZero(observer.ExpectedMask(b));
    EXPECT_GE(n, last);
    last = n;
  }
  EXPECT_THROW_WITH(observer.LogLikelihood(cv::Mat(10, 10, CV_8UC1)), InputError, "10x10");
  EXPECT_THROW_WITH(observer.LogLikelihood(cv::Mat(480, 640, CV_16UC1)), InputError,
                    "8-bit or float");
  cv::Mat nan(480, 640, CV_32FC1, cv::Scalar(std::nan("")));
  for (double v : observer.LogLikelihood(nan))
    EXPECT_EQ(v, 0.0);  // no information
  ObservationTable bad;
  bad.liquid_given_liquid = 1.0;
  EXPECT_THROW_WITH(ModelBasedObserver(p.world->target(), p.world->rig().X_WR(),
                                       p.world->rig().rgb_camera(), bins, bad),
                    InputError, "(0, 1)");
}

// A label a pixel too wide all round (what the thermal labels are: blur, coarse pixels) reads as a
// fuller container under the paper's table; scored apart as an edge, it reads the truth again.
TEST(ModelBasedObserver, ALabelThatBleedsAPixelReadsHighUnlessItsEdgeIsScoredApart) {
  const Poured p = PourInto("tan_mug", 140.0);
  const double truth = p.world->truth().target_ml;
  cv::Mat wide;
  cv::dilate(p.frame.truth_mask, wide, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  const VolumeBins bins{0.0, 400.0, 80};  // 5 ml
  auto best = [&](const ObservationTable& table, const cv::Mat& labels) {
    const ModelBasedObserver observer(p.world->target(), p.world->rig().X_WR(),
                                      p.world->rig().rgb_camera(), bins, table);
    const auto ll = observer.LogLikelihood(labels);
    return bins.centre_ml(static_cast<int>(std::max_element(ll.begin(), ll.end()) - ll.begin()));
  };
  const ObservationTable paper;
  ObservationTable edge;
  edge.edge_px = 1;
  edge.liquid_given_edge = 0.8;
  EXPECT_LT(std::abs(best(paper, p.frame.truth_mask) - truth), 5.0) << "truth " << truth;
  EXPECT_GT(best(paper, wide) - truth, 5.0) << "truth " << truth;
  EXPECT_LT(std::abs(best(edge, wide) - truth), 5.0) << "truth " << truth;
  // On sharp labels the edge class expects a bleed that is not there, and reads a little low.
  EXPECT_LT(std::abs(best(edge, p.frame.truth_mask) - truth), 10.0) << "truth " << truth;

  // The rates a table is fitted to: counted at the true volume's bin, class by class.
  const VolumeBins fine{0.0, 400.0, 400};
  const ModelBasedObserver observer(p.world->target(), p.world->rig().X_WR(),
                                    p.world->rig().rgb_camera(), fine, edge);
  LabelRates sharp, bled;
  observer.CountLabels(p.frame.truth_mask, fine.BinOf(truth), sharp);
  observer.CountLabels(wide, fine.BinOf(truth), bled);
  EXPECT_EQ(sharp.frames, 1);
  EXPECT_DOUBLE_EQ(sharp.pixels[0] + sharp.pixels[1] + sharp.pixels[2], observer.inner_pixels());
  EXPECT_GT(sharp.pixels[1], 50.0);  // a ring round the surface
  const ObservationTable fitted_sharp = sharp.Table(1, "test");
  const ObservationTable fitted_bled = bled.Table(1, "test");
  EXPECT_GT(fitted_sharp.liquid_given_liquid, 0.9);
  EXPECT_LT(fitted_sharp.liquid_given_edge, 0.3);
  EXPECT_GT(fitted_bled.liquid_given_edge, 0.6);
  EXPECT_LT(fitted_bled.liquid_given_not, 0.05);
  EXPECT_EQ(fitted_bled.provenance, "test");
}

TEST(ObservationTable, RoundTripsThroughItsFileAndRefusesBadOnes) {
  testing::TempDir tmp;
  ObservationTable t;
  t.liquid_given_liquid = 0.93;
  t.liquid_given_not = 0.04;
  t.edge_px = 2;
  t.liquid_given_edge = 0.61;
  t.provenance = "fitted to 3 frames";
  t.Save(tmp / "t.json");
  const ObservationTable back = ObservationTable::Load(tmp / "t.json");
  EXPECT_DOUBLE_EQ(back.liquid_given_liquid, 0.93);
  EXPECT_DOUBLE_EQ(back.liquid_given_not, 0.04);
  EXPECT_EQ(back.edge_px, 2);
  EXPECT_DOUBLE_EQ(back.liquid_given_edge, 0.61);
  EXPECT_EQ(back.provenance, "fitted to 3 frames");
  auto write = [&](const std::string& text) {
    std::ofstream(tmp / "bad.json") << text;
    return tmp / "bad.json";
  };
  EXPECT_THROW_WITH(ObservationTable::Load(tmp / "none.json"), InputError, "cannot open");
  EXPECT_THROW_WITH(ObservationTable::Load(write("{")), InputError, "not valid JSON");
  nlohmann::json j = t.ToJson();
  j["liquid_given_edge"] = 1.5;
  EXPECT_THROW_WITH(ObservationTable::Load(write(j.dump())), InputError, "(0, 1)");
  j = t.ToJson();
  j["edge_px"] = 40;
  EXPECT_THROW_WITH(ObservationTable::Load(write(j.dump())), InputError, "edge_px");
  j = t.ToJson();
  j["format_version"] = 2;
  EXPECT_THROW_WITH(ObservationTable::Load(write(j.dump())), InputError, "format_version");
  j = t.ToJson();
  j.erase("liquid_given_not");
  EXPECT_THROW_WITH(ObservationTable::Load(write(j.dump())), InputError, "liquid_given_not");
  LabelRates none;
  EXPECT_THROW_WITH(none.Table(1, "x"), InputError, "no not liquid pixels");
}

}  // namespace
}  // namespace decant::estimation
