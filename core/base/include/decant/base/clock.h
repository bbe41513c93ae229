// The loop's clock, in seconds. Live backends share a SteadyClock, so that a frame's arrival, a
// joint state's and the engine's own checks are on one time line; the simulator run in lock step
// gives its own simulated time instead, so a pour simulated slower than real time is not mistaken
// for a stalled camera.
//
// Ownership: a clock is shared by reference (FrameSource::clock(), the robot backends), never
// copied through this interface; Now() may be called from any thread.
#pragma once

#include <chrono>

namespace decant {

class Clock {
 public:
  Clock() = default;
  virtual ~Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  virtual double Now() const = 0;
};

class SteadyClock final : public Clock {
 public:
  SteadyClock() : start_(std::chrono::steady_clock::now()) {}
  double Now() const override {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace decant
