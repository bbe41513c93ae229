// A stop rule learned from the error budgets of training pours: how far short of the target to
// stop, per target container (and over all of them, for a container it has not seen), so that
// what is still to come once the stop is decided (the estimate's lead or lag, what is in the air,
// what runs off the lip while the cup turns upright) lands on the target on average.
//
// Fitted by `decant-cli train-stop` from pours recorded with one estimator configuration; the
// offset is that configuration's mean signed error, and holds for it alone, so the model names
// the controller and the bins it was fitted with and refuses others.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace decant::control {

struct StopModel {
  struct Entry {
    double offset_ml = 0.0;  // stop when the estimate reaches target - offset
    int pours = 0;
  };
  std::string controller = "paper";
  int bins = 20;
  Entry all;                                 // over every training pour
  std::map<std::string, Entry> per_container;  // by container id
  std::string provenance;

  // The offset for a target container: its own when it was trained on, else the overall one.
  double OffsetFor(const std::string& container_id) const;
  // Throws InputError when the model was fitted for another controller or number of bins.
  void CheckFits(const std::string& controller, int bins) const;

  nlohmann::json ToJson() const;
  // Throws InputError naming `what` and the field for a malformed model or an offset outside
  // [-100, 100] ml.
  static StopModel FromJson(const nlohmann::json& j, const std::string& what);
  void Save(const std::filesystem::path& path) const;  // atomically
  static StopModel Load(const std::filesystem::path& path);
};

}  // namespace decant::control
