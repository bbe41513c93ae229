#include "decant/estimation/estimator.h"

#include "decant/base/error.h"

namespace decant::estimation {
namespace {
constexpr EstimatorKind kAll[] = {EstimatorKind::kModelBasedThermal,
                                  EstimatorKind::kModelBasedDetector, EstimatorKind::kModelFree};
}  // namespace

const char* ToString(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::kModelBasedThermal:
      return "model-based-thermal";
    case EstimatorKind::kModelBasedDetector:
      return "model-based-detector";
    case EstimatorKind::kModelFree:
      return "model-free";
  }
  return "?";
}

std::vector<std::string> EstimatorKindNames() {
  std::vector<std::string> names;
  for (EstimatorKind k : kAll)
    names.emplace_back(ToString(k));
  return names;
}

std::string EstimatorKindChoices() {
  return std::string(ToString(kAll[0])) + ", " + ToString(kAll[1]) + " or " + ToString(kAll[2]);
}

EstimatorKind EstimatorKindFromString(const std::string& name) {
  for (EstimatorKind k : kAll)
    if (name == ToString(k)) return k;
  throw InputError("estimator '" + name + "': expected " + EstimatorKindChoices());
}

}  // namespace decant::estimation
