// The volume between the filter's bin steps.
//
// With the paper's 20 bins of 20 ml the posterior sits on one bin most of the time, and its mean
// steps by a bin when the evidence moves on: a controller that stops when the estimate reaches
// 150 ml stops as the estimate steps onto the bin 140-160, with about 140 ml poured. What the
// steps do say precisely is *when* the volume passed each bin edge (the mean crosses an edge when
// half the mass has moved over it), and how fast the edges are being passed. Between two steps,
// StepInterpolator reads the volume as the edge last crossed plus the flow since then:
//
//   volume(t) = e + min(flow * (t - t_e), cap * width)
//
// where (t_e, e) is the latest upward crossing of an edge and the flow is the least-squares
// slope of the latest flow_crossings crossings (at least two). It never goes past cap of the way
// to the next edge, so an overestimated flow cannot run on beyond the evidence; the next
// crossing re-anchors it. An estimate that falls back below edges undoes those crossings: it is
// then read from the highest edge still below it (by then usually at the cap), and once fewer
// than two crossings are left, or before two were made, it is the filter's mean as it is.
// Invalid estimates, and those of frames the filter skipped (only its transition applied, no
// observation behind them), are not observed: the reading goes on from the evidence before them
// (a lost estimate is the safety supervisor's to act on, not this).
//
// The flow is clamped to max_flow_ml_s: two edges crossed in one frame (the filter moving up two
// bins at once) read as that much, not as the slope of two crossings a fraction of a frame apart.
//
// Times are the caller's clock (seconds); it reads only the filter's estimates.
#pragma once

#include <deque>
#include <utility>

#include "decant/estimation/hmm.h"

namespace decant::estimation {

struct StepInterpolatorOptions {
  int flow_crossings = 3;        // the flow is fitted to this many of the latest crossings; [2, 20]
  double cap = 0.9;              // of the way from the edge crossed to the next; [0, 1]
  double max_flow_ml_s = 100.0;  // the flow is clamped to this; > 0

  void Validate() const;  // throws InputError naming the field
};

class StepInterpolator {
 public:
  explicit StepInterpolator(VolumeBins bins, StepInterpolatorOptions options = {});

  // A new estimate from the filter at `time_s` (non-decreasing; an earlier time is taken as the
  // last one); invalid and skipped ones are ignored.
  void Observe(double time_s, const Estimate& estimate);
  // The volume at `time_s` (at or after the last Observe), ml; `fallback_ml` before any valid
  // estimate.
  double At(double time_s, double fallback_ml = 0.0) const;
  // The flow the crossings give now, ml/s; 0 without one.
  double flow_ml_s() const { return flow_ml_s_; }

 private:
  void Cross(double time_s, double x);  // up to x: the edges passed since the last estimate
  void FallBack(double x);              // down to x: the crossings above it are undone
  void Refit();                         // the flow, from the crossings kept
  VolumeBins bins_;
  StepInterpolatorOptions options_;
  bool has_last_ = false;
  double last_time_s_ = 0.0;
  double last_ml_ = 0.0;
  // (time, edge) of the upward crossings the estimate is still above, latest last
  std::deque<std::pair<double, double>> crossings_;
  double flow_ml_s_ = 0.0;
};

}  // namespace decant::estimation
