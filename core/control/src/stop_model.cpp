#include "decant/control/stop_model.h"

#include <algorithm>
#include <cmath>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/base/line_fit.h"
#include "decant/base/number_format.h"
#include "decant/control/pour_controller.h"

namespace decant::control {
namespace {

constexpr double kMaxOffsetMl = 100.0;

StopModel::Entry ReadEntry(const JsonFields& f) {
  StopModel::Entry e;
  e.offset_ml = f.Number("offset_ml");
  e.per_ml = f.Number("per_ml", 0.0);
  e.pours = f.Integer("pours");
  if (!(std::abs(e.per_ml) <= 0.5)) f.Fail(f.Name("per_ml"), "within [-0.5, 0.5] ml per ml");
  if (!(std::abs(e.offset_ml) <= kMaxOffsetMl))
    f.Fail(f.Name("offset_ml"), "within [-100, 100] ml");
  if (e.pours < 1) f.Fail(f.Name("pours"), "at least 1");
  return e;
}

nlohmann::json EntryJson(const StopModel::Entry& e) {
  return {{"offset_ml", e.offset_ml}, {"per_ml", e.per_ml}, {"pours", e.pours}};
}

}  // namespace

double StopModel::OffsetFor(const std::string& container_id, double target_ml) const {
  const auto it = per_container.find(container_id);
  const double offset = (it != per_container.end() ? it->second : all).At(target_ml);
  return std::clamp(offset, -kMaxOffsetMl, kMaxOffsetMl);
}

StopModel::Entry StopModel::Fit(const std::vector<std::pair<double, double>>& xy) {
  Entry e;
  e.pours = static_cast<int>(xy.size());
  if (xy.empty()) return e;
  const LineFit line = LineFit::Of(xy);
  e.per_ml = line.sxx > 1e-9 ? std::clamp(line.slope(), -0.5, 0.5) : 0.0;
  e.offset_ml = line.mean_y - e.per_ml * line.mean_x;
  return e;
}

void StopModel::CheckFits(const std::string& c, int b, bool steps, const std::string& e,
                          const std::string& n, double stall_s, std::optional<double> lead) const {
  const auto reading = [](bool between) {
    return between ? std::string(" read between steps") : std::string();
  };
  const auto estimating = [](const std::string& kind, const std::string& nets) {
    return kind + (nets.empty() ? std::string() : " (" + nets + ")");
  };
  const std::string fit_one = " (fit one for it with decant-cli train-stop)";
  if (c != controller || b != bins || steps != interpolate_steps)
    throw InputError("stop model: fitted for the " + controller + " controller with " +
                     std::to_string(bins) + " bins" + reading(interpolate_steps) +
                     "; this pour uses the " + c + " controller with " + std::to_string(b) +
                     " bins" + reading(steps) + fit_one);
  if (e != estimator || n != networks)
    throw InputError("stop model: fitted on pours of the " + estimating(estimator, networks) +
                     " estimator; this pour uses the " + estimating(e, n) + " estimator" + fit_one);
  if (std::abs(stall_s - no_progress_s) > 1e-9) {
    const auto rule = [](double s) {
      return s > 0.0 ? "the no-progress rule at " + Fixed(s, 1) + " s"
                     : std::string("no no-progress rule");
    };
    throw InputError("stop model: fitted on pours with " + rule(no_progress_s) +
                     "; this pour has " + rule(stall_s) + fit_one);
  }
  // A longer lead stops earlier: a model fitted under one lead holds for it alone.
  if (lead.has_value() != lead_s.has_value() || (lead && std::abs(*lead - *lead_s) > 1e-9)) {
    const auto leading = [](std::optional<double> s) {
      return s ? "a lead of " + Shortest(*s) + " s" : std::string("no lead");
    };
    throw InputError("stop model: fitted on pours with " + leading(lead_s) + "; this pour has " +
                     leading(lead) + fit_one);
  }
}

nlohmann::json StopModel::ToJson() const {
  nlohmann::json per = nlohmann::json::object();
  for (const auto& [id, e] : per_container)
    per[id] = EntryJson(e);
  // Version 2 for a model read between the steps, so that a build that knows only version 1
  // refuses it rather than applying it to a stepped estimate; version 3 for one that says its
  // lead, which a build from before the lead would apply at any lead.
  return {{"format", "decant-stop-model"},
          {"format_version", lead_s              ? 3
                             : interpolate_steps ? 2
                                                 : 1},
          {"controller", controller},
          {"bins", bins},
          {"interpolate_steps", interpolate_steps},
          {"estimator", estimator},
          {"networks", networks},
          {"no_progress_s", no_progress_s},
          {"lead_s", OptionalJson(lead_s)},
          {"all", EntryJson(all)},
          {"per_container", per},
          {"provenance", provenance}};
}

StopModel StopModel::FromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object()) throw InputError(what + ": expected a JSON object");
  const JsonFields f(j, what);
  if (f.String("format", "") != "decant-stop-model") f.Fail("format", "\"decant-stop-model\"");
  const int version = f.Integer("format_version");
  if (version < 1 || version > 3) f.Fail("format_version", "1, 2 or 3");
  StopModel m;
  m.controller = f.String("controller");
  m.bins = f.Integer("bins");
  if (m.bins < 4 || m.bins > 400) f.Fail("bins", "4..400");
  m.interpolate_steps = f.Boolean("interpolate_steps", false);
  if (version < 3 && m.interpolate_steps != (version == 2))
    f.Fail("format_version", m.interpolate_steps ? "2 for a model read between steps" : "1");
  m.estimator = f.String("estimator", m.estimator);  // the default: the thermal labels
  if (m.estimator.empty()) f.Fail("estimator", "an estimator's name");
  m.networks = f.String("networks", "");
  m.no_progress_s = f.Number("no_progress_s", 0.0);
  if (!(m.no_progress_s >= 0.0 && m.no_progress_s <= 30.0)) f.Fail("no_progress_s", "0..30 s");
  if (f.Has("lead_s")) {  // null or absent: no lead
    if (version != 3) f.Fail("format_version", "3 for a model with a lead");
    if (m.controller != "predictive")
      f.Fail("lead_s", "null for the " + m.controller + " controller");
    m.lead_s = f.Number("lead_s");
    if (!(*m.lead_s >= 0.0 && *m.lead_s <= ControllerOptions::kMaxLeadS))
      f.Fail("lead_s", "0.." + Shortest(ControllerOptions::kMaxLeadS) + " s");
  } else if (version == 3) {
    f.Fail("lead_s", "the predictive controller's lead in a version 3 model");
  } else if (m.controller == "predictive") {
    m.lead_s = ControllerOptions{}.lead_s;  // fitted before the lead could be set
  }
  m.all = ReadEntry(f.Object("all"));
  const nlohmann::json& per = f.Raw("per_container");
  if (!per.is_object()) f.Fail("per_container", "an object of container ids");
  const JsonFields pf = f.Object("per_container");
  for (const auto& [id, e] : per.items())
    m.per_container[id] = ReadEntry(pf.Object(id));
  m.provenance = f.String("provenance", "");
  return m;
}

void StopModel::Save(const std::filesystem::path& path) const {
  WriteJsonFile(path, ToJson());
}

StopModel StopModel::Load(const std::filesystem::path& path) {
  return FromJson(ReadJsonFile(path, "stop model"), "stop model '" + path.string() + "'");
}

}  // namespace decant::control
