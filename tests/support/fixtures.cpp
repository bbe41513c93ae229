#include "support/fixtures.h"

#include <cstdlib>

#include "decant/base/error.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/pipeline.h"
#include "decant/sim/record.h"
#include "support/test_support.h"

namespace decant::testing {
namespace {

namespace fs = std::filesystem;

constexpr const char* kSharedTarget = "tan_mug";
constexpr double kSharedInitialMl = 400.0, kSharedSeconds = 9.0;
constexpr std::uint64_t kSharedSeed = 3;

double RecordSharedPour(const fs::path& dir, bool labelled) {
  const double poured =
      RecordPour(dir, kSharedTarget, kSharedInitialMl, kSharedSeconds, kSharedSeed);
  if (labelled) eval::SequenceContext(dir, BuiltinContainer(kSharedTarget)).WriteThermalLabels();
  return poured;
}

const char* SharedName(bool labelled) {
  return labelled ? "pour-labelled" : "pour";
}

}  // namespace

double SharedPour(const fs::path& dir, bool labelled) {
  const char* folder = std::getenv("DECANT_SHARED_POURS");
  if (folder == nullptr || !fs::exists(fs::path(folder) / SharedName(labelled) / "meta.json"))
    return RecordSharedPour(dir, labelled);
  fs::copy(fs::path(folder) / SharedName(labelled), dir, fs::copy_options::recursive);
  const auto& last = dataset::SequenceReader(dir).records().back();
  if (!last.truth) throw InputError("shared pour '" + dir.string() + "' has no truth");
  return last.truth->target_ml;
}

void MakeSharedPours(const fs::path& folder) {
  fs::remove_all(folder);
  fs::create_directories(folder);
  RecordSharedPour(folder / SharedName(false), false);
  fs::copy(folder / SharedName(false), folder / SharedName(true), fs::copy_options::recursive);
  eval::SequenceContext(folder / SharedName(true), BuiltinContainer(kSharedTarget))
      .WriteThermalLabels();
}

double RecordPour(const std::filesystem::path& dir, const std::string& target, double initial_ml,
                  double seconds, std::uint64_t seed) {
  sim::RecordOptions r;
  r.target = BuiltinContainer(target);
  r.source = BuiltinContainer("source_cup");
  r.initial_ml = initial_ml;
  r.seconds = seconds;
  r.seed = seed;
  r.out = dir;
  return sim::RecordSequence(r).final_target_ml;
}

}  // namespace decant::testing
