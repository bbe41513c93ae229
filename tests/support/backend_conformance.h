// Conformance suites for the engine's two backend interfaces, as Ceres' manifold_test_utils.h is
// for manifolds: one function per interface that any implementation is run through, so that every
// backend (the simulator, a playback, Baxter over ROS, the test doubles) keeps the same contract.
// Each adds GoogleTest failures that name the backend and the check; call it from a TEST.
//
// What every robot::RobotInterface must do (robot_interface.h):
//   - name() is not empty; command_timeout_s() is finite and in (0, 10] s.
//   - Enable, CommandWristVelocity and CommandWristPosition refuse what is not finite (and
//     Enable a negative timeout) with an InputError that names the robot, before the backend
//     sees it; a finite command is never refused.
//   - Enable(t) answers within about t; when it says true, State() is enabled, not stopped, not
//     in error; enabling an enabled robot is harmless. SafeStop() may come at any time, before
//     Enable too, and as often as wanted.
//   - Wrist(), when it has a state, has a finite position and velocity stamped on the frame
//     source's clock, never ahead of it, and never going back.
//   With a way to let time pass (`advance`), for a robot that moves:
//   - a velocity command re-sent every period moves the wrist that way;
//   - once commands stop for longer than command_timeout_s(), the wrist holds still;
//   - SafeStop() holds it still at once, even with a command younger than the timeout;
//   - a position command re-sent every period brings the wrist there;
//   - with `limits`, the wrist never goes faster than the speed limit, whatever it is asked, and
//     stops at its position limits.
//
// What every sensors::FrameSource must do (frame_source.h):
//   - name() is not empty; Next refuses a negative or non-finite timeout with an InputError that
//     names the source; Next(t) returns within about t (a frame, or nothing: silence).
//   - rig() describes cameras whose intrinsics pass CameraIntrinsics::Validate and whose poses are
//     rigid transforms, a frame rate in (0, 1000] Hz, a depth unit in (0, 0.1] m, a thermal scale
//     of positive counts when there is a thermal camera, and a source "sim" or "robot" (only a
//     "sim" rig carries truth).
//   - every frame has an index and a time stamp greater than the last frame's, stamped on clock()
//     and never ahead of it; the clock never goes back; about one frame period between frames
//     (with `steady_rate`).
//   - every frame is handed over whole: its images hold pixels of their own that the source
//     keeps no share of (a caller may draw on them);
//   - every frame's images are the rig's: rgb CV_8UC3 at the RGB camera's size, depth_mm CV_16UC1
//     at the depth camera's, thermal CV_16UC1 at the thermal camera's exactly when the rig has
//     one (else empty), a truth mask empty or CV_8UC1 at the RGB size; finite wrist readings; a
//     scale reading, if any, finite; truth only from a "sim" rig.
//   - finished() is true only once no frame will come: then Next returns nothing, at once and
//     for good (with `finite`, the source must come to its end within `frames` frames).
#pragma once

#include <functional>
#include <optional>

#include "decant/base/clock.h"
#include "decant/robot/robot_interface.h"
#include "decant/sensors/frame_source.h"

namespace decant::testing {

struct JointLimits {
  double min_rad = -3.059;  // Baxter's right_w2
  double max_rad = 3.059;
  double max_speed_rad_s = 4.0;
};

struct RobotConformance {
  // Lets one control period (`period_s`) pass for the robot: a frame pulled from a lock-step
  // source, a double's Step. Empty for a robot whose wrist cannot be moved (a playback, a robot
  // that is absent): the checks that need motion are skipped.
  std::function<void()> advance;
  double period_s = 1.0 / 30.0;
  // The clock the wrist's stamps are on (the frame source's); nullptr: not checked.
  const Clock* clock = nullptr;
  // Enable succeeds (false for a robot known to be absent, such as Baxter with no robot).
  bool enables = true;
  std::optional<JointLimits> limits;
  // How long Enable may take past its timeout before it is late.
  double slack_s = 1.0;
};

void ExpectRobotInterfaceConforms(robot::RobotInterface& robot,
                                  const RobotConformance& options = {});

struct FrameSourceConformance {
  int frames = 8;          // how many frames to pull (0: only the static checks and one Next)
  double timeout_s = 1.0;  // each Next's
  // The source ends (a playback): it must be finished() within `frames` frames.
  bool finite = false;
  // Frames one frame period (1 / rig().frame_rate_hz) apart, to within half a period.
  bool steady_rate = true;
  // Frames are expected at all (false: a live source with nothing behind it; every Next must then
  // be silence, returned within its timeout).
  bool sends = true;
  double slack_s = 1.0;  // how late Next may return past its timeout
};

void ExpectFrameSourceConforms(sensors::FrameSource& source,
                               const FrameSourceConformance& options = {});

}  // namespace decant::testing
