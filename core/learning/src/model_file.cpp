#include "model_file.h"

#include <algorithm>
#include <cmath>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/learning/detector_net.h"
#include "decant/learning/volume_net.h"

namespace decant::learning {

namespace fs = std::filesystem;

nlohmann::json ReadModelJson(const fs::path& dir, const std::string& kind) {
  const fs::path meta = dir / "model.json";
  if (!fs::is_regular_file(meta))
    throw InputError("model '" + dir.string() + "': no model.json (not a model directory)");
  nlohmann::json j = ReadJsonFile(meta, kind + " model");
  if (!j.is_object()) throw InputError("'" + meta.string() + "': expected a JSON object");
  const JsonFields fields(j, "'" + meta.string() + "'");
  if (fields.String("kind", "") != kind)
    throw InputError("'" + meta.string() + "': field 'kind' is not \"" + kind + "\"");
  const int version = fields.Integer("format_version", 0);
  if (version != kModelFormatVersion)
    throw InputError("'" + meta.string() + "': format_version " + std::to_string(version) +
                     "; this Decant reads version " + std::to_string(kModelFormatVersion));
  return j;
}

const char* ToString(DetectorArch arch) {
  switch (arch) {
    case DetectorArch::kLstm:
      return "lstm";
    case DetectorArch::kCnn:
      return "cnn";
    case DetectorArch::kMultiFrame:
      return "mf";
  }
  return "?";
}

DetectorArch DetectorArchFromString(const std::string& name) {
  for (DetectorArch a : {DetectorArch::kLstm, DetectorArch::kCnn, DetectorArch::kMultiFrame})
    if (name == ToString(a)) return a;
  throw InputError("detector architecture '" + name + "': expected lstm, cnn or mf");
}

void DetectorConfig::Validate() const {
  if (input_size_px < 32 || input_size_px > 512 || input_size_px % 8 != 0)
    throw InputError("input_size_px = " + std::to_string(input_size_px) +
                     ": expected a multiple of 8 in [32, 512]");
  if (window < 2 || window > 32)
    throw InputError("window = " + std::to_string(window) + ": expected [2, 32]");
}

nlohmann::json DetectorConfig::ToJson() const {
  return {{"arch", ToString(arch)}, {"input_size_px", input_size_px}, {"window", window}};
}

DetectorConfig DetectorConfig::FromJson(const nlohmann::json& j, const std::string& where) {
  DetectorConfig c;
  try {
    c.arch = DetectorArchFromString(j.at("arch").get<std::string>());
    c.input_size_px = CheckedInt(j.at("input_size_px"), where, "input_size_px");
    if (j.contains("window")) c.window = CheckedInt(j["window"], where, "window");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": " + e.what());
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  try {
    c.Validate();
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  return c;
}

const char* ToString(VolumeArch arch) {
  switch (arch) {
    case VolumeArch::kCnn:
      return "cnn";
    case VolumeArch::kMultiFrame:
      return "mf";
    case VolumeArch::kLstm:
      return "lstm";
  }
  return "?";
}

VolumeArch VolumeArchFromString(const std::string& name) {
  for (VolumeArch a : {VolumeArch::kCnn, VolumeArch::kMultiFrame, VolumeArch::kLstm})
    if (name == ToString(a)) return a;
  throw InputError("volume network architecture '" + name + "': expected cnn, mf or lstm");
}

const char* ToString(VolumeInputs inputs) {
  switch (inputs) {
    case VolumeInputs::kDetection:
      return "det";
    case VolumeInputs::kDetectionRgb:
      return "rgb";
    case VolumeInputs::kDetectionDepth:
      return "depth";
  }
  return "?";
}

VolumeInputs VolumeInputsFromString(const std::string& name) {
  // The spellings ("det+rgb") and the short ones in the variants' names.
  if (name == "det") return VolumeInputs::kDetection;
  if (name == "rgb" || name == "det+rgb") return VolumeInputs::kDetectionRgb;
  if (name == "depth" || name == "det+depth") return VolumeInputs::kDetectionDepth;
  throw InputError("volume network inputs '" + name + "': expected det, det+rgb or det+depth");
}

int Channels(VolumeInputs inputs) {
  switch (inputs) {
    case VolumeInputs::kDetection:
      return 1;
    case VolumeInputs::kDetectionRgb:
      return 4;
    case VolumeInputs::kDetectionDepth:
      return 2;
  }
  return 1;
}

std::string VolumeNetConfig::Name() const {
  return std::string(ToString(arch)) + "-" + ToString(inputs);
}

int VolumeNetConfig::ClassOf(double volume_ml) const {
  if (!std::isfinite(volume_ml)) return 0;
  return std::clamp(static_cast<int>(std::floor(volume_ml / class_width_ml())), 0, classes - 1);
}

void VolumeNetConfig::Validate() const {
  if (input_size_px < 32 || input_size_px > 256 || input_size_px % 8 != 0)
    throw InputError("input_size_px = " + std::to_string(input_size_px) +
                     ": expected a multiple of 8 in [32, 256]");
  if (window < 2 || window > 32)
    throw InputError("window = " + std::to_string(window) + ": expected [2, 32]");
  if (window_stride < 1 || window_stride > 16)
    throw InputError("window_stride = " + std::to_string(window_stride) + ": expected [1, 16]");
  if (classes < 10 || classes > 400)
    throw InputError("classes = " + std::to_string(classes) + ": expected [10, 400]");
  if (!(max_ml > 0.0 && max_ml <= 5000.0))
    throw InputError("max_ml = " + std::to_string(max_ml) + ": expected (0, 5000]");
}

nlohmann::json VolumeNetConfig::ToJson() const {
  nlohmann::json j = {{"arch", ToString(arch)},
                      {"inputs", ToString(inputs)},
                      {"input_size_px", input_size_px},
                      {"classes", classes},
                      {"max_ml", max_ml}};
  if (arch == VolumeArch::kMultiFrame) {
    j["window"] = window;
    j["window_stride"] = window_stride;
  }
  return j;
}

VolumeNetConfig VolumeNetConfig::FromJson(const nlohmann::json& j, const std::string& where) {
  VolumeNetConfig c;
  try {
    c.arch = VolumeArchFromString(j.at("arch").get<std::string>());
    c.inputs = VolumeInputsFromString(j.at("inputs").get<std::string>());
    c.input_size_px = CheckedInt(j.at("input_size_px"), where, "input_size_px");
    c.classes = CheckedInt(j.at("classes"), where, "classes");
    c.max_ml = j.at("max_ml").get<double>();
    if (j.contains("window")) c.window = CheckedInt(j["window"], where, "window");
    if (j.contains("window_stride"))
      c.window_stride = CheckedInt(j["window_stride"], where, "window_stride");
    c.Validate();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": " + e.what());
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
  return c;
}

std::vector<std::vector<double>> ReadConfusion(const nlohmann::json& j, int classes,
                                               const std::string& where) {
  std::vector<std::vector<double>> confusion;
  if (!j.contains("confusion")) return confusion;
  try {
    confusion = j.at("confusion").get<std::vector<std::vector<double>>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": field 'confusion': " + e.what());
  }
  const auto k = static_cast<std::size_t>(classes);
  bool ok = confusion.size() == k;
  for (const auto& row : confusion) {
    ok = ok && row.size() == k;
    for (double v : row)
      ok = ok && std::isfinite(v) && v >= 0.0;
  }
  if (!ok)
    throw InputError(where + ": field 'confusion': expected " + std::to_string(k) + "x" +
                     std::to_string(k) + " finite, non-negative counts");
  return confusion;
}

}  // namespace decant::learning
