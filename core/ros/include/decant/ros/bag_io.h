// Sequences to and from rosbag. A bag of the rig's topics (see ros_backend.h) becomes a sequence:
// RGB, depth and thermal images matched by header stamp, the wrist angle from the joint states,
// the scale's readings. The rig's cameras come from --rig (a meta.json) or from the bag's own
// /decant/rig topic (std_msgs/String), which ExportBag and decant-sim-node write.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "decant/ros/ros_backend.h"

namespace decant::ros_backend {

struct BagImportOptions {
  RosTopics topics;
  std::string rig_file;            // empty: the bag's /decant/rig topic
  double sync_tolerance_s = 0.02;  // images further apart than this are not one frame; (0, 1]
  bool overwrite = false;
  std::function<void(int, int)> progress;  // (frames done, RGB images in the bag)

  void Validate() const;
};

struct BagImportResult {
  int frames = 0;
  int unmatched = 0;  // RGB images with no depth or thermal image near enough
  double duration_s = 0.0;
};

// Throws InputError for a missing or unreadable bag, no rig, or no frames.
BagImportResult ImportBag(const std::filesystem::path& bag, const std::filesystem::path& out,
                          const BagImportOptions& options = {});

// Writes a sequence's frames to a bag on the rig's topics (images, joint states, scale) with its
// meta.json on /decant/rig: for replaying a recording to the ROS backends with `rosbag play`.
void ExportBag(const std::filesystem::path& sequence, const std::filesystem::path& bag,
               const RosTopics& topics = {});

}  // namespace decant::ros_backend
