#include "decant/control/pour_controller.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "decant/control/stop_model.h"
#include "support/test_support.h"

namespace decant::control {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kDt = 1.0 / 30.0;

// A toy plant: the cup pours faster the further it is past 75 degrees, and what leaves the lip
// is seen by the estimate `lag_s` later.
struct ToyPour {
  double tilt = 0.0, poured = 0.0, seen = 0.0, time = 0.0;
  ControllerOutput Step(PourController& c, double target) {
    const ControllerOutput out = c.Step({time, tilt, seen, target});
    tilt += out.tilt_velocity_rad_s * kDt;
    const double flow = std::max(0.0, tilt - 74.0 * kDeg) / kDeg * 4.0;  // ml/s per degree
    poured += flow * kDt;
    seen += (poured - seen) * (kDt / 0.5);
    time += kDt;
    return out;
  }
};

TEST(PourController, GoesThroughThePapersPhasesAndStopsAtTheTarget) {
  auto c = MakeController("paper");
  ToyPour plant;
  std::vector<Phase> phases;
  ControllerOutput out;
  for (int i = 0; i < 30 * 40 && c->phase() != Phase::kDone; ++i) {
    out = plant.Step(*c, 150.0);
    if (phases.empty() || phases.back() != out.phase) phases.push_back(out.phase);
  }
  EXPECT_EQ(phases, (std::vector<Phase>{Phase::kPreTilt, Phase::kPouring, Phase::kReturning,
                                        Phase::kDone}));
  EXPECT_EQ(out.stop_reason, "target reached");
  EXPECT_EQ(out.stop_cause, StopCause::kTargetReached);
  EXPECT_GE(plant.seen, 150.0 - 1.0);
  EXPECT_LT(std::abs(plant.tilt), 1.5 * kDeg);
  EXPECT_EQ(out.tilt_velocity_rad_s, 0.0);
}

TEST(PourController, PreTiltsTo75DegreesAtMostItsSpeed) {
  ControllerOptions o;
  auto c = MakeController("paper", o);
  double tilt = 0.0;
  for (int i = 0; i < 30 * 5; ++i) {
    const auto out = c->Step({i * kDt, tilt, 0.0, 100.0});
    EXPECT_LE(std::abs(out.tilt_velocity_rad_s), o.pre_tilt_speed_rad_s + 1e-12);
    if (out.phase != Phase::kPreTilt) break;
    tilt += out.tilt_velocity_rad_s * kDt;
  }
  EXPECT_NEAR(tilt, 75.0 * kDeg, 0.6 * kDeg);
  EXPECT_EQ(c->phase(), Phase::kPouring);
}

TEST(PourController, PdLawUsesThePapersGains) {
  ControllerOptions o;
  EXPECT_DOUBLE_EQ(o.kp, 0.01 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(o.kd, 0.2 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(o.ki, 0.0);
  o.rate_time_constant_s = 0.0;  // the raw difference, for an exact check
  auto c = MakeController("paper", o);
  // Reach the pouring phase.
  double t = 0.0;
  c->Step({t, 75.0 * kDeg, 0.0, 200.0});
  ASSERT_EQ(c->phase(), Phase::kPouring);
  // A constant estimate: pure proportional action.
  t += kDt;
  auto out = c->Step({t, 75.0 * kDeg, 0.0, 200.0});
  EXPECT_NEAR(out.tilt_velocity_rad_s, o.kp * 200.0, 1e-12);
  // The estimate rises 1 ml in one frame: the derivative (per frame) takes kd * 1 off.
  t += kDt;
  out = c->Step({t, 75.0 * kDeg, 1.0, 200.0});
  EXPECT_NEAR(out.tilt_velocity_rad_s, o.kp * 199.0 - o.kd * 1.0, 1e-9);
}

TEST(PourController, TimeLimitTurnsUpright) {
  ControllerOptions o;
  o.max_duration_s = 2.0;
  auto c = MakeController("paper", o);
  ControllerOutput out;
  double tilt = 0.0;
  for (int i = 0; i < 30 * 3; ++i) {
    out = c->Step({i * kDt, tilt, 0.0, 100.0});
    tilt += out.tilt_velocity_rad_s * kDt;
  }
  EXPECT_EQ(out.stop_reason, "time limit");
  EXPECT_EQ(out.stop_cause, StopCause::kTimeLimit);
  EXPECT_EQ(out.phase, Phase::kReturning);
  EXPECT_LT(out.tilt_velocity_rad_s, 0.0);
}

// The toy plant with an estimator that reads no more than `ceiling_ml` (a colour network that
// saturates near a container's top), run to the end with the stall rule on or off.
struct SaturatingRun {
  ControllerOutput out;
  double poured = 0.0, stopped_at_s = -1.0;
};
SaturatingRun PourAgainstACeiling(double target_ml, double ceiling_ml, double stall_window_s) {
  ControllerOptions o;
  o.stall_window_s = stall_window_s;  // the rest of the rule as it ships
  auto c = MakeController("paper", o);
  ToyPour plant;
  SaturatingRun run;
  for (int i = 0; i < 30 * 40 && c->phase() != Phase::kDone; ++i) {
    plant.seen = std::min(plant.seen, ceiling_ml);
    run.out = plant.Step(*c, target_ml);
    if (run.stopped_at_s < 0.0 && run.out.phase == Phase::kReturning) run.stopped_at_s = plant.time;
  }
  run.poured = plant.poured;
  return run;
}

TEST(PourController, APourThatMakesNoProgressStopsBeforeTheTimeLimit) {
  // Off (the paper's controller): the estimate sits at 150 ml, the PD law tilts on, and the pour
  // runs to the time limit.
  const SaturatingRun off = PourAgainstACeiling(250.0, 150.0, 0.0);
  EXPECT_EQ(off.out.stop_cause, StopCause::kTimeLimit);
  // On: it stops within a window or so of the estimate stalling, having poured far less.
  const SaturatingRun on = PourAgainstACeiling(250.0, 150.0, 2.0);
  EXPECT_EQ(on.out.stop_cause, StopCause::kNoProgress);
  EXPECT_EQ(on.out.stop_reason.rfind("no progress: the estimate rose ", 0), 0u)
      << on.out.stop_reason;
  EXPECT_LT(on.stopped_at_s, off.stopped_at_s - 5.0);
  EXPECT_LT(on.poured, off.poured - 100.0);
  // An estimator that keeps up is never stopped by it: the target is reached as without it,
  // although the flow starts slowly while the PD law tilts (nothing has arrived yet).
  const SaturatingRun seeing = PourAgainstACeiling(250.0, 1e9, 2.0);
  EXPECT_EQ(seeing.out.stop_cause, StopCause::kTargetReached);
  EXPECT_NEAR(seeing.poured, PourAgainstACeiling(250.0, 1e9, 0.0).poured, 1e-9);
  // Nor before stall_after_rise_ml has arrived: a small target closes on slowly, and a ceiling
  // below that amount is never taken for a stall.
  const SaturatingRun small = PourAgainstACeiling(60.0, 1e9, 2.0);
  EXPECT_EQ(small.out.stop_cause, StopCause::kTargetReached);
  EXPECT_EQ(PourAgainstACeiling(250.0, ControllerOptions{}.stall_after_rise_ml - 10.0, 2.0)
                .out.stop_cause,
            StopCause::kTimeLimit);
  // The tilt condition, when asked for: a cup that must tilt 90 degrees further never stalls.
  ControllerOptions tilting;
  tilting.stall_window_s = 2.0;
  tilting.stall_min_tilt_rad = 90.0 * kDeg;
  auto c = MakeController("paper", tilting);
  ToyPour plant;
  ControllerOutput out;
  for (int i = 0; i < 30 * 40 && c->phase() != Phase::kDone; ++i) {
    plant.seen = std::min(plant.seen, 150.0);
    out = plant.Step(*c, 250.0);
  }
  EXPECT_EQ(out.stop_cause, StopCause::kTimeLimit);
  ControllerOptions bad;
  bad.stall_window_s = -1.0;
  EXPECT_THROW_WITH(MakeController("paper", bad), InputError, "stall_window_s");
  bad.stall_window_s = 2.0;
  bad.stall_min_rise_ml = 0.0;
  EXPECT_THROW_WITH(MakeController("paper", bad), InputError, "stall_min_rise_ml");
}

TEST(PourController, AbortReturnsUprightWithTheReason) {
  auto c = MakeController("predictive");
  c->Step({0.0, 75.0 * kDeg, 0.0, 100.0});
  c->Abort(StopCause::kSafety, "frames stopped");
  const auto out = c->Step({kDt, 80.0 * kDeg, 0.0, 100.0});
  EXPECT_EQ(out.phase, Phase::kReturning);
  EXPECT_EQ(out.stop_reason, "frames stopped");
  EXPECT_EQ(out.stop_cause, StopCause::kSafety);
  EXPECT_LT(out.tilt_velocity_rad_s, 0.0);
  // A later abort does not replace the first reason, nor its cause.
  c->Abort(StopCause::kFault, "something else");
  const auto later = c->Step({2 * kDt, 70.0 * kDeg, 0.0, 100.0});
  EXPECT_EQ(later.stop_reason, "frames stopped");
  EXPECT_EQ(later.stop_cause, StopCause::kSafety);
}

// Once upright the cup is held there: a robot that carried a late command past upright (the
// ROS rig under load, 2 degrees over) is brought back, in either direction, and one within the
// tolerance is left still.
TEST(PourController, HoldsTheCupUprightOnceDone) {
  for (const char* name : {"paper", "predictive"}) {
    SCOPED_TRACE(name);
    auto c = MakeController(name);
    c->Step({0.0, 75.0 * kDeg, 0.0, 100.0});
    c->Abort(StopCause::kSafety, "frames stopped");
    ASSERT_EQ(c->Step({kDt, 0.5 * kDeg, 0.0, 100.0}).phase, Phase::kDone);
    EXPECT_EQ(c->Step({2 * kDt, 0.5 * kDeg, 0.0, 100.0}).tilt_velocity_rad_s, 0.0);
    const auto past = c->Step({3 * kDt, -2.0 * kDeg, 0.0, 100.0});
    EXPECT_EQ(past.phase, Phase::kDone);
    EXPECT_GT(past.tilt_velocity_rad_s, 0.0);
    EXPECT_LT(c->Step({4 * kDt, 2.0 * kDeg, 0.0, 100.0}).tilt_velocity_rad_s, 0.0);
    EXPECT_EQ(c->Step({5 * kDt, -0.5 * kDeg, 0.0, 100.0}).tilt_velocity_rad_s, 0.0);
    EXPECT_EQ(c->Step({6 * kDt, -0.5 * kDeg, 0.0, 100.0}).stop_reason, "frames stopped");
  }
}

TEST(PourController, PredictiveStopsEarlierByWhatIsStillToCome) {
  // The same plant, both controllers: the predictive one stops while the estimate is below the
  // target, and the poured amount ends nearer the target.
  double final_error[2];
  double estimate_at_stop[2];
  int k = 0;
  for (const char* name : {"paper", "predictive"}) {
    auto c = MakeController(name);
    ToyPour plant;
    estimate_at_stop[k] = -1;
    for (int i = 0; i < 30 * 40 && c->phase() != Phase::kDone; ++i) {
      const auto out = plant.Step(*c, 150.0);
      if (out.phase == Phase::kReturning && estimate_at_stop[k] < 0)
        estimate_at_stop[k] = plant.seen;
    }
    for (int i = 0; i < 60; ++i)
      plant.Step(*c, 150.0);  // what was on its way arrives
    final_error[k] = plant.poured - 150.0;
    ++k;
  }
  EXPECT_LT(estimate_at_stop[1], 150.0);
  EXPECT_GT(final_error[0], final_error[1]);
  EXPECT_LT(std::abs(final_error[1]), std::abs(final_error[0]));
}

TEST(PourController, AStopOffsetStopsThatFarShortOfTheTarget) {
  for (const char* name : {"paper", "predictive"}) {
    SCOPED_TRACE(name);
    double at_stop[2];
    for (int k = 0; k < 2; ++k) {
      ControllerOptions o;
      o.stop_offset_ml = k == 0 ? 0.0 : 12.0;
      auto c = MakeController(name, o);
      ToyPour plant;
      at_stop[k] = -1;
      for (int i = 0; i < 30 * 40 && c->phase() != Phase::kDone; ++i) {
        const auto out = plant.Step(*c, 150.0);
        // What the rule held against the target (the predictive one adds what is to come).
        if (out.phase == Phase::kReturning && at_stop[k] < 0) at_stop[k] = out.predicted_ml;
      }
      ASSERT_GT(at_stop[k], 0.0);
    }
    // The toy's estimate moves about a millilitre per period when it stops.
    EXPECT_NEAR(at_stop[0] - at_stop[1], 12.0, 1.5);
  }
  ControllerOptions o;
  o.stop_offset_ml = 150.0;
  EXPECT_THROW_WITH(MakeController("paper", o), InputError, "stop_offset_ml");
}

TEST(StopModel, GivesAContainersOffsetOrTheOverallOneAndRefusesBadFiles) {
  testing::TempDir tmp;
  StopModel m;
  m.controller = "paper";
  m.bins = 100;
  m.all = {-3.5, 0.0, 30};
  m.per_container["tan_mug"] = {-6.0, 0.1, 10};
  m.provenance = "test";
  m.Save(tmp / "stop.json");
  const StopModel back = StopModel::Load(tmp / "stop.json");
  EXPECT_DOUBLE_EQ(back.OffsetFor("tan_mug", 100.0), 4.0);
  EXPECT_DOUBLE_EQ(back.OffsetFor("a mug it never saw", 100.0), -3.5);
  // The line: least squares, flat through one target's mean.
  const StopModel::Entry line =
      StopModel::Fit({{100, -8}, {200, 2}, {300, 12}, {200, 4}, {200, 0}});
  EXPECT_NEAR(line.per_ml, 0.1, 1e-12);
  EXPECT_NEAR(line.At(200.0), 2.0, 1e-12);
  EXPECT_EQ(line.pours, 5);
  const StopModel::Entry flat = StopModel::Fit({{150, 3}, {150, 5}});
  EXPECT_DOUBLE_EQ(flat.per_ml, 0.0);
  EXPECT_DOUBLE_EQ(flat.At(999.0), 4.0);
  EXPECT_EQ(back.all.pours, 30);
  EXPECT_EQ(back.provenance, "test");
  EXPECT_NO_THROW(back.CheckFits("paper", 100, false));
  EXPECT_THROW_WITH(back.CheckFits("paper", 20, false), InputError, "100 bins", "20 bins");
  EXPECT_THROW_WITH(back.CheckFits("predictive", 100, false), InputError, "paper controller");
  // A model fitted on the bin-stepped estimate is refused for one read between the steps, and
  // the other way round; a model from before the field existed was fitted on the steps.
  EXPECT_THROW_WITH(back.CheckFits("paper", 100, true), InputError, "100 bins;",
                    "100 bins read between steps");
  StopModel between = m;
  between.interpolate_steps = true;
  between.Save(tmp / "between.json");
  EXPECT_NO_THROW(StopModel::Load(tmp / "between.json").CheckFits("paper", 100, true));
  EXPECT_THROW_WITH(StopModel::Load(tmp / "between.json").CheckFits("paper", 100, false),
                    InputError, "fitted for the paper controller with 100 bins read between steps");
  // Fitted on the thermal labels' pours: refused for a model-free pour, and a model fitted on one
  // volume network's pours is refused for another's.
  EXPECT_THROW_WITH(back.CheckFits("paper", 100, false, "model-free", "mf-det on detector-lstm-ft"),
                    InputError, "fitted on pours of the model-based-thermal estimator;",
                    "uses the model-free (mf-det on detector-lstm-ft) estimator");
  StopModel free = m;
  free.estimator = "model-free";
  free.networks = "mf-det on detector-lstm-ft";
  free.Save(tmp / "free.json");
  const StopModel free_back = StopModel::Load(tmp / "free.json");
  EXPECT_EQ(free_back.networks, "mf-det on detector-lstm-ft");
  EXPECT_NO_THROW(
      free_back.CheckFits("paper", 100, false, "model-free", "mf-det on detector-lstm-ft"));
  EXPECT_THROW_WITH(
      free_back.CheckFits("paper", 100, false, "model-free", "mf-rgb on detector-lstm-ft"),
      InputError, "(mf-det on detector-lstm-ft) estimator;", "(mf-rgb on detector-lstm-ft)");
  EXPECT_THROW_WITH(free_back.CheckFits("paper", 100, false), InputError,
                    "uses the model-based-thermal estimator");
  // Fitted on pours the no-progress rule could stop: refused for pours without it, and back.
  StopModel stalled = free;
  stalled.no_progress_s = 2.0;
  stalled.Save(tmp / "stalled.json");
  const StopModel stalled_back = StopModel::Load(tmp / "stalled.json");
  EXPECT_EQ(stalled_back.no_progress_s, 2.0);
  EXPECT_NO_THROW(
      stalled_back.CheckFits("paper", 100, false, "model-free", "mf-det on detector-lstm-ft", 2.0));
  EXPECT_THROW_WITH(
      stalled_back.CheckFits("paper", 100, false, "model-free", "mf-det on detector-lstm-ft"),
      InputError, "with the no-progress rule at 2.0 s;", "this pour has no no-progress rule");
  EXPECT_THROW_WITH(
      free_back.CheckFits("paper", 100, false, "model-free", "mf-det on detector-lstm-ft", 2.0),
      InputError, "fitted on pours with no no-progress rule");
  // A model from before the fields existed was fitted on the bin steps and the thermal labels.
  nlohmann::json old = m.ToJson();
  old.erase("interpolate_steps");
  old.erase("estimator");
  old.erase("networks");
  old.erase("no_progress_s");
  std::ofstream(tmp / "old.json") << old.dump();
  EXPECT_FALSE(StopModel::Load(tmp / "old.json").interpolate_steps);
  EXPECT_EQ(StopModel::Load(tmp / "old.json").estimator, "model-based-thermal");
  EXPECT_NO_THROW(StopModel::Load(tmp / "old.json").CheckFits("paper", 100, false));
  // Read between steps, the model is format version 2, so a build that knows only version 1
  // refuses it; the version and the field must agree.
  EXPECT_EQ(between.ToJson()["format_version"], 2);
  EXPECT_EQ(m.ToJson()["format_version"], 1);
  nlohmann::json mixed = between.ToJson();
  mixed["format_version"] = 1;
  std::ofstream(tmp / "mixed.json") << mixed.dump();
  EXPECT_THROW_WITH(StopModel::Load(tmp / "mixed.json"), InputError, "format_version");
  auto write = [&](const nlohmann::json& j) {
    std::ofstream(tmp / "bad.json") << j.dump();
    return tmp / "bad.json";
  };
  nlohmann::json j = m.ToJson();
  j["per_container"]["tan_mug"]["offset_ml"] = 1e6;
  EXPECT_THROW_WITH(StopModel::Load(write(j)), InputError, "per_container.tan_mug.offset_ml",
                    "[-100, 100]");
  j = m.ToJson();
  j["format"] = "something else";
  EXPECT_THROW_WITH(StopModel::Load(write(j)), InputError, "format");
  j = m.ToJson();
  j["all"].erase("pours");
  EXPECT_THROW_WITH(StopModel::Load(write(j)), InputError, "all.pours");
  EXPECT_THROW_WITH(StopModel::Load(tmp / "missing.json"), InputError, "cannot open");
  // The predictive controller's lead: a model fitted under one is refused under another, and for
  // the paper's controller, which has none; a predictive model saved before the field ran with
  // the default lead; a lead for the paper's controller is malformed.
  StopModel led = m;
  led.controller = "predictive";
  led.lead_s = 0.7;
  led.Save(tmp / "led.json");
  const StopModel led_back = StopModel::Load(tmp / "led.json");
  ASSERT_TRUE(led_back.lead_s.has_value());
  EXPECT_DOUBLE_EQ(*led_back.lead_s, 0.7);
  EXPECT_NO_THROW(
      led_back.CheckFits("predictive", 100, false, "model-based-thermal", "", 0.0, 0.7));
  EXPECT_THROW_WITH(
      led_back.CheckFits("predictive", 100, false, "model-based-thermal", "", 0.0, 1.1), InputError,
      "with a lead of 0.7 s;", "this pour has a lead of 1.1 s");
  EXPECT_THROW_WITH(led_back.CheckFits("predictive", 100, false), InputError,
                    "this pour has no lead");
  EXPECT_FALSE(back.lead_s.has_value());
  EXPECT_THROW_WITH(back.CheckFits("paper", 100, false, "model-based-thermal", "", 0.0, 0.7),
                    InputError, "fitted on pours with no lead;");
  // Version 3 says a lead, so that a build from before the lead refuses the model rather than
  // applying it at its own; a lead in an older version, or a version 3 without one, is malformed.
  EXPECT_EQ(led.ToJson()["format_version"], 3);
  j = led.ToJson();
  j.erase("lead_s");
  EXPECT_THROW_WITH(StopModel::Load(write(j)), InputError, "lead_s", "version 3");
  j["format_version"] = 1;
  EXPECT_DOUBLE_EQ(StopModel::Load(write(j)).lead_s.value_or(-1.0), ControllerOptions{}.lead_s);
  j["lead_s"] = 0.7;
  EXPECT_THROW_WITH(StopModel::Load(write(j)), InputError, "format_version",
                    "3 for a model with a lead");
  j = m.ToJson();
  j["format_version"] = 3;
  j["lead_s"] = 0.7;
  EXPECT_THROW_WITH(StopModel::Load(write(j)), InputError, "lead_s", "paper controller");
  StopModel led_between = led;  // a lead and the estimate read between the steps
  led_between.interpolate_steps = true;
  led_between.Save(tmp / "led_between.json");
  EXPECT_TRUE(StopModel::Load(tmp / "led_between.json").interpolate_steps);
  j = led.ToJson();
  j["lead_s"] = -1.0;
  EXPECT_THROW_WITH(StopModel::Load(write(j)), InputError, "lead_s", "0..10 s");
}

TEST(PourController, RefusesBadOptionsAndNames) {
  EXPECT_THROW_WITH(MakeController("pid"), InputError, "controller 'pid'", "paper");
  ControllerOptions o;
  o.pre_tilt_rad = 2.0;
  EXPECT_THROW_WITH(MakeController("paper", o), InputError, "pre_tilt_rad");
  o = {};
  o.kd = -1.0;
  EXPECT_THROW_WITH(MakeController("paper", o), InputError, "kd");
  o = {};
  o.max_duration_s = 0.0;
  EXPECT_THROW_WITH(MakeController("paper", o), InputError, "max_duration_s");
}

}  // namespace
}  // namespace decant::control
