// The one place the robot and camera backends are built, for both faces of the project: decant
// (the GUI, which receives them as ui::Backends) and decant-cli (its pour over ROS). The simulator
// is always there; Baxter and the cameras over ROS1 when this build has ROS (DECANT_WITH_ROS).
#pragma once

#include <memory>
#include <string>

#include "decant/sim/config.h"
#include "ui/backends.h"

namespace decant::app {

// Whether this build has the ROS backend.
bool HasRos();

// The rig's thermal camera into a simulator's configuration: false takes it out (nothing thermal
// rendered or recorded); true keeps what the configuration says.
sim::SimConfig WithThermalCamera(sim::SimConfig config, bool thermal_camera);

// The simulator in process, in lock step (it runs as fast as the loop): a World for the request's
// target, initial volume and seed (the source cup "source_cup"), behind a SimBackend that reports
// the request's calibration.
std::unique_ptr<ui::Rig> MakeSimRig(const ui::RigRequest& request);

struct RosRigOptions {
  std::string node_name = "decant";  // this process's node, when roscpp is first initialised
  std::string rig_file;              // the rig's cameras as a meta.json; empty: /decant/rig
  std::string rgb_topic = "/camera/rgb/image_raw";
  std::string depth_topic = "/camera/depth_registered/image_raw";
  std::string thermal_topic = "/thermal/image_raw";  // empty: a colour-only rig
};

// Baxter's right wrist and the rig's cameras over ROS1 on a ROS clock, with roscpp initialised once
// per process (later calls check that the master still answers). Throws InputError when no master
// answers, when neither the rig file nor the parameter gives a rig, or when this build has no ROS.
std::unique_ptr<ui::Rig> MakeRosRig(const RosRigOptions& options);
// Stops roscpp (the end of a process that used MakeRosRig); nothing without ROS.
void ShutdownRos();

// The backends the GUI is given: "sim" and (with ROS) "ros" rigs, roscpp initialised as
// `ros_node_name`, and the simulator's calibration views.
ui::Backends MakeBackends(const std::string& ros_node_name);

}  // namespace decant::app
