#include "decant/estimation/outflow.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::estimation {
namespace {

// A source cup like the simulator's, in round numbers.
OutflowModel Known() {
  OutflowModel m;
  m.lip_rad = 1.53;
  m.lip_rad_per_100ml = -0.05;
  m.gain_ml_s = 2000.0;
  m.exponent = 1.3;
  m.lag_s = 0.25;
  return m;
}

// A pour's wrist: up to 75 degrees in 2.5 s, then on at `rate` rad/s to `top`, held, and back.
std::vector<double> Wrist(double rate, double top, int frames = 450) {
  std::vector<double> w;
  double a = 0.0;
  for (int t = 0; t < frames; ++t) {
    const double s = t / 30.0;
    if (s < 2.5)
      a = 1.309 * s / 2.5;
    else if (s < 11.0)
      a = std::min(top, a + rate / 30.0);
    else
      a = std::max(0.0, a - 1.0 / 30.0);
    w.push_back(a);
  }
  return w;
}

TEST(Outflow, AModelPoursOnlyPastItsLipAndEmptiesTheSourceNoFurther) {
  const OutflowModel m = Known();
  EXPECT_EQ(m.FlowMlS(1.3, 400.0), 0.0);  // the lip at 1.53 - 0.2 = 1.33 rad
  EXPECT_GT(m.FlowMlS(1.4, 400.0), 0.0);
  EXPECT_EQ(m.FlowMlS(1.4, 100.0), 0.0);  // less left: the lip is further over
  EXPECT_GT(m.FlowMlS(1.5, 400.0), m.FlowMlS(1.45, 400.0));
  // Tilted far past the lip for the whole pour, it pours everything and not a drop more.
  const std::vector<double> v = m.Predict(300.0, 30.0, std::vector<double>(300, 2.5));
  EXPECT_NEAR(v.back(), 300.0, 1e-9);
  for (std::size_t t = 1; t < v.size(); ++t)
    ASSERT_GE(v[t], v[t - 1]);
  // Nothing arrives before the lag.
  EXPECT_EQ(v[static_cast<std::size_t>(0.25 * 30.0) - 1], 0.0);
}

// The fit finds the model that made the pours: its prediction of a pour it never saw agrees.
TEST(Outflow, TheFitRecoversTheModelThatPouredFromItsPours) {
  const OutflowModel truth = Known();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> rate(0.01, 0.05), top(1.4, 1.7), noise(-2.0, 2.0);
  std::vector<OutflowSeries> pours;
  for (int i = 0; i < 12; ++i) {
    OutflowSeries p;
    p.initial_ml = 300.0 + 50.0 * (i % 3);
    p.wrist_rad = Wrist(rate(rng), top(rng));
    p.target_ml = truth.Predict(p.initial_ml, 30.0, p.wrist_rad);
    for (double& v : p.target_ml)
      v += noise(rng);  // a reference that is not exact
    p.name = "pour " + std::to_string(i);
    pours.push_back(p);
  }
  const OutflowModel fit = FitOutflow(pours, "test");
  EXPECT_LT(fit.rmse_ml, 2.0);
  EXPECT_EQ(fit.sequences, 12);
  const std::vector<double> wrist = Wrist(0.03, 1.6);
  const std::vector<double> want = truth.Predict(350.0, 30.0, wrist);
  const std::vector<double> got = fit.Predict(350.0, 30.0, wrist);
  ASSERT_GT(want.back(), 100.0);
  for (std::size_t t = 0; t < want.size(); t += 10)
    EXPECT_NEAR(got[t], want[t], 3.0) << "frame " << t;
  EXPECT_NEAR(fit.lip_rad, truth.lip_rad, 0.05);
  EXPECT_NEAR(fit.lip_rad_per_100ml, truth.lip_rad_per_100ml, 0.02);
}

TEST(Outflow, AFitIsRefusedWhatItCannotFitWithTheReason) {
  EXPECT_THROW_WITH(FitOutflow({}, "t"), InputError, "no pours");
  OutflowSeries p;
  p.initial_ml = 300.0;
  p.wrist_rad = {0.0, 0.1};
  p.target_ml = {0.0};
  p.name = "short";
  EXPECT_THROW_WITH(FitOutflow({p}, "t"), InputError, "short", "2 wrist angles but 1");
  p.target_ml = {0.0, 0.0};
  EXPECT_THROW_WITH(FitOutflow({p}, "t"), InputError, "nothing was poured");
}

TEST(Outflow, AModelRoundTripsThroughItsFileAndABadOneIsRefusedByName) {
  testing::TempDir dir;
  OutflowModel m = Known();
  m.provenance = "made by hand";
  m.Save(dir.path() / "o.json");
  const OutflowModel back = OutflowModel::Load(dir.path() / "o.json");
  EXPECT_EQ(back.lip_rad, m.lip_rad);
  EXPECT_EQ(back.gain_ml_s, m.gain_ml_s);
  EXPECT_EQ(back.lag_s, m.lag_s);
  EXPECT_EQ(back.provenance, "made by hand");
  nlohmann::json j = m.ToJson();
  j["exponent"] = -1.0;
  EXPECT_THROW_WITH(OutflowModel::FromJson(j, "o"), InputError, "exponent", "(0, 4]");
  j = m.ToJson();
  j["format_version"] = 2;
  EXPECT_THROW_WITH(OutflowModel::FromJson(j, "o"), InputError, "version 2");
  EXPECT_THROW_WITH(OutflowPrior(m, 0.0, 30.0, 0.9), InputError, "volume in the source");
}

// In the filter, with nothing observed, the volume follows the model; an observation that
// insists on an empty target holds it there against the model.
TEST(Outflow, TheFilterFollowsThePriorAndAnObservationOverridesIt) {
  const OutflowModel m = Known();
  const VolumeBins bins{0.0, 400.0, 100};
  const std::vector<double> wrist = Wrist(0.03, 1.6);
  const std::vector<double> want = m.Predict(350.0, 30.0, wrist);
  HistogramFilter followed(TransitionModel::Default(bins));
  HistogramFilter held(TransitionModel::Default(bins));
  OutflowPrior a(m, 350.0, 30.0, 0.9), b(m, 350.0, 30.0, 0.9);
  std::vector<double> empty(bins.count, -20.0);
  empty[0] = 0.0;
  const std::vector<double> nothing(bins.count, 0.0);
  for (std::size_t t = 0; t < wrist.size(); ++t) {
    const Estimate e = followed.Update(nothing, a.Step(wrist[t], bins), a.weight());
    const Estimate h = held.Update(empty, b.Step(wrist[t], bins), b.weight());
    if (t % 15 == 0) {
      // The filter's mean within the bins' diffusion of the model's volume.
      EXPECT_NEAR(e.mean_ml, want[t], 12.0) << "frame " << t;
      EXPECT_LT(h.mean_ml, 10.0) << "frame " << t;
    }
  }
  EXPECT_GT(want.back(), 150.0);
  // Weight 0 of a drift is the filter without it, bit for bit.
  HistogramFilter plain(TransitionModel::Default(bins)), zero(TransitionModel::Default(bins));
  for (int t = 0; t < 30; ++t) {
    EXPECT_EQ(plain.Update(nothing).mean_ml,
              zero.Update(nothing, std::vector<double>(bins.count, 5.0), 0.0).mean_ml);
  }
  EXPECT_THROW_WITH(zero.Update(nothing, {1.0}, 0.5), InputError, "one rise per bin");
}

// The drift moves mass without making or losing any: a fraction of a bin moves that fraction of
// the mass, a rise past the top (or an infinite one) lands in the top bin, and a NaN stays put.
TEST(Outflow, TheDriftKeepsTheMassAndTheTopBinTakesWhatRisesPastIt) {
  const VolumeBins bins{0.0, 400.0, 20};
  HistogramFilter f(TransitionModel::Default(bins));
  const std::vector<double> nothing(bins.count, 0.0);
  std::vector<double> rise(bins.count, 5.0);  // a quarter of a 20 ml bin
  f.Update(nothing, rise, 1.0);
  EXPECT_NEAR(f.posterior()[0], 0.75, 1e-12);
  EXPECT_NEAR(f.posterior()[1], 0.25, 1e-12);
  for (double huge : {1e300, std::numeric_limits<double>::infinity()}) {
    HistogramFilter g(TransitionModel::Default(bins));
    g.Update(nothing, std::vector<double>(bins.count, huge), 0.5);
    double sum = 0.0;
    for (double p : g.posterior())
      sum += p;
    EXPECT_NEAR(sum, 1.0, 1e-12);
    EXPECT_NEAR(g.posterior()[bins.count - 1], 0.5, 1e-12) << huge;
  }
  HistogramFilter h(TransitionModel::Default(bins));
  h.Update(nothing, std::vector<double>(bins.count, NAN), 1.0);
  EXPECT_EQ(h.posterior()[0], 1.0);
}

// What lands now left the lip lag_s ago: with a lag of 0.5 s, a cup tipped far over at once
// fills nothing for 15 frames, then what Predict says; a frame without a wrist reading pours none.
TEST(Outflow, ThePriorLagsAsThePredictionDoes) {
  OutflowModel m = Known();
  m.lag_s = 0.5;
  const VolumeBins bins{0.0, 400.0, 400};
  OutflowPrior prior(m, 300.0, 30.0, 1.0);
  for (int t = 0; t < 15; ++t)
    EXPECT_EQ(prior.Step(1.5, bins)[0], 0.0) << "frame " << t;
  const std::vector<double> want = m.Predict(300.0, 30.0, std::vector<double>(16, 1.5));
  ASSERT_GT(want[15] - want[14], 1.0);  // ml in the first frame that lands
  EXPECT_NEAR(prior.Step(1.5, bins)[0], want[15] - want[14], 0.05);  // its bin holds 0.5 ml
  OutflowPrior blind(Known(), 300.0, 30.0, 1.0);
  for (int t = 0; t < 12; ++t)
    blind.Step(NAN, bins);
  for (double r : blind.Step(NAN, bins))
    EXPECT_EQ(r, 0.0);
}

}  // namespace
}  // namespace decant::estimation
