// The paper's model-free observation (section IV-B): a volume network gives P(v~ = k) over its
// classes, and the HMM takes P(v~ | v) = sum_k P(v | v~ = k) P(v~ = k) in place of P(z | v), with
// P(v | v~ = k) inferred from data: counts of the network's class against the reference volume's
// (learning::VolumeNet::confusion), each row normalised.
#pragma once

#include <vector>

#include "decant/estimation/hmm.h"

namespace decant::estimation {

class ModelFreeObserver {
 public:
  // `confusion[k][j]`: how often (softly) the network said class k when the reference volume was
  // in class j, both over [0, max_ml) in confusion.size() classes; each row also gets
  // `self_weight` frames' worth of its own class, so a class the data never showed trusts the
  // network, and every bin keeps `floor` of the mass, so one confident mistake cannot zero the
  // posterior. An empty `confusion` trusts the network outright. Throws InputError for a matrix
  // that is not square, negative or not finite.
  ModelFreeObserver(const std::vector<std::vector<double>>& confusion, double max_ml,
                    const VolumeBins& bins, double self_weight = 1.0, double floor = 1e-3);

  // log P(v~ | v = b) per bin from the network's class probabilities. A distribution of the wrong
  // length, or with a NaN, gives NaN throughout (the filter then skips the frame).
  std::vector<double> LogLikelihood(const std::vector<double>& class_probability) const;

  const VolumeBins& bins() const { return bins_; }
  int classes() const { return classes_; }
  // P(v in bin b | v~ = k), classes() x bins().count, row-major.
  const std::vector<double>& bin_given_class() const { return p_; }

 private:
  VolumeBins bins_;
  int classes_ = 0;
  std::vector<double> p_;
};

}  // namespace decant::estimation
