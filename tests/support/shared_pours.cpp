#include "support/shared_pours.h"

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "decant/base/error.h"
#include "decant/eval/pipeline.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace decant::testing {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTarget = "tan_mug";
constexpr double kInitialMl = 400.0, kSeconds = 9.0;
constexpr std::uint64_t kSeed = 3;
constexpr const char* kComplete = "complete";  // written last by MakeSharedPours

double Record(const fs::path& dir, bool labelled) {
  const double poured = RecordPour(dir, kTarget, kInitialMl, kSeconds, kSeed);
  if (labelled) eval::SequenceContext(dir, BuiltinContainer(kTarget)).WriteThermalLabels();
  return poured;
}

const char* Name(bool labelled) {
  return labelled ? "pour-labelled" : "pour";
}

}  // namespace

double SharedPour(const fs::path& dir, bool labelled) {
  const char* folder = std::getenv("DECANT_SHARED_POURS");
  if (folder == nullptr) return Record(dir, labelled);
  if (!fs::exists(fs::path(folder) / kComplete)) {
    throw InputError("DECANT_SHARED_POURS names '" + std::string(folder) +
                     "', which the shared_pours fixture did not finish");
  }
  fs::copy(fs::path(folder) / Name(labelled), dir, fs::copy_options::recursive);
  // What RecordPour returns: the recording's outcome, in its meta.json.
  std::ifstream meta(dir / "meta.json");
  return nlohmann::json::parse(meta).at("producer").at("outcome").at("final_target_ml");
}

void MakeSharedPours(const fs::path& folder) {
  fs::remove_all(folder);
  fs::create_directories(folder);
  Record(folder / Name(false), false);
  fs::copy(folder / Name(false), folder / Name(true), fs::copy_options::recursive);
  eval::SequenceContext(folder / Name(true), BuiltinContainer(kTarget)).WriteThermalLabels();
  std::ofstream(folder / kComplete) << "made by decant_shared_pours\n";
}

}  // namespace decant::testing
