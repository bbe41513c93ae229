// Where frames come from: the simulator, a recorded sequence played back, or the rig's ROS image
// topics. The engine sees only this interface.
//
// Next waits for the next frame for at most `timeout_s` and returns nothing when none came (a
// camera that stopped sending, or the end of a playback); the engine decides what a silence
// means. Frame stamps (Frame::time_s) are on the source's clock(), which robot backends share.
//
// Ownership: a source is neither copied nor moved (its owner keeps it; the engine holds a
// reference). Each frame is handed over by value and moved out: the source keeps no share of its
// images. rig() and clock() are references into the source, valid for its life.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "decant/base/clock.h"
#include "decant/sensors/camera.h"
#include "decant/sensors/frame.h"
#include "decant/sensors/noise.h"

namespace decant::sensors {

// A rig's cameras, as every recording of it repeats them: a sequence's meta.json holds them
// (dataset::SequenceMeta is one), and a FrameSource's RigDescription says them for live frames.
struct RigCameras {
  Camera rgb;
  Camera depth;  // registered to rgb when its pose and intrinsics equal rgb's
  // false: no thermal camera (a colour-only rig): frames carry no thermal image, and `thermal`
  // and `thermal_scale` are unused.
  bool has_thermal = true;
  Camera thermal;
  ThermalScale thermal_scale;
  double frame_rate_hz = 30.0;
  double depth_unit_m = 0.001;
};

// What the engine needs to know about a rig: its cameras (models and poses in the world, from the
// rig's calibration; the thermal scale, the frame rate) and where its recordings come from.
struct RigDescription : RigCameras {
  std::string calibration;       // a thermal-to-RGB YAML, or empty for the cameras' geometry
  std::string source = "robot";  // "sim" or "robot", as recorded in sequences
  // For recordings of the simulator only: what evaluation may read, never the estimator.
  nlohmann::json truth = nlohmann::json::object();
  // Simulated cameras only: the noise their frames carry (Frame::noise_free says, frame by
  // frame, which), so that a recording of them may store the images noise-free.
  std::optional<SensorNoise> sensor_noise;
};

class FrameSource {
 public:
  FrameSource() = default;
  virtual ~FrameSource() = default;
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;

  // Throws InputError for a negative or non-finite timeout.
  std::optional<Frame> Next(double timeout_s);
  virtual const RigDescription& rig() const = 0;
  virtual const Clock& clock() const = 0;
  // True once no frame will ever come again (a playback at its end).
  virtual bool finished() const { return false; }
  virtual std::string name() const = 0;
  // When frames stop coming: what the source knows of why ("thermal (/thermal/image_raw) silent
  // for 0.62 s; rgb and depth arriving"), for the stop reason; "" when it knows nothing more.
  virtual std::string StallReport() const { return ""; }

 protected:
  virtual std::optional<Frame> DoNext(double timeout_s) = 0;
};

}  // namespace decant::sensors
