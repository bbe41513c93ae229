// A stop rule learned from the error budgets of training pours: how far short of the target to
// stop, per target container (and over all of them, for a container it has not seen), so that
// what is still to come once the stop is decided (the estimate's lead or lag, what is in the air,
// what runs off the lip while the cup turns upright) lands on the target on average.
//
// Fitted by `decant-cli train-stop` from pours recorded with one estimator configuration; the
// offset is that configuration's mean signed error, and holds for it alone, so the model names
// the controller (and the predictive one's lead), the bins, the estimator and its networks it was
// fitted with and refuses others.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace decant::control {

struct StopModel {
  // Stop when the estimate reaches target - (offset_ml + per_ml * target): the lead of the
  // thermal labels grows with the fill (a line fitted to the training pours' signed errors).
  struct Entry {
    double offset_ml = 0.0;
    double per_ml = 0.0;  // ml of offset per ml of target
    int pours = 0;
    double At(double target_ml) const { return offset_ml + per_ml * target_ml; }
  };
  std::string controller = "paper";
  int bins = 20;
  bool interpolate_steps = false;  // fitted with the estimate read between the filter's steps
  // The volume estimator its pours used, and its networks by model name ("mf-det on
  // detector-lstm-ft"; empty for the thermal labels): a model-free network's lag is not the
  // thermal labels' lead. A model from before these fields was fitted on the thermal labels.
  std::string estimator = "model-based-thermal";
  std::string networks;
  // The no-progress rule's window its pours ran with (ControllerOptions::stall_window_s; 0 off,
  // and for a model from before the rule): pours it stopped early are in the fit.
  double no_progress_s = 0.0;
  // The predictive controller's lead its pours ran with (ControllerOptions::lead_s); none for the
  // paper's controller. A predictive model from before the field ran with the default lead.
  std::optional<double> lead_s;
  Entry all;                                   // over every training pour
  std::map<std::string, Entry> per_container;  // by container id
  std::string provenance;

  // The offset for a target container and target volume: the container's line when it was trained
  // on, else the overall one.
  double OffsetFor(const std::string& container_id, double target_ml) const;
  // Least squares through (target, signed error) pairs; a flat line when they share one target.
  static Entry Fit(const std::vector<std::pair<double, double>>& target_error);
  // Throws InputError when the model was fitted for another controller or lead, number of bins,
  // reading of the estimate (between steps or not), estimator, networks or no-progress window.
  void CheckFits(const std::string& controller, int bins, bool interpolate_steps,
                 const std::string& estimator = "model-based-thermal",
                 const std::string& networks = "", double no_progress_s = 0.0,
                 std::optional<double> lead_s = std::nullopt) const;

  nlohmann::json ToJson() const;
  // Throws InputError naming `what` and the field for a malformed model or an offset outside
  // [-100, 100] ml.
  static StopModel FromJson(const nlohmann::json& j, const std::string& what);
  void Save(const std::filesystem::path& path) const;  // atomically
  static StopModel Load(const std::filesystem::path& path);
};

}  // namespace decant::control
