// The volume curves of a recorded sequence, for plotting: the simulator's truth, the ground-truth
// column, scale readings, and every estimator's output found beside it. Pure logic, no widgets.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace decant::ui {

struct VolumeSeries {
  std::vector<double> time_s;
  std::vector<double> truth_ml;                             // empty unless simulated
  std::vector<double> groundtruth_ml;                       // empty unless groundtruth.csv exists
  std::vector<std::pair<double, double>> scale_ml;          // (time, reading)
  std::map<std::string, std::vector<double>> estimates_ml;  // method -> per frame
  double max_ml() const;
};

// Throws InputError for an unreadable sequence; missing optional files are simply absent.
VolumeSeries LoadVolumeSeries(const std::filesystem::path& sequence);

}  // namespace decant::ui
