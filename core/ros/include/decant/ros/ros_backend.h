// Decant over ROS1: Baxter's right wrist (RobotInterface) and the rig's cameras (FrameSource) on
// the topics a real Baxter and its cameras use, so that the same engine drives a real robot or
// decant-sim-node. Only this module includes roscpp.
//
// Baxter: baxter_core_msgs/JointCommand (VELOCITY_MODE for right_w2) on
// /robot/limb/right/joint_command, re-published at publish_rate_hz while the engine's latest
// command is younger than the robot's command timeout (0.2 s; the robot holds position after it);
// sensor_msgs/JointState from /robot/joint_states; baxter_core_msgs/AssemblyState from
// /robot/state; std_msgs/Bool to /robot/set_super_enable.
//
// Cameras: sensor_msgs/Image for RGB (bgr8 or rgb8), depth (16UC1, mm) and thermal (mono16 or
// 16UC1 raw counts), matched by time stamp (message_filters' approximate-time policy). The rig's
// cameras come from a rig file (a meta.json) or the parameter /decant/rig (its JSON text).
//
// Time: the backends stamp arrivals with ros::Time::now(), so under use_sim_time (a simulator
// publishing /clock) every timeout is in simulated time, and otherwise in wall time.
#pragma once

#include <memory>
#include <string>

#include "decant/base/clock.h"
#include "decant/robot/robot_interface.h"
#include "decant/sensors/frame_source.h"

namespace decant::ros_backend {

// ros::Time::now() in seconds.
class RosClock final : public Clock {
 public:
  double Now() const override;
};

// Initialises roscpp for this process once and starts a spinner. Throws InputError when no master
// answers at ROS_MASTER_URI within timeout_s.
void InitRos(const std::string& node_name, double timeout_s = 5.0);
void ShutdownRos();

struct RosTopics {
  std::string rgb = "/camera/rgb/image_raw";
  std::string depth = "/camera/depth_registered/image_raw";
  // Empty: a colour-only rig, no thermal topic subscribed (`--no-thermal`); a rig whose cameras
  // name no thermal camera subscribes none either.
  std::string thermal = "/thermal/image_raw";
  std::string joint_states = "/robot/joint_states";
  std::string scale = "/decant/scale_ml";  // std_msgs/Float64; optional
  std::string rig_param = "/decant/rig";
};

struct BaxterOptions {
  std::string joint = "right_w2";
  std::string command_topic = "/robot/limb/right/joint_command";
  double publish_rate_hz = 100.0;
  double command_timeout_s = 0.2;
};

std::unique_ptr<robot::RobotInterface> MakeBaxterRobot(const Clock& clock,
                                                       const BaxterOptions& options = {},
                                                       const RosTopics& topics = {});

// `rig_file`: a meta.json with the rig's cameras; empty reads the rig_param parameter. Throws
// InputError when neither gives a rig.
std::unique_ptr<sensors::FrameSource> MakeRosFrameSource(const Clock& clock,
                                                         const std::string& rig_file = "",
                                                         const RosTopics& topics = {},
                                                         const std::string& joint = "right_w2");

// The md5 sums of the generated Baxter messages, as the robot checks them.
std::string JointCommandMd5();
std::string AssemblyStateMd5();

}  // namespace decant::ros_backend
