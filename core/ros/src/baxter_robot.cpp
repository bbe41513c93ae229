#include <atomic>
#include <mutex>
#include <thread>

#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Bool.h>

#include "baxter_core_msgs/AssemblyState.h"
#include "baxter_core_msgs/JointCommand.h"
#include "decant/ros/ros_backend.h"

namespace decant::ros_backend {
namespace {

class BaxterRobot final : public robot::RobotInterface {
 public:
  BaxterRobot(const Clock& clock, const BaxterOptions& o, const RosTopics& topics)
      : clock_(clock), options_(o) {
    ros::NodeHandle nh;
    command_pub_ = nh.advertise<baxter_core_msgs::JointCommand>(o.command_topic, 1);
    enable_pub_ = nh.advertise<std_msgs::Bool>("/robot/set_super_enable", 1, true);
    joints_sub_ = nh.subscribe(topics.joint_states, 10, &BaxterRobot::OnJoints, this,
                               ros::TransportHints().tcpNoDelay());
    state_sub_ = nh.subscribe("/robot/state", 10, &BaxterRobot::OnState, this);
    publisher_ = std::thread([this] { Publish(); });
  }
  ~BaxterRobot() override {
    // The subscribers first: their callbacks (on the spinner's threads) write members that
    // would otherwise be destroyed before them. shutdown() waits for a callback under way.
    joints_sub_.shutdown();
    state_sub_.shutdown();
    quit_ = true;
    if (publisher_.joinable()) publisher_.join();
  }

  std::optional<robot::JointState> Wrist() const override {
    std::lock_guard lock(mutex_);
    return wrist_;
  }
  robot::RobotState State() const override {
    std::lock_guard lock(mutex_);
    return state_;
  }
  void SafeStop() override {
    std::lock_guard lock(mutex_);
    command_.reset();
    // One zero-velocity command now; then nothing, and the robot holds position by itself.
    baxter_core_msgs::JointCommand c;
    c.mode = baxter_core_msgs::JointCommand::VELOCITY_MODE;
    c.names = {options_.joint};
    c.command = {0.0};
    command_pub_.publish(c);
  }
  double command_timeout_s() const override { return options_.command_timeout_s; }
  std::string name() const override { return "baxter (ROS)"; }

 protected:
  bool DoEnable(double timeout_s) override {
    std_msgs::Bool b;
    b.data = true;
    enable_pub_.publish(b);
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      {
        std::lock_guard lock(mutex_);
        if (state_.enabled) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::lock_guard lock(mutex_);
    return state_.enabled;
  }
  void DoCommandWristVelocity(double v) override {
    std::lock_guard lock(mutex_);
    command_ = Command{baxter_core_msgs::JointCommand::VELOCITY_MODE, v, clock_.Now()};
  }
  void DoCommandWristPosition(double p) override {
    std::lock_guard lock(mutex_);
    command_ = Command{baxter_core_msgs::JointCommand::POSITION_MODE, p, clock_.Now()};
  }

 private:
  struct Command {
    int mode;
    double value;
    double stamp_s;
  };

  void OnJoints(const sensor_msgs::JointState::ConstPtr& m) {
    for (std::size_t i = 0; i < m->name.size(); ++i) {
      if (m->name[i] != options_.joint || i >= m->position.size()) continue;
      std::lock_guard lock(mutex_);
      wrist_ = robot::JointState{m->position[i], i < m->velocity.size() ? m->velocity[i] : 0.0,
                                 clock_.Now()};
    }
  }
  void OnState(const baxter_core_msgs::AssemblyState::ConstPtr& m) {
    std::lock_guard lock(mutex_);
    state_.enabled = m->enabled;
    state_.stopped = m->stopped;
    state_.error = m->error;
    state_.message = m->stopped ? "e-stop asserted (source " + std::to_string(m->estop_source) + ")"
                     : m->error ? "robot reports an error"
                                : "";
  }
  // Re-sends the latest command while it is fresh: the robot drops commands that stop coming.
  void Publish() {
    const auto period = std::chrono::duration<double>(1.0 / options_.publish_rate_hz);
    auto next = std::chrono::steady_clock::now();
    while (!quit_) {
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next);
      std::lock_guard lock(mutex_);
      if (!command_) continue;
      // A command from the future is one from before the clock jumped back: stale too.
      const double age = clock_.Now() - command_->stamp_s;
      if (age < 0.0 || age > options_.command_timeout_s) continue;
      baxter_core_msgs::JointCommand c;
      c.mode = command_->mode;
      c.names = {options_.joint};
      c.command = {command_->value};
      command_pub_.publish(c);
    }
  }

  const Clock& clock_;
  BaxterOptions options_;
  ros::Publisher command_pub_, enable_pub_;
  ros::Subscriber joints_sub_, state_sub_;
  mutable std::mutex mutex_;
  std::optional<robot::JointState> wrist_;
  robot::RobotState state_;
  std::optional<Command> command_;
  std::atomic<bool> quit_{false};
  std::thread publisher_;
};

}  // namespace

std::unique_ptr<robot::RobotInterface> MakeBaxterRobot(const Clock& clock, const BaxterOptions& o,
                                                       const RosTopics& topics) {
  return std::make_unique<BaxterRobot>(clock, o, topics);
}

}  // namespace decant::ros_backend
