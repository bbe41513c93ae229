#include "decant/estimation/hmm.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "decant/estimation/estimator.h"
#include "support/test_support.h"

namespace decant::estimation {
namespace {

const VolumeBins kBins{0.0, 400.0, 20};

TEST(VolumeBins, CentresAndLookup) {
  EXPECT_DOUBLE_EQ(kBins.width_ml(), 20.0);
  EXPECT_DOUBLE_EQ(kBins.centre_ml(0), 10.0);
  EXPECT_EQ(kBins.BinOf(0.0), 0);
  EXPECT_EQ(kBins.BinOf(399.9), 19);
  EXPECT_EQ(kBins.BinOf(1000.0), 19);
  EXPECT_EQ(kBins.BinOf(-5.0), 0);
  EXPECT_THROW_WITH((VolumeBins{10, 5, 20}.Validate()), InputError, "min < max");
}

// The estimators' names are spelled in one place, and read back to the same choice.
TEST(EstimatorKind, NamesRoundTripAndAnUnknownOneIsRefusedWithTheChoices) {
  const std::vector<std::string> names = EstimatorKindNames();
  ASSERT_EQ(names, (std::vector<std::string>{"model-based-thermal", "model-based-detector",
                                             "model-free"}));
  for (const std::string& n : names)
    EXPECT_EQ(ToString(EstimatorKindFromString(n)), n);
  EXPECT_TRUE(IsModelBased(EstimatorKind::kModelBasedDetector));
  EXPECT_FALSE(IsModelBased(EstimatorKind::kModelFree));
  EXPECT_THROW_WITH(EstimatorKindFromString("model-based"), InputError, "estimator 'model-based'",
                    "model-based-thermal, model-based-detector or model-free");
}

TEST(Summarise, MedianOfKnownHistograms) {
  std::vector<double> uniform(20, 1.0);
  const Estimate u = Summarise(kBins, uniform);
  EXPECT_NEAR(u.median_ml, 200.0, 1e-9);
  EXPECT_NEAR(u.spread_ml, 100.0, 1e-9);  // quartiles at 100 and 300
  std::vector<double> delta(20, 0.0);
  delta[7] = 3.0;
  const Estimate d = Summarise(kBins, delta);
  EXPECT_NEAR(d.median_ml, 150.0, 1e-9);  // the middle of [140, 160]
  EXPECT_TRUE(d.valid);
  EXPECT_FALSE(Summarise(kBins, std::vector<double>(20, 0.0)).valid);
}

// Oracle: the same forward filter written plainly, in probabilities rather than logs.
std::vector<double> PlainForward(const TransitionModel& T, std::vector<double> p,
                                 const std::vector<double>& lik) {
  std::vector<double> prior(p.size(), 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = 0; j < p.size(); ++j)
      prior[j] += T(int(i), int(j)) * p[i];
  }
  double sum = 0.0;
  for (std::size_t j = 0; j < p.size(); ++j)
    sum += prior[j] *= lik[j];
  for (double& v : prior)
    v /= sum;
  return prior;
}

TEST(HistogramFilter, MatchesThePaperEquationComputedPlainly) {
  const TransitionModel T = TransitionModel::Default(kBins);
  HistogramFilter filter(T);
  std::vector<double> plain = filter.posterior();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  for (int t = 0; t < 50; ++t) {
    std::vector<double> lik(20), ll(20);
    for (int b = 0; b < 20; ++b) {
      lik[b] = u(rng) * (b == t / 3 ? 5.0 : 1.0);
      ll[b] = std::log(lik[b]);
    }
    filter.Update(ll);
    plain = PlainForward(T, plain, lik);
    for (int b = 0; b < 20; ++b)
      ASSERT_NEAR(filter.posterior()[b], plain[b], 1e-12) << t;
  }
}

TEST(HistogramFilter, BadFramesAreSkippedAndNeverCorruptThePosterior) {
  HistogramFilter filter(TransitionModel::Default(kBins));
  std::vector<double> ll(20, -1000.0);
  ll[5] = 0.0;
  for (int i = 0; i < 30; ++i)
    filter.Update(ll);
  const Estimate before = Summarise(kBins, filter.posterior());
  for (const auto& bad : {std::vector<double>(20, std::nan("")), std::vector<double>(20, -INFINITY),
                          std::vector<double>{}, std::vector<double>(3, 0.0)}) {
    const Estimate e = filter.Update(bad);
    EXPECT_TRUE(e.skipped);
    EXPECT_TRUE(e.valid);
    for (double p : filter.posterior())
      ASSERT_TRUE(std::isfinite(p));
  }
  // Four skipped frames only predicted forward: the estimate moved at most a little.
  EXPECT_NEAR(Summarise(kBins, filter.posterior()).median_ml, before.median_ml, 20.0);
  EXPECT_FALSE(filter.Update(ll).skipped);
  // A likelihood of 1e4 pixels' worth, far beyond double range outside log space.
  std::vector<double> huge(20, -1e6);
  huge[6] = 0.0;
  const Estimate e = filter.Update(huge);
  EXPECT_FALSE(e.skipped);
  EXPECT_NEAR(e.median_ml, 130.0, 1e-6);
}

TEST(Viterbi, MatchesBruteForceOnASmallProblem) {
  const VolumeBins bins{0.0, 30.0, 3};
  const TransitionModel T = TransitionModel::Default(bins, 5.0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 0.0);
  std::vector<std::vector<double>> ll(5, std::vector<double>(3));
  for (auto& f : ll) {
    for (double& v : f)
      v = u(rng);
  }
  const ViterbiResult r = Viterbi(T, ll);
  // Every path, scored from the empty-target prior through the transition.
  double best = -INFINITY;
  std::vector<int> arg;
  for (int code = 0; code < 243; ++code) {
    std::vector<int> path;
    for (int t = 0, c = code; t < 5; ++t, c /= 3)
      path.push_back(c % 3);
    double s = std::log(T(0, path[0])) + ll[0][path[0]];
    for (int t = 1; t < 5; ++t)
      s += std::log(T(path[t - 1], path[t])) + ll[t][path[t]];
    if (s > best) {
      best = s;
      arg = path;
    }
  }
  EXPECT_EQ(r.bins, arg);
}

TEST(Viterbi, RecoversAPourThroughNoise) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 3.0);
  std::vector<int> truth;
  std::vector<std::vector<double>> ll;
  for (int t = 0; t < 300; ++t) {
    const int b = std::min(15, t / 15);
    truth.push_back(b);
    std::vector<double> f(20);
    for (int k = 0; k < 20; ++k)
      f[k] = -4.0 * std::abs(k - b) + noise(rng);
    ll.push_back(f);
  }
  ll[100] = std::vector<double>(20, std::nan(""));  // a lost frame
  const ViterbiResult r = Viterbi(TransitionModel::Default(kBins), ll);
  EXPECT_EQ(r.skipped_frames, 1);
  // At most about one frame off at each of the 15 steps, and never more than a bin.
  int wrong = 0;
  for (int t = 0; t < 300; ++t) {
    wrong += r.bins[t] != truth[t];
    EXPECT_LE(std::abs(r.bins[t] - truth[t]), 1) << t;
  }
  EXPECT_LE(wrong, 20);
}

