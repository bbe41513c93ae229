#include <array>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/synchronizer.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64.h>

#include "decant/base/error.h"
#include "decant/dataset/playback.h"
#include "decant/dataset/sequence.h"
#include "decant/ros/ros_backend.h"
#include "image_conversions.h"

namespace decant::ros_backend {
namespace {

using sensor_msgs::Image;
using Policy = message_filters::sync_policies::ApproximateTime<Image, Image, Image>;
using ColourPolicy = message_filters::sync_policies::ApproximateTime<Image, Image>;

// The rig's node may come up after us: wait a while for its parameter.
bool WaitForParam(const std::string& name, double timeout_s, std::string* value) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!ros::param::get(name, *value)) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

sensors::RigDescription LoadRig(const std::string& file, const std::string& param) {
  std::string text;
  std::string where;
  if (!file.empty()) {
    std::ifstream in(file);
    if (!in) throw InputError("rig '" + file + "': cannot read");
    text.assign(std::istreambuf_iterator<char>(in), {});
    where = file;
  } else if (!WaitForParam(param, 15.0, &text)) {
    throw InputError("rig: no --rig file, and no ROS parameter " + param +
                     " within 15 s (a meta.json text with the rig's cameras)");
  } else {
    where = "ROS parameter " + param;
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError("rig (" + where + "): not JSON: " + e.what());
  }
  const auto meta = dataset::SequenceMeta::FromJson(j, where);
  return dataset::RigOf(
      meta, file.empty() ? std::filesystem::path(".") : std::filesystem::path(file).parent_path());
}

class RosFrameSource final : public sensors::FrameSource {
 public:
  RosFrameSource(const Clock& clock, const std::string& rig_file, const RosTopics& t,
                 const std::string& joint)
      : clock_(clock), rig_(LoadRig(rig_file, t.rig_param)), joint_(joint) {
    bool sim_time = false;
    if (ros::param::get("/use_sim_time", sim_time) && sim_time && !ros::Time::isSimTime()) {
      ROS_WARN(
          "decant: /use_sim_time is set now but was not when this node started: it runs on the "
          "wall clock, not the rig's /clock (start it after the rig's node to follow /clock)");
    }
    // Under simulated time the clock reads 0 until the first /clock: nothing may be timed before.
    if (ros::Time::isSimTime() && !ros::Time::waitForValid(ros::WallDuration(15.0)))
      throw InputError("/use_sim_time is set, but no /clock message came within 15 s");
    // A colour-only rig: no thermal topic (none given, or a rig with no thermal camera).
    if (t.thermal.empty()) rig_.has_thermal = false;
    // Each stream's own arrivals too, to say which one fell silent when frames stop. Filled
    // whole before any callback can run (the spinner's threads are already going).
    streams_ = {Stream{"rgb", t.rgb, {}}, Stream{"depth", t.depth, {}}};
    if (rig_.has_thermal) streams_.push_back(Stream{"thermal", t.thermal, {}});
    ros::NodeHandle nh;
    rgb_.subscribe(nh, t.rgb, 3, ros::TransportHints().tcpNoDelay());
    depth_.subscribe(nh, t.depth, 3, ros::TransportHints().tcpNoDelay());
    rgb_.registerCallback([this](const Image::ConstPtr&) { Arrived(0); });
    depth_.registerCallback([this](const Image::ConstPtr&) { Arrived(1); });
    if (rig_.has_thermal) {
      thermal_.subscribe(nh, t.thermal, 3, ros::TransportHints().tcpNoDelay());
      sync_ = std::make_unique<message_filters::Synchronizer<Policy>>(Policy(10), rgb_, depth_,
                                                                      thermal_);
      sync_->registerCallback(&RosFrameSource::OnImages, this);
      thermal_.registerCallback([this](const Image::ConstPtr&) { Arrived(2); });
    } else {
      colour_sync_ = std::make_unique<message_filters::Synchronizer<ColourPolicy>>(ColourPolicy(10),
                                                                                   rgb_, depth_);
      colour_sync_->registerCallback(&RosFrameSource::OnColourImages, this);
    }
    joints_ = nh.subscribe(t.joint_states, 10, &RosFrameSource::OnJoints, this);
    scale_ = nh.subscribe(t.scale, 10, &RosFrameSource::OnScale, this);
  }

  // The subscriptions end first: their callbacks (on the spinner's threads) use the queue, the
  // mutex and the wrist state, which are destroyed before the subscribers would be.
  // shutdown() and unsubscribe() wait for a callback under way.
  ~RosFrameSource() override {
    joints_.shutdown();
    scale_.shutdown();
    rgb_.unsubscribe();
    depth_.unsubscribe();
    thermal_.unsubscribe();
    sync_.reset();
    colour_sync_.reset();
  }

