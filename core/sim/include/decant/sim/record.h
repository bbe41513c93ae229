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
  // The pour the policy plans (0: `seconds`); the recording stops at `seconds`, so that the first
  // frames of a longer pour can be recorded alone, the same frames as the whole pour's.
  double pour_seconds = 0.0;
  std::uint64_t seed = 0;
  std::string policy = "scripted";
  std::filesystem::path out;
  bool overwrite = false;
  int png_compression = -1;  // see dataset::WriterOptions
  // Store the rgb, depth and thermal images with their sensor noise, as a real rig's recording
  // is, instead of noise-free with the noise named in meta.json (the reader adds it back: both
  // read the same). Noisy PNGs are about 5 times the size and 3 times the time to write.
  bool store_noise = false;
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
  std::uintmax_t bytes = 0;     // the sequence's size on disk (its files' sizes)
};

RecordResult RecordSequence(const RecordOptions& options);

// What a dataset is made of, written into its dataset.json so that anyone can redo it.
//   "mixed" (the default): the three built-in targets in turn, initial 300/350/400 ml, a target
//     of 100..300 ml in steps of 50 at least 100 ml below the initial volume.
//   "paper": the paper's dataset (its section V-A): 279 pours of 25 s into the three targets in
//     turn, initial 300/350/400 ml, each attempting 250 ml. The paper poured with its model-based
//     thermal loop; here the scripted policy aims at 250 ml with a randomised pace and
//     stopping point, so the outcomes spread around the target as the paper's did.
// Both split the sequences 75/25 into train and test, at random (from the seed), by sequence.
struct DatasetOptions {
  SimConfig config;
  std::string preset = "mixed";  // "mixed" or "paper"
  int sequences = 6;             // the paper preset: 279 unless set
  std::uint64_t seed = 0;
  double seconds = 25.0;
  double test_fraction = 0.25;
  int jobs = 2;  // sequences made at once: one per core
  std::filesystem::path out;
  std::filesystem::path resources;  // where containers/ lives
  // Replace an existing dataset. Without it, a dataset of the same recipe is resumed: every
  // finished sequence is kept and the unfinished one made again; another recipe is refused.
  bool overwrite = false;
  // Called after each frame with (frames done, frames in all, the sequence being made).
  std::function<void(long long, long long, int)> progress;

  void Validate() const;
};

struct DatasetResult {
  int sequences = 0;
  int resumed = 0;  // sequences kept from an earlier, interrupted run
  long long frames = 0;
  std::uintmax_t bytes = 0;
  double seconds_wall = 0.0;
};

// Writes DIR/seq_NNNN/ and DIR/dataset.json (the recipe, the split and an index of the finished
// sequences, rewritten atomically after each).
DatasetResult MakeDataset(const DatasetOptions& options);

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