TEST(TransitionModel, LearnsCountsAndRoundTrips) {
  std::vector<std::vector<double>> series{{0, 0, 5, 25, 45, 45, 45}, {0, 10, 30, 30}};
  const TransitionModel T = TransitionModel::Learn(kBins, series, 0.5, "test series");
  for (int i = 0; i < 20; ++i) {
    double sum = 0.0;
    for (int j = 0; j < 20; ++j)
      sum += T(i, j);
    ASSERT_NEAR(sum, 1.0, 1e-12);
  }
  EXPECT_GT(T(0, 1), T(0, 3));  // seen moves outweigh smoothing alone
  EXPECT_EQ(T(0, 10), 0.0);     // impossible jumps get nothing
  EXPECT_NE(T.provenance().find("test series"), std::string::npos);
  testing::TempDir dir;
  T.Save(dir / "t.json");
  const TransitionModel back = TransitionModel::Load(dir / "t.json");
  EXPECT_DOUBLE_EQ(back(2, 3), T(2, 3));
  testing::WriteText(
      dir / "bad.json",
      R"({"format_version":1,"bins":{"min_ml":0,"max_ml":400,"count":20},"p":[1,2]})");
  EXPECT_THROW_WITH(TransitionModel::Load(dir / "bad.json"), InputError, "bad.json", "'p'");
  EXPECT_THROW_WITH(TransitionModel::Learn(kBins, {}, 1.0, "none"), InputError, "no volume series");
}

}  // namespace
}  // namespace decant::estimation