  const sensors::RigDescription& rig() const override { return rig_; }
  const Clock& clock() const override { return clock_; }
  std::string name() const override { return "ros"; }
  int dropped() const { return dropped_; }

  // Which of the image streams stopped (by wall time, whatever the ROS clock does).
  std::string StallReport() const override {
    std::lock_guard lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    std::string silent, arriving;
    double longest = 0.0;
    for (const Stream& s : streams_) {
      const double age = s.last ? std::chrono::duration<double>(now - *s.last).count() : -1.0;
      if (s.last && age < kSilentS) {
        arriving += (arriving.empty() ? "" : ", ") + s.name;
        continue;
      }
      silent += (silent.empty() ? "" : ", ") + s.name + " (" + s.topic + ")";
      longest = std::max(longest, age);
    }
    if (silent.empty()) return "";
    std::ostringstream out;
    out.precision(2);
    out << std::fixed << silent;
    if (longest > 0.0)
      out << " silent for " << longest << " s";
    else
      out << " never received";
    out << (arriving.empty() ? "; no image stream arriving" : "; " + arriving + " arriving");
    return out.str();
  }

 protected:
  std::optional<sensors::Frame> DoNext(double timeout_s) override {
    std::unique_lock lock(mutex_);
    ready_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                    [&] { return !queue_.empty(); });
    if (queue_.empty()) return std::nullopt;
    sensors::Frame f = std::move(queue_.front());
    queue_.pop_front();
    return f;
  }

 private:
  void OnColourImages(const Image::ConstPtr& rgb, const Image::ConstPtr& depth) {
    OnImages(rgb, depth, nullptr);
  }
  void OnImages(const Image::ConstPtr& rgb, const Image::ConstPtr& depth,
                const Image::ConstPtr& thermal) {
    sensors::Frame f;
    try {
      f.rgb = ToMat(*rgb);
      f.depth_mm = ToMat(*depth);
      if (thermal) f.thermal = ToMat(*thermal);
    } catch (const std::exception& e) {
      ROS_WARN_THROTTLE(5.0, "decant: dropped a frame: %s", e.what());
      return;
    }
    std::lock_guard lock(mutex_);
    f.index = next_index_++;
    f.time_s = clock_.Now();
    f.wrist_angle_rad = wrist_rad_;
    f.wrist_velocity_rad_s = wrist_velocity_;
    if (scale_ml_ && f.time_s - scale_stamp_ < 0.5) f.scale_ml = scale_ml_;
    queue_.push_back(std::move(f));
    // Only the newest frames matter to a control loop: a consumer that falls behind loses the
    // oldest, never waits for them.
    while (queue_.size() > 2) {
      queue_.pop_front();
      ++dropped_;
    }
    ready_.notify_one();
  }
  void Arrived(int stream) {
    std::lock_guard lock(mutex_);
    streams_[stream].last = std::chrono::steady_clock::now();
  }
  void OnJoints(const sensor_msgs::JointState::ConstPtr& m) {
    for (std::size_t i = 0; i < m->name.size() && i < m->position.size(); ++i) {
      if (m->name[i] != joint_) continue;
      std::lock_guard lock(mutex_);
      wrist_rad_ = m->position[i];
      wrist_velocity_ = i < m->velocity.size() ? m->velocity[i] : 0.0;
    }
  }
  void OnScale(const std_msgs::Float64::ConstPtr& m) {
    std::lock_guard lock(mutex_);
    scale_ml_ = m->data;
    scale_stamp_ = clock_.Now();
  }

  struct Stream {
    std::string name, topic;
    std::optional<std::chrono::steady_clock::time_point> last;
  };
  static constexpr double kSilentS = 0.25;  // a stream quiet this long (wall time) is silent

  const Clock& clock_;
  sensors::RigDescription rig_;
  std::string joint_;
  std::vector<Stream> streams_;  // rgb, depth, and thermal when the rig has one
  message_filters::Subscriber<Image> rgb_, depth_, thermal_;
  std::unique_ptr<message_filters::Synchronizer<Policy>> sync_;
  std::unique_ptr<message_filters::Synchronizer<ColourPolicy>> colour_sync_;
  ros::Subscriber joints_, scale_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<sensors::Frame> queue_;
  int next_index_ = 0;
  int dropped_ = 0;
  double wrist_rad_ = 0.0, wrist_velocity_ = 0.0;
  std::optional<double> scale_ml_;
  double scale_stamp_ = -1e9;
};

}  // namespace

std::unique_ptr<sensors::FrameSource> MakeRosFrameSource(const Clock& clock,
                                                         const std::string& rig_file,
                                                         const RosTopics& topics,
                                                         const std::string& joint) {
  return std::make_unique<RosFrameSource>(clock, rig_file, topics, joint);
}

}  // namespace decant::ros_backend
