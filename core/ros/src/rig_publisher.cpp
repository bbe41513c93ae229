#include "decant/ros/rig_publisher.h"

#include <atomic>
#include <mutex>

#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <std_msgs/String.h>

#include "baxter_core_msgs/AssemblyState.h"
#include "baxter_core_msgs/JointCommand.h"
#include "image_conversions.h"

namespace decant::ros_backend {

struct RigPublisher::Impl {
  std::string joint;
  ros::Publisher clock, rgb, depth, thermal, joints, state, scale, rig;
  ros::Subscriber command_sub, enable_sub;
  mutable std::mutex mutex;
  std::optional<WristCommand> command;
  std::atomic<bool> enable{false};
  std::atomic<double> now{0.0};

  void OnCommand(const baxter_core_msgs::JointCommand::ConstPtr& m) {
    for (std::size_t i = 0; i < m->names.size() && i < m->command.size(); ++i) {
      if (m->names[i] != joint) continue;
      std::lock_guard lock(mutex);
      command = WristCommand{m->mode, m->command[i], now.load()};
    }
  }
  void OnEnable(const std_msgs::Bool::ConstPtr& m) { enable = m->data; }
};

RigPublisher::RigPublisher(const RosTopics& t, const std::string& rig_json, bool publish_clock,
                           const std::string& joint)
    : impl_(std::make_unique<Impl>()) {
  impl_->joint = joint;
  ros::NodeHandle nh;
  ros::param::set(t.rig_param, rig_json);
  if (publish_clock) {
    ros::param::set("/use_sim_time", true);
    impl_->clock = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
  }
  impl_->rgb = nh.advertise<sensor_msgs::Image>(t.rgb, 2);
  impl_->depth = nh.advertise<sensor_msgs::Image>(t.depth, 2);
  impl_->thermal = nh.advertise<sensor_msgs::Image>(t.thermal, 2);
  impl_->joints = nh.advertise<sensor_msgs::JointState>(t.joint_states, 10);
  impl_->state = nh.advertise<baxter_core_msgs::AssemblyState>("/robot/state", 10, true);
  impl_->scale = nh.advertise<std_msgs::Float64>(t.scale, 10);
  // Latched, so that a `rosbag record` of the rig's topics describes its own cameras.
  impl_->rig = nh.advertise<std_msgs::String>(t.rig_param, 1, true);
  std_msgs::String text;
  text.data = rig_json;
  impl_->rig.publish(text);
  impl_->command_sub = nh.subscribe("/robot/limb/right/joint_command", 10, &Impl::OnCommand,
                                    impl_.get(), ros::TransportHints().tcpNoDelay());
  impl_->enable_sub = nh.subscribe("/robot/set_super_enable", 10, &Impl::OnEnable, impl_.get());
}

RigPublisher::~RigPublisher() = default;

void RigPublisher::PublishClock(double t) {
  impl_->now = t;
  if (!impl_->clock) return;
  rosgraph_msgs::Clock c;
  c.clock = ros::Time(t);
  impl_->clock.publish(c);
}

void RigPublisher::PublishFrame(const sensors::Frame& f, double stamp_s, bool with_thermal) {
  const ros::Time stamp(stamp_s);
  auto publish = [&](ros::Publisher& p, const cv::Mat& m, const char* frame_id,
                     const std::string& enc) {
    sensor_msgs::Image msg = FromMat(m, enc);
    msg.header.stamp = stamp;
    msg.header.frame_id = frame_id;
    p.publish(msg);
  };
  publish(impl_->rgb, f.rgb, "camera_rgb_optical_frame", "16UC1");
  publish(impl_->depth, f.depth_mm, "camera_rgb_optical_frame", "16UC1");
  if (with_thermal) publish(impl_->thermal, f.thermal, "thermal_optical_frame", "mono16");
  if (f.scale_ml) {
    std_msgs::Float64 s;
    s.data = *f.scale_ml;
    impl_->scale.publish(s);
  }
}

void RigPublisher::PublishJointState(double position, double velocity, double stamp_s) {
  sensor_msgs::JointState j;
  j.header.stamp = ros::Time(stamp_s);
  j.name = {impl_->joint};
  j.position = {position};
  j.velocity = {velocity};
  j.effort = {0.0};
  impl_->joints.publish(j);
}

void RigPublisher::PublishRobotState(bool enabled, bool error) {
  baxter_core_msgs::AssemblyState s;
  s.ready = enabled && !error;
  s.enabled = enabled;
  s.stopped = false;
  s.error = error;
  s.estop_button = baxter_core_msgs::AssemblyState::ESTOP_BUTTON_UNPRESSED;
  s.estop_source = baxter_core_msgs::AssemblyState::ESTOP_SOURCE_NONE;
  impl_->state.publish(s);
}

std::optional<WristCommand> RigPublisher::LatestCommand() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->command;
}

bool RigPublisher::enable_requested() const {
  return impl_->enable;
}

int RigPublisher::subscribers_to_images() const {
  return static_cast<int>(impl_->rgb.getNumSubscribers());
}

}  // namespace decant::ros_backend
