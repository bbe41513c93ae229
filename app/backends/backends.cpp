#include "app/backends/backends.h"

#include <utility>

#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/sim/record.h"
#include "decant/sim/sim_backend.h"
#include "decant/sim/world.h"
#ifdef DECANT_HAVE_ROS
#include "decant/ros/ros_backend.h"
#endif

namespace decant::app {
namespace {

class SimRig final : public ui::Rig {
 public:
  explicit SimRig(std::unique_ptr<sim::SimBackend> backend) : backend_(std::move(backend)) {}
  sensors::FrameSource& frames() override { return backend_->frames(); }
  robot::RobotInterface& robot() override { return backend_->robot(); }
  std::optional<double> settle_s() const override { return std::nullopt; }

 private:
  std::unique_ptr<sim::SimBackend> backend_;
};

#ifdef DECANT_HAVE_ROS
class RosRig final : public ui::Rig {
 public:
  explicit RosRig(const RosRigOptions& o) {
    ros_backend::InitRos(o.node_name);
    clock_ = std::make_unique<ros_backend::RosClock>();
    ros_backend::RosTopics topics;
    topics.rgb = o.rgb_topic;
    topics.depth = o.depth_topic;
    topics.thermal = o.thermal_topic;
    robot_ = ros_backend::MakeBaxterRobot(*clock_);
    frames_ = ros_backend::MakeRosFrameSource(*clock_, o.rig_file, topics);
  }
  sensors::FrameSource& frames() override { return *frames_; }
  robot::RobotInterface& robot() override { return *robot_; }
  // Long enough for the scale under the target to settle and read.
  std::optional<double> settle_s() const override { return 3.0; }

 private:
  // Released robot first, then the cameras, then the clock both read.
  std::unique_ptr<ros_backend::RosClock> clock_;
  std::unique_ptr<sensors::FrameSource> frames_;
  std::unique_ptr<robot::RobotInterface> robot_;
};
#endif

}  // namespace

bool HasRos() {
#ifdef DECANT_HAVE_ROS
  return true;
#else
  return false;
#endif
}

sim::SimConfig WithThermalCamera(sim::SimConfig config, bool thermal_camera) {
  if (!thermal_camera) config.rig.has_thermal = false;
  return config;
}

std::unique_ptr<ui::Rig> MakeSimRig(const ui::RigRequest& request) {
  if (!request.target) throw InputError("sim rig: no target container");
  const geometry::Container source =
      geometry::ReadCatalogContainer(FindResourceDir() / "containers", geometry::kSourceCupId);
  auto world =
      std::make_unique<sim::World>(WithThermalCamera({}, request.thermal_camera), *request.target,
                                   source, request.initial_ml, request.seed);
  sim::SimBackendOptions options;  // lock step: the simulation runs as fast as the loop
  options.calibration = request.calibration;
  return std::make_unique<SimRig>(std::make_unique<sim::SimBackend>(std::move(world), options));
}

std::unique_ptr<ui::Rig> MakeRosRig([[maybe_unused]] const RosRigOptions& options) {
#ifdef DECANT_HAVE_ROS
  return std::make_unique<RosRig>(options);
#else
  throw InputError(
      "this build has no ROS (install ROS with packaging/install-deps.sh and rebuild)");
#endif
}

void ShutdownRos() {
#ifdef DECANT_HAVE_ROS
  ros_backend::ShutdownRos();
#endif
}

ui::Backends MakeBackends(const std::string& ros_node_name) {
  ui::Backends b;
  b.has_ros = HasRos();
  b.make_rig = [ros_node_name](const ui::RigRequest& r) -> std::unique_ptr<ui::Rig> {
    if (r.backend == "sim") return MakeSimRig(r);
    if (r.backend == "ros") {
      RosRigOptions o;
      o.node_name = ros_node_name;
      o.rig_file = r.rig_file;
      if (!r.thermal_camera) o.thermal_topic.clear();
      return MakeRosRig(o);
    }
    throw InputError("backend '" + r.backend + "': expected sim or ros");
  };
  b.render_calibration_views = [](const ui::CalibrationCapture& c) {
    sim::CalibrationOptions o;
    o.views = c.views;
    o.seed = c.seed;
    o.out = c.out;
    sim::RenderCalibrationViews(o);
  };
  return b;
}

}  // namespace decant::app
