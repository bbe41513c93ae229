#include "decant/sensors/frame_source.h"

#include <cmath>

#include "decant/base/error.h"

namespace decant::sensors {

std::optional<Frame> FrameSource::Next(double timeout_s) {
  if (!(std::isfinite(timeout_s) && timeout_s >= 0.0)) {
    throw InputError("frame source '" + name() + "': timeout " + std::to_string(timeout_s) +
                     " s; expected a finite value >= 0");
  }
  return DoNext(timeout_s);
}

}  // namespace decant::sensors
