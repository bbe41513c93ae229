#include "decant/eval/pour_budget.h"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "decant/base/csv.h"
#include "decant/base/error.h"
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

struct ControlRow {
  int frame = 0;
  double time_s = 0.0;
  std::string phase;
  double target_ml = 0.0;
  double estimate_ml = 0.0;
  std::string stop_reason;
};

double Number(const std::string& text, const fs::path& path, int line, const char* field) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw InputError("'" + path.string() + "' line " + std::to_string(line) + ", " + field + " '" +
                   text + "': expected a number");
}

// control.csv's rows; a trailing incomplete row (the engine killed mid-line) is dropped.
std::vector<ControlRow> ReadControl(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError("'" + path.string() + "': cannot read (not a pour recording?)");
  std::string line;
  if (!std::getline(in, line)) throw InputError("'" + path.string() + "': empty");
  const std::vector<std::string> header = SplitCsvRow(line);
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i)
    column[header[i]] = i;
  for (const char* needed : {"frame", "time_s", "phase", "target_ml", "estimate_ml"})
    if (!column.count(needed))
      throw InputError("'" + path.string() + "': no column '" + needed + "' in the header");
  std::vector<ControlRow> rows;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    const std::vector<std::string> cells = SplitCsvRow(line);
    if (cells.size() < header.size()) {
      if (in.peek() == EOF) break;
      throw InputError("'" + path.string() + "' line " + std::to_string(number) + ": " +
                       std::to_string(cells.size()) + " cells; expected " +
                       std::to_string(header.size()));
    }
    ControlRow r;
    const double frame = Number(cells[column["frame"]], path, number, "frame");
    // Checked before narrowing: frames are whole numbers that fit an int.
    if (!(frame == std::floor(frame) && frame >= -1.0 && frame <= 1e9))
      throw InputError("'" + path.string() + "' line " + std::to_string(number) + ", frame '" +
                       cells[column["frame"]] + "': expected a frame index");
    r.frame = static_cast<int>(frame);
    r.time_s = Number(cells[column["time_s"]], path, number, "time_s");
    r.phase = cells[column["phase"]];
    r.target_ml = Number(cells[column["target_ml"]], path, number, "target_ml");
    r.estimate_ml = Number(cells[column["estimate_ml"]], path, number, "estimate_ml");
    if (column.count("stop_reason")) r.stop_reason = cells[column["stop_reason"]];
    rows.push_back(r);
  }
  return rows;
}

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
  const fs::path control_path = sequence / "control.csv";
  const std::vector<ControlRow> control = ReadControl(control_path);
  const auto stopped = [](const ControlRow& r) {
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
  const ControlRow& at_stop = control[stop];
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
