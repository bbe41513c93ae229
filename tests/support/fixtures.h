// Sequences for tests, in one line: a simulated pour recorded, or a tiny synthetic one.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "decant/sensors/frame.h"

namespace decant::testing {

// Records `seconds` of the simulator's scripted pour of `initial_ml` from the source cup into the
// built-in `target`, to `dir`; returns the ml that reached the target.
double RecordPour(const std::filesystem::path& dir, const std::string& target, double initial_ml,
                  double seconds, std::uint64_t seed);

struct TinySequence {
  std::string container = "tan_mug";
  std::string source = "sim";
  double initial_ml = 0.0;
  double target_ml = 0.0;
  int frames = 3;
  std::optional<double> last_scale_ml;  // a scale reading on the last frame
  double wrist_rad_per_frame = 0.0;     // frame i's wrist angle is i times this
  // Frame i's simulated truth, when given (it then needs one for every frame).
  std::vector<sensors::FrameTruth> truth;
};

// Black 32 x 24 frames, and labels/ with a (4 + i) x 3 px rectangle at (5, 5) on frame i.
std::filesystem::path WriteTinySequence(const std::filesystem::path& dir,
                                        const TinySequence& s = {});

}  // namespace decant::testing
