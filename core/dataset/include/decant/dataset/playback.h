// A recorded sequence played back as a live rig: frames at their recorded pace or as fast as the
// consumer takes them, and a robot whose wrist reports what was recorded and which takes, and
// counts, the commands it is given (it cannot move a recording). For re-running the engine on
// recorded pours, and for measuring the engine's own latency without the simulator's rendering.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "decant/dataset/sequence.h"
#include "decant/robot/robot_interface.h"
#include "decant/sensors/frame_source.h"

namespace decant::dataset {

struct PlaybackOptions {
  bool real_time = false;  // at the recorded pace; else as fast as possible (time is the frames')
  bool preload = false;    // read every frame into memory first, so that disk reads cost nothing
  bool loop = false;       // start again at the end (time keeps increasing)
};

class Playback {
 public:
  // Throws InputError when the sequence cannot be read.
  Playback(const std::filesystem::path& dir, const PlaybackOptions& options = {});
  ~Playback();
  Playback(const Playback&) = delete;
  Playback& operator=(const Playback&) = delete;

  sensors::FrameSource& frames();
  robot::RobotInterface& robot();
  const SequenceReader& reader() const;
  int commands_received() const;
  double last_command_rad_s() const;

 private:
  class Source;
  class Robot;
  std::unique_ptr<Source> source_;
  std::unique_ptr<Robot> robot_;
};

// The rig a sequence's meta describes (cameras, thermal scale; a calibration path is resolved
// against `dir`). A rig file for live backends is a meta.json in the same format.
sensors::RigDescription RigOf(const SequenceMeta& meta, const std::filesystem::path& dir);
inline sensors::RigDescription RigOf(const SequenceReader& reader) {
  return RigOf(reader.meta(), reader.dir());
}
// The other way: a rig's cameras, thermal scale, frame rate, source and (simulated) sensor noise
// into a sequence's meta.
void ApplyRig(const sensors::RigDescription& rig, SequenceMeta* meta);

}  // namespace decant::dataset
