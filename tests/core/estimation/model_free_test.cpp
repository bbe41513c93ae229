// The model-free observation: P(v~ | v) = sum_k P(v | v~ = k) P(v~ = k), with P(v | v~ = k) from
// the network's confusion on held-out data.
#include "decant/estimation/model_free.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::estimation {
namespace {

constexpr int kClasses = 100;  // 4 ml each over 0-400 ml

std::vector<std::vector<double>> Confusion(int shift_classes) {
  std::vector<std::vector<double>> c(kClasses, std::vector<double>(kClasses, 0.0));
  for (int k = 0; k < kClasses; ++k)
    c[k][std::clamp(k + shift_classes, 0, kClasses - 1)] = 50.0;
  return c;
}

std::vector<double> OneHot(int k) {
  std::vector<double> p(kClasses, 0.0);
  p[k] = 1.0;
  return p;
}

int Best(const std::vector<double>& ll) {
  return static_cast<int>(std::max_element(ll.begin(), ll.end()) - ll.begin());
}

TEST(ModelFreeObserver, ANetworkThatIsRightPeaksAtItsOwnBin) {
  const VolumeBins bins;  // 20 bins of 20 ml
  const ModelFreeObserver o(Confusion(0), 400.0, bins);
  // Class 37 is 148-152 ml: bin 7 (140-160 ml).
  EXPECT_EQ(Best(o.LogLikelihood(OneHot(37))), 7);
  // Columns are distributions over the network's classes: P(v~ | v).
  for (int b = 0; b < bins.count; ++b) {
    double sum = 0.0;
    for (int k = 0; k < kClasses; ++k)
      sum += o.table()[static_cast<std::size_t>(k) * bins.count + b];
    ASSERT_NEAR(sum, 1.0, 1e-12) << "bin " << b;
  }
  // The paper's form: rows are distributions over the bins, P(v | v~).
  const ModelFreeObserver paper(Confusion(0), 400.0, bins, ModelFreeObserver::Form::kPaper);
  EXPECT_EQ(Best(paper.LogLikelihood(OneHot(37))), 7);
  for (int k = 0; k < kClasses; ++k) {
    double sum = 0.0;
    for (int b = 0; b < bins.count; ++b)
      sum += paper.table()[static_cast<std::size_t>(k) * bins.count + b];
    ASSERT_NEAR(sum, 1.0, 1e-12) << "class " << k;
  }
}

TEST(ModelFreeObserver, ANetworkThatReadsLowIsCorrectedByItsConfusion) {
  // On held-out pours the network said class k when the volume was 10 classes (40 ml) higher.
  const VolumeBins bins{0.0, 400.0, 100};
  const ModelFreeObserver o(Confusion(10), 400.0, bins);
  EXPECT_EQ(Best(o.LogLikelihood(OneHot(30))), 40);
  // A spread reading is the mixture of its classes' rows.
  std::vector<double> p(kClasses, 0.0);
  p[30] = 0.25;
  p[50] = 0.75;
  const std::vector<double> ll = o.LogLikelihood(p);
  EXPECT_EQ(Best(ll), 60);
  EXPECT_NEAR(std::exp(ll[40] - ll[60]), 1.0 / 3.0, 0.01);
}

TEST(ModelFreeObserver, AVolumeTheDataSawOftenDoesNotOutweighWhatTheNetworkReads) {
  // Held-out pours: the network right 10 times at every volume, and at the empty target (a third
  // of every pour) saying anything up to class 30.
  std::vector<std::vector<double>> c(kClasses, std::vector<double>(kClasses, 0.0));
  for (int k = 0; k < kClasses; ++k)
    c[k][k] = 10.0;
  for (int k = 0; k <= 30; ++k)
    c[k][0] += 200.0;
  const VolumeBins bins{0.0, 400.0, 100};
  // The paper's P(v | v~) reads class 25 (100 ml) as empty, its base rate; the likelihood reads
  // it as 100 ml.
  const ModelFreeObserver paper(c, 400.0, bins, ModelFreeObserver::Form::kPaper);
  EXPECT_EQ(Best(paper.LogLikelihood(OneHot(25))), 0);
  const ModelFreeObserver likelihood(c, 400.0, bins);
  EXPECT_EQ(Best(likelihood.LogLikelihood(OneHot(25))), 25);
  // ... and still reads an empty-target class as empty.
  EXPECT_EQ(Best(likelihood.LogLikelihood(OneHot(0))), 0);
}

TEST(ModelFreeObserver, NothingIsEverRuledOutAndBadReadingsAreSkipped) {
  const VolumeBins bins;
  const ModelFreeObserver o(Confusion(0), 400.0, bins);
  for (double v : o.LogLikelihood(OneHot(0)))
    EXPECT_TRUE(std::isfinite(v));
  std::vector<double> nan = OneHot(3);
  nan[5] = NAN;
  for (double v : o.LogLikelihood(nan))
    EXPECT_TRUE(std::isnan(v));
  for (double v : o.LogLikelihood(std::vector<double>(7, 1.0 / 7)))
    EXPECT_TRUE(std::isnan(v));
  // A class the held-out data never showed trusts the network's own reading.
  std::vector<std::vector<double>> sparse(kClasses, std::vector<double>(kClasses, 0.0));
  const ModelFreeObserver trusting(sparse, 400.0, bins);
  EXPECT_EQ(Best(trusting.LogLikelihood(OneHot(75))), 15);
}

TEST(ModelFreeObserver, RefusesAConfusionThatIsNotACountMatrix) {
  const VolumeBins bins;
  EXPECT_THROW_WITH(ModelFreeObserver({}, 400.0, bins), InputError, "no classes");
  EXPECT_THROW_WITH(ModelFreeObserver({{1.0, 2.0}}, 400.0, bins), InputError, "square");
  EXPECT_THROW_WITH(ModelFreeObserver({{-1.0}}, 400.0, bins), InputError, "negative");
  EXPECT_THROW_WITH(ModelFreeObserver(Confusion(0), 0.0, bins), InputError, "max_ml");
}

}  // namespace
}  // namespace decant::estimation
