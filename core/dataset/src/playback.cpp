#include "decant/dataset/playback.h"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

namespace decant::dataset {

sensors::RigDescription RigOf(const SequenceMeta& m, const std::filesystem::path& dir) {
  sensors::RigDescription rig;
  static_cast<sensors::RigCameras&>(rig) = m;
  rig.source = m.source;
  if (!m.calibration.empty() && std::filesystem::exists(dir / m.calibration))
    rig.calibration = (dir / m.calibration).string();
  rig.truth = m.truth;
  return rig;
}

void ApplyRig(const sensors::RigDescription& rig, SequenceMeta* m) {
  static_cast<sensors::RigCameras&>(*m) = rig;
  m->source = rig.source;
  // A simulated rig's frames carry their noise-free images: the recording stores those where it
  // can, run by run (SequenceWriter).
  m->sensor_noise = rig.sensor_noise;
  if (rig.sensor_noise) m->sensor_noise_runs.emplace();
}

// Time is the latest frame's stamp, as fast as possible; the wall clock's, in real time.
class PlaybackClock final : public Clock {
 public:
  explicit PlaybackClock(bool real_time) : real_time_(real_time) {}
  double Now() const override { return real_time_ ? steady_.Now() : virtual_s_.load(); }
  void Set(double t) { virtual_s_ = t; }

 private:
  bool real_time_;
  SteadyClock steady_;
  std::atomic<double> virtual_s_{0.0};
};

namespace {

// A preloaded frame handed over as a frame of its own: its images are copies, so that a caller
// who draws on them leaves the next lap's frame as recorded (FrameSource: the source keeps no
// share of a frame's images).
sensors::Frame Copy(const sensors::Frame& f) {
  sensors::Frame c = f;
  c.rgb = f.rgb.clone();
  c.depth_mm = f.depth_mm.clone();
  c.thermal = f.thermal.clone();
  c.truth_mask = f.truth_mask.clone();
  return c;
}

}  // namespace

class Playback::Source final : public sensors::FrameSource {
 public:
  Source(const std::filesystem::path& dir, const PlaybackOptions& options)
      : reader_(dir), options_(options), clock_(options.real_time), rig_(RigOf(reader_)) {
    if (options_.preload) {
      for (int i = 0; i < reader_.frame_count(); ++i)
        frames_.push_back(reader_.ReadFrame(i));
    }
  }

  const sensors::RigDescription& rig() const override { return rig_; }
  const Clock& clock() const override { return clock_; }
  bool finished() const override { return !options_.loop && next_ >= reader_.frame_count(); }
  std::string name() const override { return "playback"; }
  const SequenceReader& reader() const { return reader_; }
  double last_wrist_rad() const { return last_wrist_rad_; }
  double last_wrist_velocity() const { return last_wrist_velocity_; }

 protected:
  std::optional<sensors::Frame> DoNext(double timeout_s) override {
    const int n = reader_.frame_count();
    if (n == 0 || finished()) {
      if (options_.real_time) std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
      return std::nullopt;
    }
    const int i = next_ % n;
    const int lap = next_ / n;
    sensors::Frame f = options_.preload ? Copy(frames_[i]) : reader_.ReadFrame(i);
    f.index = next_;
    // A lap is the recording's span plus one frame period: the next lap's first frame comes one
    // period after this lap's last, as the frames within a lap do.
    const double lap_s =
        reader_.record(n - 1).time_s - reader_.record(0).time_s + 1.0 / rig_.frame_rate_hz;
    f.time_s += lap * lap_s;
    if (options_.real_time) {
      const double wait = f.time_s - clock_.Now();
      if (wait > timeout_s) {
        std::this_thread::sleep_for(std::chrono::duration<double>(timeout_s));
        return std::nullopt;
      }
      if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
    } else {
      clock_.Set(f.time_s);
    }
    last_wrist_rad_ = f.wrist_angle_rad;
    last_wrist_velocity_ = f.wrist_velocity_rad_s;
    ++next_;
    return f;
  }

 private:
  SequenceReader reader_;
  PlaybackOptions options_;
  PlaybackClock clock_;
  sensors::RigDescription rig_;
  std::vector<sensors::Frame> frames_;
  int next_ = 0;
  std::atomic<double> last_wrist_rad_{0.0};
  std::atomic<double> last_wrist_velocity_{0.0};
};

class Playback::Robot final : public robot::RobotInterface {
 public:
  explicit Robot(const Source& source) : source_(source) {}
  std::optional<robot::JointState> Wrist() const override {
    return robot::JointState{source_.last_wrist_rad(), source_.last_wrist_velocity(),
                             source_.clock().Now()};
  }
  robot::RobotState State() const override { return {enabled_, false, false, ""}; }
  void SafeStop() override { last_command_ = 0.0; }
  double command_timeout_s() const override { return 0.2; }
  std::string name() const override { return "playback"; }
  int commands() const { return commands_; }
  double last_command() const { return last_command_; }

 protected:
  bool DoEnable(double) override { return enabled_ = true; }
  void DoCommandWristVelocity(double v) override {
    last_command_ = v;
    ++commands_;
  }
  void DoCommandWristPosition(double) override { ++commands_; }

 private:
  const Source& source_;
  std::atomic<bool> enabled_{false};
  std::atomic<int> commands_{0};
  std::atomic<double> last_command_{0.0};
};

Playback::Playback(const std::filesystem::path& dir, const PlaybackOptions& options)
    : source_(std::make_unique<Source>(dir, options)), robot_(std::make_unique<Robot>(*source_)) {}
Playback::~Playback() = default;
sensors::FrameSource& Playback::frames() {
  return *source_;
}
robot::RobotInterface& Playback::robot() {
  return *robot_;
}
const SequenceReader& Playback::reader() const {
  return source_->reader();
}
int Playback::commands_received() const {
  return robot_->commands();
}
double Playback::last_command_rad_s() const {
  return robot_->last_command();
}

}  // namespace decant::dataset
