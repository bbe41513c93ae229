#include "decant/eval/pour_budget.h"

#include <cmath>
#include <vector>

#include "decant/base/error.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/sequence.h"

namespace decant::eval {
namespace fs = std::filesystem;

namespace {

constexpr BudgetPart kParts[] = {
    {"estimate_bias_ml", "estimate bias", &PourBudget::estimate_bias_ml},
    {"stop_rule_ml", "stop rule", &PourBudget::stop_rule_ml},
    {"in_air_ml", "in the air", &PourBudget::in_air_ml},
    {"turning_upright_ml", "turning upright", &PourBudget::turning_upright_ml},
    {"dripped_after_ml", "dripped after", &PourBudget::dripped_after_ml},
    {"spilled_ml", "spilled", &PourBudget::spilled_ml},
};

}  // namespace

const BudgetPart* BudgetParts(int* count) {
  *count = static_cast<int>(std::size(kParts));
  return kParts;
}

nlohmann::json PourBudget::ToJson() const {
  nlohmann::json j = {{"target_ml", target_ml},
                      {"final_ml", final_ml},
                      {"error_ml", error_ml},
                      {"stop_time_s", stop_time_s},
                      {"upright_time_s", upright_time_s},
                      {"estimate_at_stop_ml", estimate_at_stop_ml},
                      {"truth_at_stop_ml", truth_at_stop_ml},
                      {"stop_reason", stop_reason}};
  for (const BudgetPart& p : kParts)
    j[p.key] = this->*p.value;
  return j;
}

std::optional<PourBudget> ComputePourBudget(const fs::path& sequence) {
  const dataset::SequenceReader reader(sequence);
  if (!reader.has_truth() || reader.frame_count() == 0) return std::nullopt;
  const fs::path control_path = dataset::ControlLogPath(sequence);
  const std::vector<dataset::ControlRow> control = dataset::ReadControlLog(sequence);
  const auto stopped = [](const dataset::ControlRow& r) {
    return r.phase != "pre-tilt" && r.phase != "pouring";
  };
  std::size_t stop = 0;
  while (stop < control.size() && !stopped(control[stop]))
    ++stop;
  if (stop == control.size()) return std::nullopt;
  std::size_t upright = stop;
  while (upright < control.size() && control[upright].phase != "done")
    ++upright;

  const auto truth_at = [&](int frame) -> sensors::FrameTruth {
    if (frame < 0 || frame >= reader.frame_count())
      throw InputError("'" + control_path.string() + "': frame " + std::to_string(frame) +
                       " is not in frames.csv (" + std::to_string(reader.frame_count()) +
                       " frames)");
    const auto& t = reader.record(frame).truth;
    if (!t)
      throw InputError("'" + (sequence / "frames.csv").string() + "' frame " +
                       std::to_string(frame) + ": no truth columns");
    return *t;
  };
  const dataset::ControlRow& at_stop = control[stop];
  const sensors::FrameTruth s = truth_at(at_stop.frame);
  const int upright_frame =
      upright < control.size() ? control[upright].frame : reader.frame_count() - 1;
  const sensors::FrameTruth u = truth_at(upright_frame);
  const sensors::FrameTruth end = truth_at(reader.frame_count() - 1);

  PourBudget b;
  b.target_ml = at_stop.target_ml;
  b.final_ml = end.target_ml;
  b.error_ml = end.target_ml - at_stop.target_ml;
  b.stop_time_s = at_stop.time_s;
  // The control period's clock, which runs on when frames stop (their truth is the last frame's).
  b.upright_time_s = upright < control.size() ? control[upright].time_s : control.back().time_s;
  b.estimate_at_stop_ml = at_stop.estimate_ml;
  b.truth_at_stop_ml = s.target_ml;
  b.stop_reason = at_stop.stop_reason;
  b.estimate_bias_ml = s.target_ml - at_stop.estimate_ml;
  b.stop_rule_ml = at_stop.estimate_ml - at_stop.target_ml;
  b.in_air_ml = s.in_flight_ml;
  b.turning_upright_ml = s.source_ml - u.source_ml;
  b.dripped_after_ml = u.source_ml - end.source_ml - end.in_flight_ml;
  b.spilled_ml = -(end.spilled_ml - s.spilled_ml);
  return b;
}

}  // namespace decant::eval
