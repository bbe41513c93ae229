#include "decant/robot/robot_interface.h"

#include <cmath>

#include "decant/base/error.h"

namespace decant::robot {

bool RobotInterface::Enable(double timeout_s) {
  if (!(std::isfinite(timeout_s) && timeout_s >= 0.0))
    throw InputError("robot '" + name() + "': enable timeout must be finite and >= 0");
  return DoEnable(timeout_s);
}

void RobotInterface::CommandWristVelocity(double v) {
  if (!std::isfinite(v))
    throw InputError("robot '" + name() + "': wrist velocity command is not finite");
  DoCommandWristVelocity(v);
}

void RobotInterface::CommandWristPosition(double p) {
  if (!std::isfinite(p))
    throw InputError("robot '" + name() + "': wrist position command is not finite");
  DoCommandWristPosition(p);
}

}  // namespace decant::robot
