// What a folder of recorded sequences holds, one summary per sequence, for a browser or a
// listing: where it came from, what was poured into what, how far it is labelled, and what has
// been computed from it. A sequence that cannot be read is listed with the reason, not skipped.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace decant::dataset {

struct SequenceSummary {
  std::filesystem::path dir;
  std::string name;    // relative to the root that was scanned
  std::string error;   // why it could not be read; the fields below are then unset
  std::string source;  // "sim" or "robot"
  std::string container_id;
  int frames = 0;
  double duration_s = 0.0;
  double initial_ml = 0.0;
  double target_ml = 0.0;
  // In the target at the end: the last scale reading, or (simulated) the recorded truth.
  std::optional<double> final_ml;
  int thermal_labels = 0;              // frames with a labels/ PNG
  int edited_labels = 0;               // frames corrected in labels_edited/
  bool ground_truth = false;           // groundtruth.csv is there
  std::vector<std::string> estimates;  // estimates/*.csv, by name

  // "none", "thermal 750/750", "thermal 750/750, 12 corrected".
  std::string LabelStatus() const;
};

// Every directory under `root` (root itself included, at most `max_depth` levels down) with a
// meta.json, sorted by name. Throws InputError if `root` is not a directory.
std::vector<SequenceSummary> ScanDataset(const std::filesystem::path& root, int max_depth = 3);

}  // namespace decant::dataset
