#include "decant/sim/config.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"

namespace decant::sim {
namespace {

using nlohmann::json;

// Each config section lists its fields once; the visitors below write, read and check them.
template <class V>
void Visit(RigConfig& c, V& v) {
  v("target_position_jitter_m", c.target_position_jitter_m);
  v("randomise_target_yaw", c.randomise_target_yaw);
  v("wrist_pivot_W", c.wrist_pivot_W);
  v("pivot_jitter_m", c.pivot_jitter_m);
  v("grip_height_m", c.grip_height_m);
  v("wrist_upright_rad", c.wrist_upright_rad);
  v("wrist_limit_rad", c.wrist_limit_rad);
  v("wrist_velocity_limit_rad_s", c.wrist_velocity_limit_rad_s);
  v("wrist_response_s", c.wrist_response_s);
  v("camera_eye_W", c.camera_eye_W);
  v("camera_look_at_W", c.camera_look_at_W);
  v("rgb", c.rgb);
  v("thermal_offset_C", c.thermal_offset_C);
  v("thermal_rotation_deg", c.thermal_rotation_deg);
  v("thermal", c.thermal);
  v("has_thermal", c.has_thermal);
  v("camera_jitter_px", c.camera_jitter_px);
  v("frame_rate_hz", c.frame_rate_hz);
}

template <class V>
void Visit(LiquidConfig& c, V& v) {
  v("discharge_coefficient", c.discharge_coefficient);
  v("slosh_frequency_hz", c.slosh_frequency_hz);
  v("slosh_damping_ratio", c.slosh_damping_ratio);
  v("stream_speed_factor", c.stream_speed_factor);
  v("physics_substeps", c.physics_substeps);
  v("water_temperature_c", c.water_temperature_c);
  v("cooling_time_constant_s", c.cooling_time_constant_s);
}

template <class V>
void Visit(AppearanceConfig& c, V& v) {
  v("light_intensity", c.light_intensity);
  v("ambient", c.ambient);
  v("light_elevation_deg", c.light_elevation_deg);
  v("light_azimuth_deg", c.light_azimuth_deg);
  v("colour_jitter", c.colour_jitter);
  v("table_colour", c.table_colour);
  v("liquid_tint", c.liquid_tint);
  v("liquid_tint_jitter", c.liquid_tint_jitter);
  v("liquid_darkening", c.liquid_darkening);
  v("refraction_px", c.refraction_px);
  v("specular", c.specular);
}

template <class V>
void Visit(NoiseConfig& c, V& v) {
  v("rgb_sigma", c.rgb_sigma);
  v("depth_noise_scale", c.depth_noise_scale);
  v("thermal_sigma_c", c.thermal_sigma_c);
  v("thermal_blur_px", c.thermal_blur_px);
  v("scale_sigma_ml", c.scale_sigma_ml);
}

template <class V>
void Visit(ThermalConfig& c, V& v) {
  v("room_temperature_c", c.room_temperature_c);
  v("room_variation_c", c.room_variation_c);
  v("source_wall_fraction", c.source_wall_fraction);
  v("wetted_wall_fraction", c.wetted_wall_fraction);
  v("outer_wall_fraction", c.outer_wall_fraction);
}

template <class V>
void Visit(CalibrationSceneConfig& c, V& v) {
  v("board_cols", c.board_cols);
  v("board_rows", c.board_rows);
  v("square_m", c.square_m);
  v("sheet_m", c.sheet_m);
  v("plane_height_m", c.plane_height_m);
  v("position_jitter_m", c.position_jitter_m);
  v("tilt_deg", c.tilt_deg);
  v("heat_contrast_c", c.heat_contrast_c);
  v("thermal_blur_px", c.thermal_blur_px);
}

template <class V>
void VisitAll(SimConfig& c, V& v) {
  v.Section("rig", [&](auto& s) { Visit(c.rig, s); });
  v.Section("liquid", [&](auto& s) { Visit(c.liquid, s); });
  v.Section("appearance", [&](auto& s) { Visit(c.appearance, s); });
  v.Section("noise", [&](auto& s) { Visit(c.noise, s); });
  v.Section("thermal", [&](auto& s) { Visit(c.thermal, s); });
  v.Section("calibration", [&](auto& s) { Visit(c.calibration, s); });
}

json IntrinsicsToJson(const sensors::CameraIntrinsics& k) {
  return {{"width", k.width}, {"height", k.height}, {"fx", k.fx},
          {"fy", k.fy},       {"cx", k.cx},         {"cy", k.cy}};
}

struct Writer {
  json out = json::object();
  json* section = &out;
  template <class F>
  void Section(const char* name, F&& body) {
    json s = json::object();
    json* saved = section;
    section = &s;
    body(*this);
    section = saved;
    out[name] = s;
  }
  void operator()(const char* key, double& v) { (*section)[key] = v; }
  void operator()(const char* key, int& v) { (*section)[key] = v; }
  void operator()(const char* key, bool& v) { (*section)[key] = v; }
  void operator()(const char* key, Range& v) { (*section)[key] = {v.min, v.max}; }
  void operator()(const char* key, std::array<double, 3>& v) { (*section)[key] = v; }
  void operator()(const char* key, sensors::CameraIntrinsics& v) {
    (*section)[key] = IntrinsicsToJson(v);
  }
};

struct Reader {
  const json& in;
  std::string what;
  const json* section = nullptr;
  std::string section_name;
  std::set<std::string> seen;

