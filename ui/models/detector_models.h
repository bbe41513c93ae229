// The colour detectors a user can choose: the shipped models in resources/models and those trained
// in the Dataset tab (UserModelsDir()), each a directory with a model.json of kind "detector", for
// the Pour tab's detector chooser and the Labels tab's proposals.
#pragma once

#include <QString>
#include <vector>

namespace decant::ui {

struct DetectorModel {
  QString label;  // "LSTM-CNN (detector-lstm, colour only)"
  QString arch;   // "lstm", "cnn", "mf"
  QString dir;    // the model directory
};

std::vector<DetectorModel> ShippedDetectors();

// The model-free volume networks a user can choose (kind "volume"), shipped and trained, for the
// Pour tab's estimator chooser.
struct VolumeModel {
  QString label;    // "model-free: multi-frame CNN on detections (mf-det)"
  QString variant;  // "mf-det"
  QString dir;
  QString detector;  // the detector it was trained on (learning::TrainedDetector), or empty
};
std::vector<VolumeModel> ShippedVolumeModels();

}  // namespace decant::ui
