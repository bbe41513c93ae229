#include "decant/eval/ground_truth_file.h"

#include <cmath>
#include <fstream>
#include <string>

#include "decant/base/error.h"

namespace decant::eval {

namespace fs = std::filesystem;

std::vector<double> ReadGroundTruthVolumes(const fs::path& sequence) {
  const fs::path path = sequence / "groundtruth.csv";
  std::ifstream in(path);
  if (!in)
    throw InputError("'" + path.string() + "': missing (run `decant-cli groundtruth` first)");
  std::vector<double> s;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    double v = NAN;
    try {
      v = std::stod(line.substr(line.rfind(',') + 1));
    } catch (const std::exception&) {
    }
    if (!std::isfinite(v))
      throw InputError("'" + path.string() + "': row '" + line +
                       "': expected a volume (ml) in its last column, volume_ml");
    s.push_back(v);
  }
  return s;
}

}  // namespace decant::eval