  [[noreturn]] void Fail(const std::string& key, const std::string& expected) const {
    throw InputError(what + ": field '" + section_name + "." + key + "': expected " + expected);
  }
  template <class F>
  void Section(const char* name, F&& body) {
    if (!in.contains(name)) return;
    if (!in[name].is_object())
      throw InputError(what + ": field '" + name + "': expected an object");
    section = &in[name];
    section_name = name;
    seen.clear();
    body(*this);
    for (const auto& [key, value] : section->items()) {
      if (!seen.count(key))
        throw InputError(what + ": field '" + section_name + "." + key + "': unknown");
    }
  }
  const json* Get(const char* key) {
    seen.insert(key);
    return section->contains(key) ? &(*section)[key] : nullptr;
  }
  void operator()(const char* key, double& v) {
    if (const json* j = Get(key)) {
      if (!j->is_number() || !std::isfinite(j->get<double>())) Fail(key, "a finite number");
      v = j->get<double>();
    }
  }
  void operator()(const char* key, int& v) {
    if (const json* j = Get(key)) {
      if (!j->is_number_integer()) Fail(key, "an integer");
      v = CheckedInt(*j, what, section_name + "." + key);
    }
  }
  void operator()(const char* key, bool& v) {
    if (const json* j = Get(key)) {
      if (!j->is_boolean()) Fail(key, "true or false");
      v = j->get<bool>();
    }
  }
  void operator()(const char* key, Range& v) {
    if (const json* j = Get(key)) {
      if (j->is_number()) {
        v.min = v.max = j->get<double>();
      } else if (j->is_array() && j->size() == 2 && (*j)[0].is_number() && (*j)[1].is_number()) {
        v.min = (*j)[0].get<double>();
        v.max = (*j)[1].get<double>();
      } else {
        Fail(key, "[min, max] or a number");
      }
    }
  }
  void operator()(const char* key, std::array<double, 3>& v) {
    if (const json* j = Get(key)) {
      if (!j->is_array() || j->size() != 3) Fail(key, "[x, y, z]");
      for (int k = 0; k < 3; ++k) {
        if (!(*j)[k].is_number()) Fail(key, "[x, y, z]");
        v[k] = (*j)[k].get<double>();
      }
    }
  }
  void operator()(const char* key, sensors::CameraIntrinsics& v) {
    if (const json* j = Get(key)) {
      if (!j->is_object()) Fail(key, "an object with width, height, fx, fy, cx, cy");
      for (const char* f : {"width", "height"}) {
        if (j->contains(f) && !(*j)[f].is_number_integer())
          Fail(std::string(key) + "." + f, "an integer");
      }
      for (const char* f : {"fx", "fy", "cx", "cy"}) {
        if (j->contains(f) && !(*j)[f].is_number()) Fail(std::string(key) + "." + f, "a number");
      }
      v.width = j->value("width", v.width);
      v.height = j->value("height", v.height);
      v.fx = j->value("fx", v.fx);
      v.fy = j->value("fy", v.fy);
      v.cx = j->value("cx", v.cx);
      v.cy = j->value("cy", v.cy);
    }
  }
};

// Checks each field against its documented range.
struct Checker {
  std::string section_name;
  [[noreturn]] void Fail(const char* key, const std::string& value,
                         const std::string& condition) const {
    throw InputError("sim config: " + section_name + "." + key + " = " + value + ": expected " +
                     condition);
  }
  template <class F>
  void Section(const char* name, F&& body) {
    section_name = name;
    body(*this);
  }
  static bool IsFraction(const std::string& k) {
    return k.size() > 9 && k.compare(k.size() - 9, 9, "_fraction") == 0;
  }
  static std::string Str(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }
  void operator()(const char* key, double& v) {
    if (!std::isfinite(v)) Fail(key, Str(v), "a finite number");
    const std::string k = key;
    const bool non_negative = k.find("jitter") != std::string::npos ||
                              k.find("sigma") != std::string::npos || k == "refraction_px" ||
                              k == "specular" || IsFraction(k) || k == "room_variation_c" ||
                              k == "tilt_deg" || k == "wrist_response_s";
    if (non_negative && v < 0.0) Fail(key, Str(v), ">= 0");
    const bool positive = k == "grip_height_m" || k == "wrist_limit_rad" ||
                          k == "wrist_velocity_limit_rad_s" || k == "frame_rate_hz" ||
                          k == "stream_speed_factor" || k == "cooling_time_constant_s" ||
                          k == "square_m" || k == "sheet_m";
    if (positive && !(v > 0.0)) Fail(key, Str(v), "> 0");
    if (k == "frame_rate_hz" && v > 240.0) Fail(key, Str(v), "<= 240");
    if (IsFraction(k) && v > 1.0) Fail(key, Str(v), "<= 1");
    CheckTemperature(key, v, v);
  }
  // Liquid water in a room: what the simulated thermal camera can be asked to see.
  void CheckTemperature(const char* key, double lo, double hi) const {
    const std::string k = key;
    if ((k == "room_temperature_c" || k == "water_temperature_c") && (lo < -20.0 || hi > 100.0))
      Fail(key, Str(lo < -20.0 ? lo : hi), "within [-20, 100] degrees C");
  }
  void operator()(const char* key, int& v) {
    const std::string k = key;
    if (k == "physics_substeps" && (v < 1 || v > 64)) Fail(key, std::to_string(v), "1..64");
    if ((k == "board_cols" || k == "board_rows") && (v < 3 || v > 20))
      Fail(key, std::to_string(v), "3..20");
  }
  void operator()(const char*, bool&) {}
  void operator()(const char* key, Range& v) {
    if (!std::isfinite(v.min) || !std::isfinite(v.max) || v.min > v.max) {
      Fail(key, "[" + Str(v.min) + ", " + Str(v.max) + "]", "finite min <= max");
    }
    const std::string k = key;
    if (k == "discharge_coefficient" && (v.min < 0.1 || v.max > 1.0))
      Fail(key, Str(v.min), "within [0.1, 1]");
    if ((k == "slosh_frequency_hz" || k == "slosh_damping_ratio" || k == "light_intensity" ||
         k == "depth_noise_scale") &&
        !(v.min > 0.0)) {
      Fail(key, Str(v.min), "> 0");
    }
    if ((k.find("sigma") != std::string::npos || k.find("blur") != std::string::npos ||
         k == "ambient") &&
        v.min < 0.0) {
      Fail(key, Str(v.min), ">= 0");
    }
    CheckTemperature(key, v.min, v.max);
  }
  void operator()(const char* key, std::array<double, 3>& v) {
    for (double x : v) {
      if (!std::isfinite(x)) Fail(key, Str(x), "finite");
    }
    const std::string k = key;
    if (k.find("colour") != std::string::npos || k == "liquid_tint") {
      for (double x : v) {
        if (x < 0.0 || x > 1.0) Fail(key, Str(x), "colour channels in [0, 1]");
      }
    }
  }
  void operator()(const char* key, sensors::CameraIntrinsics& v) {
    v.Validate(std::string("sim config: ") + section_name + "." + key);
    // Rendering is per pixel on the CPU: a simulated camera stays within a real rig's sizes.
    if (v.width > kMaxSimCameraSide || v.height > kMaxSimCameraSide) {
      Fail(key, std::to_string(v.width) + "x" + std::to_string(v.height),
           "at most " + std::to_string(kMaxSimCameraSide) + " pixels on each side");
    }
  }
};

}  // namespace

void SimConfig::Validate() const {
  SimConfig copy = *this;
  Checker checker;
  VisitAll(copy, checker);
  const Eigen::Vector3d eye(rig.camera_eye_W.data()), at(rig.camera_look_at_W.data());
  if ((eye - at).norm() < 0.05) {
    throw InputError("sim config: rig.camera_eye_W and rig.camera_look_at_W are " +
                     Checker::Str((eye - at).norm()) + " m apart; expected at least 0.05 m");
  }
  if (eye.norm() > 10.0 || at.norm() > 10.0) {
    throw InputError(
        "sim config: rig.camera_eye_W / camera_look_at_W: expected within 10 m of "
        "the world origin");
  }
  if (calibration.square_m * calibration.board_cols > calibration.sheet_m ||
      calibration.square_m * calibration.board_rows > calibration.sheet_m) {
    throw InputError("sim config: calibration: the board pattern does not fit on the sheet");
  }
}

json SimConfig::ToJson() const {
  SimConfig copy = *this;
  Writer writer;
  VisitAll(copy, writer);
  return writer.out;
}

SimConfig SimConfig::FromJson(const json& j, const std::string& what) {
  if (!j.is_object()) throw InputError(what + ": expected a JSON object");
  for (const auto& [key, value] : j.items()) {
    static const std::set<std::string> sections{"rig",   "liquid",  "appearance",
                                                "noise", "thermal", "calibration"};
    if (!sections.count(key)) throw InputError(what + ": field '" + key + "': unknown");
  }
  SimConfig config;
  Reader reader{j, what, nullptr, "", {}};
  VisitAll(config, reader);
  config.Validate();
  return config;
}

SimConfig SimConfig::Load(const std::string& path) {
  return FromJson(ReadJsonFile(path, "sim config"), "sim config '" + path + "'");
}

}  // namespace decant::sim
