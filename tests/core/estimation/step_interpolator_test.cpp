#include "decant/estimation/step_interpolator.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::estimation {
namespace {

const VolumeBins kBins{0.0, 400.0, 20};
constexpr double kFrame = 1.0 / 30.0;

// What the filter reports when its posterior sits on one bin and moves to the next over `ramp_s`
// once the truth has passed an edge: the mean goes from one centre to the next.
Estimate Stepped(double truth_ml, double since_edge_s, double ramp_s = 0.1) {
  const double w = kBins.width_ml();
  const int bin = kBins.BinOf(truth_ml);
  const double moved = std::min(since_edge_s / ramp_s, 1.0);
  Estimate e;
  e.valid = true;
  e.mean_ml = kBins.centre_ml(bin) - w * (1.0 - moved);
  if (bin == 0) e.mean_ml = kBins.centre_ml(0);
  e.median_ml = e.mean_ml;
  return e;
}

struct Errors {
  double stepped = 0.0, between = 0.0;  // mean |estimate - truth| over the pour
  double largest_between = 0.0;
};

// A pour whose truth follows `truth(t)` for `seconds`, the filter's estimate stepped from it.
Errors PourThrough(const std::function<double(double)>& truth, double seconds,
                   StepInterpolator* steps) {
  Errors e;
  int n = 0;
  double last_edge_s = 0.0;
  int last_bin = 0;
  for (double t = 0.0; t <= seconds; t += kFrame) {
    const double v = truth(t);
    const int bin = kBins.BinOf(v);
    if (bin != last_bin) last_edge_s = t;
    last_bin = bin;
    const Estimate est = Stepped(v, t - last_edge_s);
    steps->Observe(t, est);
    const double between = steps->At(t, 0.0);
    if (t > 4.0) {  // once a few edges have been crossed
      e.stepped += std::abs(est.mean_ml - v);
      e.between += std::abs(between - v);
      e.largest_between = std::max(e.largest_between, std::abs(between - v));
      ++n;
    }
  }
  e.stepped /= n;
  e.between /= n;
  return e;
}

TEST(StepInterpolator, ReadsASteadyPourBetweenTheSteps) {
  StepInterpolator steps(kBins);
  const Errors e = PourThrough([](double t) { return 15.0 * t; }, 16.0, &steps);
  EXPECT_GT(e.stepped, 4.0);  // a bin of 20 ml: about a quarter of it on average
  EXPECT_LT(e.between, 1.5);
  EXPECT_LT(e.largest_between, 4.0);
  EXPECT_NEAR(steps.flow_ml_s(), 15.0, 0.5);
}

TEST(StepInterpolator, FollowsAFlowThatSlows) {
  // 25 ml/s falling to 5 ml/s over 16 s: the flow comes from the latest crossings.
  StepInterpolator steps(kBins);
  const Errors e = PourThrough([](double t) { return 25.0 * t - 0.625 * t * t; }, 16.0, &steps);
  EXPECT_LT(e.between, 0.6 * e.stepped);
  EXPECT_LT(e.largest_between, kBins.width_ml());
}

TEST(StepInterpolator, NeverRunsPastTheCapWhenThePourStops) {
  StepInterpolatorOptions o;
  o.cap = 0.9;
  StepInterpolator steps(kBins, o);
  // 15 ml/s to 150 ml at 10 s, then nothing more.
  const auto truth = [](double t) { return std::min(15.0 * t, 150.0); };
  PourThrough(truth, 20.0, &steps);
  // The estimate was left on the bin 140-160, 140 crossed at 9.3 s: it runs to 140 + 0.9 * 20.
  EXPECT_NEAR(steps.At(20.0), 158.0, 1e-9);
  EXPECT_NEAR(steps.At(30.0), 158.0, 1e-9);
}

TEST(StepInterpolator, GivesTheFiltersEstimateUntilItHasAFlow) {
  StepInterpolator steps(kBins);
  EXPECT_EQ(steps.At(0.0, 7.0), 7.0);  // nothing observed yet
  Estimate e;
  e.valid = true;
  e.mean_ml = 10.0;
  steps.Observe(0.0, e);
  e.mean_ml = 30.0;  // one edge (20) crossed: no flow yet
  steps.Observe(1.0, e);
  EXPECT_EQ(steps.flow_ml_s(), 0.0);
  EXPECT_EQ(steps.At(1.5), 30.0);
  e.mean_ml = 50.0;  // 40 crossed 1 s after 20
  steps.Observe(2.0, e);
  EXPECT_NEAR(steps.flow_ml_s(), 20.0, 1e-9);
  EXPECT_NEAR(steps.At(2.25), 40.0 + 20.0 * 0.75, 1e-9);  // 40 crossed at 1.5 s
  // An invalid estimate changes nothing.
  Estimate lost;
  steps.Observe(2.3, lost);
  EXPECT_NEAR(steps.At(2.25), 55.0, 1e-9);
}

TEST(StepInterpolator, AnEstimateThatFallsBackUndoesItsCrossings) {
  StepInterpolator steps(kBins);
  Estimate e;
  e.valid = true;
  for (const auto& [t, v] :
       std::vector<std::pair<double, double>>{{0.0, 10.0}, {1.0, 30.0}, {2.0, 50.0}, {3.0, 70.0}}) {
    e.mean_ml = v;
    steps.Observe(t, e);
  }
  EXPECT_NEAR(steps.At(3.2), 60.0 + 20.0 * 0.7, 1e-9);  // 60 crossed at 2.5 s
  // Back below 60: read from 40 (crossed at 1.5 s), long since at the cap.
  e.mean_ml = 55.0;
  steps.Observe(3.3, e);
  EXPECT_NEAR(steps.At(3.4), 40.0 + 0.9 * 20.0, 1e-9);
  // Below 40 as well: one crossing is no flow, so the filter's own estimate.
  e.mean_ml = 35.0;
  steps.Observe(3.5, e);
  EXPECT_EQ(steps.At(3.6), 35.0);
  // Up again over 40, 1 s later than before: the flow is refitted to 20 and the new 40.
  e.mean_ml = 45.0;
  steps.Observe(4.0, e);
  EXPECT_NEAR(steps.flow_ml_s(), 20.0 / (3.5 + 0.5 * 5.0 / 10.0 - 0.5), 1e-9);
}

TEST(StepInterpolator, TimesEveryEdgeCrossedInOneFrameAndClampsTheFlow) {
  StepInterpolatorOptions o;
  o.max_flow_ml_s = 50.0;
  StepInterpolator steps(kBins, o);
  Estimate e;
  e.valid = true;
  e.mean_ml = 10.0;
  steps.Observe(0.0, e);
  e.mean_ml = 70.0;  // 20, 40 and 60 in one step of 1 s: at 1/6, 1/2 and 5/6 s
  steps.Observe(1.0, e);
  EXPECT_NEAR(steps.flow_ml_s(), 50.0, 1e-9);  // 60 ml/s, clamped
  EXPECT_NEAR(steps.At(1.0), 60.0 + 50.0 / 6.0, 1e-9);
  // A skipped frame (the filter's transition alone) is no evidence: it moves nothing.
  Estimate skipped = e;
  skipped.skipped = true;
  skipped.mean_ml = 95.0;
  steps.Observe(1.1, skipped);
  EXPECT_NEAR(steps.At(1.3), 60.0 + 18.0, 1e-9);  // at the cap, not past 80
}

TEST(StepInterpolator, CrossingsAtOneTimeGiveNoFlow) {
  StepInterpolator steps(kBins);
  Estimate e;
  e.valid = true;
  e.mean_ml = 10.0;
  steps.Observe(1000.0, e);
  e.mean_ml = 50.0;
  steps.Observe(1000.0, e);  // the same time: 20 and 40 crossed at once
  EXPECT_EQ(steps.flow_ml_s(), 0.0);
  EXPECT_EQ(steps.At(1000.5), 50.0);  // the filter's
  // An earlier time is taken as the last one.
  e.mean_ml = 70.0;
  steps.Observe(999.0, e);
  EXPECT_EQ(steps.flow_ml_s(), 0.0);
}

TEST(StepInterpolator, RefusesBadOptions) {
  StepInterpolatorOptions o;
  o.cap = 1.5;
  EXPECT_THROW_WITH(StepInterpolator(kBins, o), InputError, "cap");
  o = {};
  o.flow_crossings = 1;
  EXPECT_THROW_WITH(StepInterpolator(kBins, o), InputError, "flow_crossings = 1:");
  o = {};
  for (const double bad : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    o.max_flow_ml_s = bad;
    EXPECT_THROW_WITH(StepInterpolator(kBins, o), InputError, "max_flow_ml_s");
  }
  EXPECT_THROW_WITH(StepInterpolator(VolumeBins{0.0, 400.0, 0}), InputError, "count = 0");
}

}  // namespace
}  // namespace decant::estimation
