// Recording simulated pours and datasets to disk (the dataset format), and the heated
// checkerboard scene for calibration.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "decant/geometry/container.h"
#include "decant/sim/config.h"

namespace decant::sim {

struct RecordOptions {
  SimConfig config;
  std::optional<geometry::Container> target;  // required
  std::optional<geometry::Container> source;  // required
  double initial_ml = 350.0;
  double target_ml = 150.0;
  double seconds = 25.0;
  std::uint64_t seed = 0;
  std::string policy = "scripted";
  std::filesystem::path out;
  bool overwrite = false;
  int png_compression = 1;
  // Called after each frame with (frames done, frames in all).
  std::function<void(int, int)> progress;

  void Validate() const;
};

struct RecordResult {
  int frames = 0;
  double final_target_ml = 0.0;
  double spilled_ml = 0.0;
  double final_source_ml = 0.0;
  double seconds_wall = 0.0;
  double render_seconds = 0.0;  // time spent rendering and simulating (not writing)
};

RecordResult RecordSequence(const RecordOptions& options);

struct DatasetOptions {
  SimConfig config;
  int sequences = 6;
  std::uint64_t seed = 0;
  double seconds = 25.0;
  std::filesystem::path out;
  std::filesystem::path resources;  // where containers/ lives
  bool overwrite = false;
  std::function<void(int, int)> progress;  // (sequences done, sequences in all)
};

// The paper's distribution: the three target containers in turn, initial 300/350/400 ml, a
// target from 100..300 ml at least 100 ml below the initial volume, scripted randomised pours.
// Writes DIR/seq_NNNN/ and DIR/dataset.json (an index). Returns the number of frames written.
int MakeDataset(const DatasetOptions& options);

struct CalibrationOptions {
  SimConfig config;
  int views = 12;
  std::uint64_t seed = 0;
  std::filesystem::path out;
};

// RGB and thermal images of the heated checkerboard at random poses near the pour:
// DIR/rgb/NNNN.png, DIR/thermal/NNNN.png, and DIR/true_mapping.yaml (OpenCV FileStorage) with the
// true thermal-to-RGB homography for the plane the boards lie near, the cameras, the board, and the
// RGB pixel box of the table area around the target.
void RenderCalibrationViews(const CalibrationOptions& options);

}  // namespace decant::sim
