#include "decant/estimation/model_based.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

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

}  // namespace
}  // namespace decant::estimation
