// Where a simulated pour's final error comes from: its error budget, read from the recording
// (frames.csv's truth columns and the engine's control.csv), never from a running simulator.
//
// The stop is the first control period that is no longer pre-tilting or pouring (the controller
// decided, or the supervisor stopped it); upright is the first period that is done. With S, F, T
// and P the source cup's, the air's, the target's and the table's volume (truth), E the estimate,
// G the target asked for, and "end" the recording's last frame:
//
//   error              = T(end) - G
//   estimate_bias      = T(stop) - E(stop)         the estimate's error when it decided (< 0: led)
//   stop_rule          = E(stop) - G               how far past the target the estimate stood
//                                                  (its bin step; < 0 for a rule that stops early)
//   in_air             = F(stop)                   falling when it decided
//   turning_upright    = S(stop) - S(upright)      run off the lip while the cup turned back
//   dripped_after      = S(upright) - S(end) - F(end)   left the cup once upright
//   spilled            = -(P(end) - P(stop))       missed the target after the stop
//
// and the six parts sum to the error exactly (conservation of the simulator's volume). Truth is
// only known for recorded frames: when the frames stopped, each moment after the last one reads
// the last one's truth.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace decant::eval {

struct PourBudget {
  double target_ml = 0.0;  // G: what the controller was asked for at the stop
  double final_ml = 0.0;   // T(end)
  double error_ml = 0.0;   // T(end) - G
  double stop_time_s = 0.0;
  double upright_time_s = 0.0;  // control.csv's last period if it never came upright
  double estimate_at_stop_ml = 0.0;
  double truth_at_stop_ml = 0.0;
  std::string stop_reason;

  double estimate_bias_ml = 0.0;
  double stop_rule_ml = 0.0;
  double in_air_ml = 0.0;
  double turning_upright_ml = 0.0;
  double dripped_after_ml = 0.0;
  double spilled_ml = 0.0;

  double Sum() const {
    return estimate_bias_ml + stop_rule_ml + in_air_ml + turning_upright_ml + dripped_after_ml +
           spilled_ml;
  }
  nlohmann::json ToJson() const;
};

// The parts, in the order above, with their JSON names (estimate_bias_ml, ...), for tables and
// plots.
struct BudgetPart {
  const char* key;
  const char* label;
  double PourBudget::*value;
};
const BudgetPart* BudgetParts(int* count);

// The budget of the pour recorded in `sequence`; nullopt when the recording has no truth (a real
// rig) or the pour never stopped. Throws InputError naming the file and the field for a missing
// or malformed control.csv or frames.csv.
std::optional<PourBudget> ComputePourBudget(const std::filesystem::path& sequence);

}  // namespace decant::eval
