// What the GUI is given to reach a robot and cameras: `app/` builds the backends (the simulator,
// Baxter over ROS1) in one place and injects them, so that nothing in ui/ includes a simulator or
// ROS header. Plain C++ over core interfaces (no Qt), so that decant-cli implements and uses the
// same factory.
//
// A Rig owns what one pour runs on: the engine's FrameSource and RobotInterface, and what they
// need alive (the simulated world; the ROS clock). The engine reads them until it is stopped, so a
// rig outlives its engine.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "decant/geometry/container.h"
#include "decant/robot/robot_interface.h"
#include "decant/sensors/frame_source.h"

namespace decant::ui {

// The scene and backend a pour's rig is built for.
struct RigRequest {
  std::string backend = "sim";  // "sim" (in process) or "ros" (Baxter and the cameras over ROS1)
  std::shared_ptr<const geometry::Container> target;  // the receiving container; required
  double initial_ml = 350.0;                          // sim: liquid in the source cup, ml
  std::uint64_t seed = 0;                             // sim: the simulated scene's seed
  // sim: a thermal-to-RGB calibration YAML for the rig to report; empty: the simulated cameras'
  // own geometry.
  std::string calibration;
  // false: a rig with no thermal camera (sim: none rendered; ros: no thermal topic subscribed).
  bool thermal_camera = true;
  // ros: the rig's cameras as a meta.json; empty: the /decant/rig parameter.
  std::string rig_file;
};

// The engine's two inputs and what keeps them alive, released together.
class Rig {
 public:
  virtual ~Rig() = default;
  Rig(const Rig&) = delete;
  Rig& operator=(const Rig&) = delete;
  Rig(Rig&&) = delete;
  Rig& operator=(Rig&&) = delete;

  virtual sensors::FrameSource& frames() = 0;
  virtual robot::RobotInterface& robot() = 0;
  // EngineOptions::settle_s for pours on this rig (a real rig waits for the scale under the target
  // to settle and read); nullopt: the engine's default.
  virtual std::optional<double> settle_s() const = 0;

 protected:
  Rig() = default;
};

// Simulated heated-checkerboard views to render (the calibration panel's capture).
struct CalibrationCapture {
  int views = 12;
  std::uint64_t seed = 0;
  std::filesystem::path out;  // DIR/rgb/NNNN.png, DIR/thermal/NNNN.png, DIR/true_mapping.yaml
};

// The injected backends. Both functions run on worker threads (they take seconds), so they must be
// safe to call from any thread; both throw (InputError for bad input or an unreachable rig). An
// empty function is a backend this window was not given: the panel says so instead.
struct Backends {
  std::function<std::unique_ptr<Rig>(const RigRequest&)> make_rig;
  std::function<void(const CalibrationCapture&)> render_calibration_views;
  bool has_ros = false;  // make_rig builds "ros" rigs (this build has ROS)
};

}  // namespace decant::ui
