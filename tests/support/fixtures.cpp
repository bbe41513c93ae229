#include "support/fixtures.h"

#include "decant/sim/record.h"
#include "support/test_support.h"

namespace decant::testing {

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
