// Recording a simulated pour for a test, in one line.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace decant::testing {

// Records `seconds` of the simulator's scripted pour of `initial_ml` from the source cup into the
// built-in `target`, to `dir`; returns the ml that reached the target.
double RecordPour(const std::filesystem::path& dir, const std::string& target, double initial_ml,
                  double seconds, std::uint64_t seed);

}  // namespace decant::testing
