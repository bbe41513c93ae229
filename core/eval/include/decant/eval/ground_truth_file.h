// groundtruth.csv, the Viterbi ground truth `decant-cli groundtruth` writes beside a sequence:
// what training and evaluation take as the volume in each frame. Needs no network (the fuzz
// targets link it alone).
#pragma once

#include <filesystem>
#include <vector>

namespace decant::eval {

// groundtruth.csv's volume_ml column, one per frame; throws InputError naming the file when it
// is missing or a row has no volume.
std::vector<double> ReadGroundTruthVolumes(const std::filesystem::path& sequence);

}  // namespace decant::eval
