// The model-free observation (the paper's section IV-B): a volume network gives P(v~ = k) over its
// classes, and the HMM takes P(v~ | v) in place of P(z | v), from counts of the network's class
// against the reference volume's on held-out data (learning::VolumeNet::confusion).
//
// The paper writes P(v~ | v) = sum_k P(v | v~ = k) P(v~ = k), the counts normalised per network
// class (kPaper). That is a posterior over v, so it carries the data's base rate: about a third
// of a recorded pour is the empty target before the stream arrives, so every class the network
// gives an empty target pulls towards 0 ml, and a filter that may only rise a bin or two a frame
// stays at 0 ml through a whole pour. kLikelihood (the default) normalises per volume instead:
// P(v~ | v) = sum_k P(v~ = k | v) P(v~ = k), the expected likelihood of the network's reading,
// which leaves the prior to the filter.
#pragma once

#include <vector>

#include "decant/estimation/hmm.h"

namespace decant::estimation {

class ModelFreeObserver {
 public:
  enum class Form { kLikelihood, kPaper };
  // `confusion[k][j]`: how often (softly) the network said class k when the reference volume was
  // in class j, both over [0, max_ml) in confusion.size() classes; each row also gets
  // `self_weight` frames' worth of its own class, so a class the data never showed trusts the
  // network, and every bin keeps `floor` of the mass, so one confident mistake cannot zero the
  // posterior. An empty `confusion` trusts the network outright. Throws InputError for a matrix
  // that is not square, negative or not finite.
  ModelFreeObserver(const std::vector<std::vector<double>>& confusion, double max_ml,
                    const VolumeBins& bins, Form form = Form::kLikelihood, double self_weight = 1.0,
                    double floor = 1e-3);

  // log P(v~ | v = b) per bin from the network's class probabilities. A distribution of the wrong
  // length, or with a NaN, gives NaN throughout (the filter then skips the frame).
  std::vector<double> LogLikelihood(const std::vector<double>& class_probability) const;

  const VolumeBins& bins() const { return bins_; }
  int classes() const { return classes_; }
  // The table the reading is scored with, classes() x bins().count, row-major: kLikelihood
  // P(v~ = k | v in bin b) (each column sums to 1), kPaper P(v in bin b | v~ = k) (each row).
  const std::vector<double>& table() const { return p_; }
  Form form() const { return form_; }

 private:
  VolumeBins bins_;
  Form form_;
  int classes_ = 0;
  std::vector<double> p_;
};

}  // namespace decant::estimation
