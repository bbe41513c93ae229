#include "decant/engine/engine.h"

#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/json_file.h"
#include "decant/base/number_format.h"
#include "decant/base/resources.h"
#include "decant/base/version.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/playback.h"
#include "decant/dataset/pour_recorder.h"
#include "decant/dataset/sequence.h"
#include "decant/estimation/outflow.h"

namespace decant::engine {
namespace fs = std::filesystem;
namespace {

using Ms = std::chrono::duration<double, std::milli>;
using SteadyTime = std::chrono::steady_clock::time_point;

double MsSince(SteadyTime t0) {
  return Ms(std::chrono::steady_clock::now() - t0).count();
}

std::string Num(double v, int digits = 4) {
  return Fixed(v, digits);
}

}  // namespace

double DefaultNoProgressS(EstimatorKind estimator) {
  return estimator == EstimatorKind::kModelBasedThermal ? 0.0 : 2.0;
}

fs::path DefaultOutflow(EstimatorKind estimator, bool simulated) {
  if (estimator != EstimatorKind::kModelFree || !simulated) return {};
  return FindResourceDir() / "sim" / "outflow.json";
}

double DefaultLikelihoodScale(const fs::path& outflow) {
  return outflow.empty() ? 1.0 : estimation::kOutflowLikelihoodScale;
}

int DefaultBins(const fs::path& outflow) {
  return outflow.empty() ? estimation::VolumeBins{}.count : 100;
}

double NoProgressS(const EngineOptions& options) {
  return options.no_progress_s.value_or(DefaultNoProgressS(options.estimator));
}

std::optional<double> LeadS(const EngineOptions& options) {
  if (options.controller != "predictive") return std::nullopt;
  return options.control.lead_s;
}

const char* ToString(EngineState state) {
  switch (state) {
    case EngineState::kIdle:
      return "idle";
    case EngineState::kLocating:
      return "locating";
    case EngineState::kPouring:
      return "pouring";
    case EngineState::kSettling:
      return "settling";
  }
  return "?";
}

void EngineOptions::Validate() const {
  // The detector and estimator, their models and the observation's settings (bins, table,
  // labels, transition, stream filter): refused here, before a pour starts.
  stages::StageOptions::Validate();
  if (controller != "paper" && controller != "predictive")
    throw InputError("controller '" + controller + "': expected 'paper' or 'predictive'");
  control.Validate();
  safety.Validate();
  locator.Validate();
  if (!(frame_wait_s > 0.0 && frame_wait_s <= 1.0))
    throw InputError("frame_wait_s = " + Num(frame_wait_s) + ": expected (0, 1]");
  if (max_skipped_frames < 1)
    throw InputError("max_skipped_frames = " + std::to_string(max_skipped_frames) +
                     ": expected >= 1");
  if (!(settle_s >= 0.0 && settle_s <= 10.0))
    throw InputError("settle_s = " + Num(settle_s) + ": expected [0, 10]");
  if (!(robot_lost_s >= 0.5 && robot_lost_s <= 600.0))
    throw InputError("robot_lost_s = " + Num(robot_lost_s) + ": expected [0.5, 600]");
  if (png_compression < -1 || png_compression > 9) {
    throw InputError("png_compression = " + std::to_string(png_compression) +
                     ": expected 0..9, or -1 for the fast default");
  }
  if (max_record_queue < 1) throw InputError("max_record_queue: expected >= 1");
  interpolation.Validate();
}

namespace {
stages::StageSetup StageSetupOf(const PourSetup& s) {
  return {s.rig, s.rig->calibration, s.container, s.located, s.options, s.source_ml};
}
}  // namespace

std::unique_ptr<Detector> MakeDetector(const PourSetup& setup) {
  return stages::MakeDetector(StageSetupOf(setup));
}
std::unique_ptr<VolumeEstimator> MakeEstimator(const PourSetup& setup) {
  return stages::MakeEstimator(StageSetupOf(setup));
}

// One pour in progress: its stages, controller and recording.
struct Pour {
  std::shared_ptr<const PourRequest> request;
  double target_ml = 0.0;
  perception::LocateResult located;
  std::unique_ptr<Detector> detector;
  std::unique_ptr<VolumeEstimator> estimator;
  std::unique_ptr<control::PourController> controller;
  estimation::Estimate estimate;
  double last_valid_ml = 0.0;
  std::optional<estimation::StepInterpolator> between_steps;  // EngineOptions::interpolate_steps
  double controlled_ml = 0.0;  // what the controller was given: the filter's, or between steps
  int skipped_in_row = 0;
  double start_s = 0.0;              // loop clock
  double upright_s = -1.0;           // when it came back upright
  double robot_lost_since_s = -1.0;  // when the robot last became impossible to move
  std::string record_error;          // why recording stopped; nothing more is recorded once set
  double max_tilt_rad = 0.0;
  bool safety_stop = false;
  bool estopped = false;
  std::string stop_reason;
  control::StopCause stop_cause = control::StopCause::kNone;
  std::unique_ptr<dataset::PourRecorder> recorder;  // when the pour is recorded
  std::optional<sensors::FrameTruth> last_truth;
  std::optional<double> last_scale_ml;
  cv::Mat last_labels;
  control::ControllerOutput last_output;
  double last_tilt = 0.0;
  double pour_time_s = 0.0;
};

struct Engine::Impl {
  sensors::FrameSource& frames;
  robot::RobotInterface& robot;
  EngineOptions options;
  EngineParts parts;
  control::SafetySupervisor safety;

  std::thread thread;
  std::atomic<bool> quit{false};
  mutable std::mutex mutex;  // guards everything below
  mutable std::condition_variable changed;
  std::deque<Command> commands;
  std::shared_ptr<const Snapshot> latest = std::make_shared<Snapshot>();
  int frames_seen = 0;
  int pours_finished = 0;
  bool source_finished = false;
  std::optional<PourOutcome> last_outcome;
  std::deque<StageTimes> timings;

  // Loop-thread state.
  EngineState state = EngineState::kIdle;
  std::unique_ptr<Pour> pour;
  std::optional<double> last_frame_s;
  std::string message;
  double last_command = 0.0;
  // The loop's time line. Safety compares the source's clock with itself (`now`, which may jump
  // back: a bag's or a restarted simulator's clock); the controller, the recording and the
  // settling run on `loop_now`, which never goes back, so that a recording stays in time order.
  std::optional<double> last_raw_s;
  double clock_offset_s = 0.0;
  double loop_now = 0.0;
  double clock_back_s = 0.0;  // how far the clock went back at this iteration; 0 mostly
  // The last joint state's stamp: a jump back shows in whichever of the rig's stamps comes first,
  // and over ROS a joint state stamped after the jump can arrive before the /clock that makes it.
  std::optional<double> last_joint_stamp_s;

  Impl(sensors::FrameSource& f, robot::RobotInterface& r, const EngineOptions& o, EngineParts p)
      : frames(f), robot(r), options(o), parts(std::move(p)), safety(o.safety) {
    if (!parts.detector) parts.detector = MakeDetector;
    if (!parts.estimator) parts.estimator = MakeEstimator;
  }

  void Run();
  void HandleCommands();
  void BeginPour(std::shared_ptr<const PourRequest> request);
  void Locate(const sensors::Frame& frame, StageTimes* times);
  void PourStep(const std::optional<sensors::Frame>& frame, double now, SteadyTime arrival,
                StageTimes* times);
  void AdvanceClock(double raw);
  void OpenRecording();
  void Record(const std::optional<sensors::Frame>& frame, const control::ControllerOutput& out,
              double tilt, double command, double now);
  // Ends the pour and publishes its outcome. `error` says why it could not go on, and `cause`
  // classifies it, when the controller did not end it.
  void FinishPour(const std::string& error = "",
                  control::StopCause cause = control::StopCause::kFault);
  void Publish(const std::optional<sensors::Frame>& frame, const control::ControllerOutput& out,
               double tilt, const StageTimes& times);
};

void Engine::Impl::Run() {
  while (!quit) {
    HandleCommands();
    std::optional<sensors::Frame> frame;
    try {
      frame = frames.Next(options.frame_wait_s);
    } catch (const std::exception& e) {
      message = std::string("frame source: ") + e.what();
    }
    const SteadyTime arrival = std::chrono::steady_clock::now();
    const double now = frames.clock().Now();
    AdvanceClock(now);
    if (frame) last_frame_s = now;
    StageTimes times;
    control::ControllerOutput out;
    double tilt = 0.0;
    if (auto w = robot.Wrist()) tilt = w->position_rad - options.wrist_upright_rad;
    try {
      if (state == EngineState::kLocating && frame) Locate(*frame, &times);
      if (pour && (state == EngineState::kPouring || state == EngineState::kSettling)) {
        PourStep(frame, now, arrival, &times);
      }
    } catch (const std::exception& e) {
      // Nothing may escape the loop: whatever went wrong stops the pour safely.
      message = std::string("pour stopped: ") + e.what();
      if (pour && pour->controller) {
        pour->controller->Abort(control::StopCause::kFault, message);
        pour->safety_stop = true;
      } else if (pour) {
        FinishPour(message);
      }
    }
    Publish(frame, out, tilt, times);
    {
      std::lock_guard lock(mutex);
      if (frame && times.total_ms > 0.0) {
        timings.push_back(times);
        if (timings.size() > 100000) timings.pop_front();
      }
      if (frame) ++frames_seen;
      source_finished = frames.finished();
    }
    changed.notify_all();
    if (frames.finished() && !pour) break;
  }
  if (pour) {
    robot.SafeStop();
    FinishPour("engine stopped", control::StopCause::kEngineStopped);
  }
  {
    std::lock_guard lock(mutex);
    source_finished = true;
  }
  changed.notify_all();
}

void Engine::Impl::AdvanceClock(double raw) {
  clock_back_s = 0.0;
  if (last_raw_s && raw < *last_raw_s) {
    clock_back_s = *last_raw_s - raw;
    // The loop's time goes on one frame period later, as if the clock had not jumped.
    clock_offset_s += clock_back_s + 1.0 / frames.rig().frame_rate_hz;
  }
  last_raw_s = raw;
  loop_now = raw + clock_offset_s;
}

void Engine::Impl::HandleCommands() {
  std::deque<Command> pending;
  {
    std::lock_guard lock(mutex);
    pending.swap(commands);
  }
  for (Command& c : pending) {
    switch (c.type) {
      case Command::Type::kStartPour:
        if (pour) {
          message = "a pour is already running; start refused";
        } else {
          BeginPour(c.pour);
        }
        break;
      case Command::Type::kSetTarget:
        if (pour) {
          pour->target_ml = c.target_ml;
          message = "target set to " + Num(c.target_ml, 0) + " ml";
        }
        break;
      case Command::Type::kStop:
        if (pour && pour->controller)
          pour->controller->Abort(control::StopCause::kOperator, "operator stop");
        if (pour && !pour->controller)
          FinishPour("operator stop before the pour began", control::StopCause::kOperator);
        break;
      case Command::Type::kEmergencyStop:
        robot.SafeStop();
        message = "emergency stop";
        if (pour) {
          pour->estopped = true;
          pour->safety_stop = true;
          pour->stop_reason = "emergency stop";
          pour->stop_cause = control::StopCause::kEmergencyStop;
          if (pour->controller)
            pour->controller->Abort(control::StopCause::kEmergencyStop, "emergency stop");
          FinishPour();
        }
        break;
    }
  }
}

void Engine::Impl::BeginPour(std::shared_ptr<const PourRequest> request) {
  pour = std::make_unique<Pour>();
  pour->request = std::move(request);
  pour->target_ml = pour->request->target_ml;
  {
    // Each pour's own stage times: an engine that pours for months keeps one pour's, not every
    // frame it ever timed (64 bytes a frame grew a 100-pour soak by about 6 MB).
    std::lock_guard lock(mutex);
    timings.clear();
    timings.shrink_to_fit();
  }
  state = EngineState::kLocating;
  message = "locating " + pour->request->container->definition().id;
}

void Engine::Impl::Locate(const sensors::Frame& frame, StageTimes* times) {
  const auto t0 = std::chrono::steady_clock::now();
  const sensors::RigDescription& rig = frames.rig();
  // The model-free estimator reads only where the container is (its crop), so it is found
  // without its mesh: the pour needs no model of the target. The others fit the mesh.
  pour->located =
      options.estimator == EstimatorKind::kModelFree
          ? perception::LocateWithoutMesh(frame.depth_mm, rig.depth, rig.rgb, options.locator)
          : perception::LocateContainer(frame.depth_mm, rig.depth, *pour->request->container,
                                        rig.rgb, options.locator);
  times->locate_ms = MsSince(t0);
  if (!pour->located.ok()) {
    FinishPour("container not found: " + pour->located.message);
    return;
  }
  PourSetup setup{&rig, pour->request->container.get(), &pour->located, &options, std::nullopt};
  if (pour->request->initial_ml > 0.0) setup.source_ml = pour->request->initial_ml;
  pour->detector = parts.detector(setup);
  pour->estimator = parts.estimator(setup);
  control::ControllerOptions control = options.control;
  control.stall_window_s = NoProgressS(options);
  pour->controller = control::MakeController(options.controller, control);
  if (options.interpolate_steps) pour->between_steps.emplace(options.bins, options.interpolation);
  pour->start_s = loop_now;
  if (!robot.Enable(1.0)) {
    FinishPour("robot would not enable");
    return;
  }
  if (!pour->request->sequence.empty()) {
    try {
      OpenRecording();
    } catch (const std::exception& e) {
      // Nothing has moved yet: the pour ends here, naming why (a sequence that already exists,
      // say), rather than locating again on the next frame.
      FinishPour(std::string("recording: ") + e.what(), control::StopCause::kRecording);
      return;
    }
  }
  state = EngineState::kPouring;
  message = "pouring " + Num(pour->target_ml, 0) + " ml into " +
            pour->request->container->definition().id;
}

void Engine::Impl::PourStep(const std::optional<sensors::Frame>& frame, double now,
                            SteadyTime arrival, StageTimes* times) {
  Pour& p = *pour;
  // Perception and estimation, when there is a frame.
  if (frame) {
    auto t = std::chrono::steady_clock::now();
    const cv::Mat labels = p.detector->Detect(*frame);
    times->detect_ms = MsSince(t);
    t = std::chrono::steady_clock::now();
    p.estimate = p.estimator->Update(labels, *frame);
    times->observe_ms = MsSince(t);  // the observation and the filter together
    p.skipped_in_row = p.estimate.skipped ? p.skipped_in_row + 1 : 0;
    if (p.estimate.valid && std::isfinite(p.estimate.mean_ml)) p.last_valid_ml = p.estimate.mean_ml;
    if (p.between_steps) p.between_steps->Observe(loop_now - p.start_s, p.estimate);
    p.last_labels = labels;
  }
  // Safety, then control.
  auto t = std::chrono::steady_clock::now();
  const robot::RobotState rs = robot.State();
  const std::optional<robot::JointState> wrist = robot.Wrist();
  control::SafetyInput in;
  in.now_s = now;
  in.last_frame_s = last_frame_s;
  in.estimate_valid = p.estimate.valid && p.skipped_in_row < options.max_skipped_frames;
  in.estimate_ml = p.estimate.mean_ml;
  in.spread_ml = p.estimate.spread_ml;
  if (wrist) in.joint_state_s = wrist->stamp_s;
  in.robot_enabled = rs.enabled;
  if (rs.error || rs.stopped)
    in.robot_fault = rs.message.empty() ? (rs.stopped ? "e-stop asserted" : "error") : rs.message;
  in.clock_back_s = clock_back_s;
  if (wrist) {
    if (last_joint_stamp_s && wrist->stamp_s < *last_joint_stamp_s)
      in.clock_back_s = std::max(in.clock_back_s, *last_joint_stamp_s - wrist->stamp_s);
    last_joint_stamp_s = wrist->stamp_s;
  }
  control::SafetyVerdict verdict = safety.Check(in);
  if (verdict.reason.rfind("frames stopped", 0) == 0) {
    if (const std::string which = frames.StallReport(); !which.empty())
      verdict.reason += ": " + which;
  }
  const control::Phase phase = p.controller->phase();
  if (verdict.stop && (phase == control::Phase::kPreTilt || phase == control::Phase::kPouring)) {
    p.controller->Abort(control::StopCause::kSafety, verdict.reason);
    p.safety_stop = true;
    message = "safety stop: " + verdict.reason;
  }
  const double tilt = wrist ? wrist->position_rad - options.wrist_upright_rad : 0.0;
  p.controlled_ml = p.between_steps ? p.between_steps->At(loop_now - p.start_s, p.last_valid_ml)
                                    : p.last_valid_ml;
  const control::ControllerOutput out =
      p.controller->Step({loop_now - p.start_s, tilt, p.controlled_ml, p.target_ml});
  times->control_ms = MsSince(t);
  p.max_tilt_rad = std::max(p.max_tilt_rad, tilt);
  // The command, made safe; none when the robot cannot be reached (it holds by itself).
  t = std::chrono::steady_clock::now();
  double command = 0.0;
  if (verdict.robot_unreachable || !wrist) {
    robot.SafeStop();
    if (p.robot_lost_since_s < 0.0) p.robot_lost_since_s = loop_now;
    if (loop_now - p.robot_lost_since_s >= options.robot_lost_s) {
      // Nothing can turn the cup upright: end the pour, and say how it was left.
      if (p.stop_reason.empty()) {  // a pour already ended (settling, say) keeps its reason
        p.stop_reason = verdict.stop ? verdict.reason : "robot lost";
        p.stop_cause = control::StopCause::kRobotLost;
      }
      p.safety_stop = true;
      FinishPour("the robot could not be moved for " + Num(options.robot_lost_s, 1) + " s (" +
                 (verdict.stop ? verdict.reason : std::string("no joint state")) +
                 "); the cup was left tilted " + Num(tilt * 180.0 / M_PI, 1) +
                 " deg: turn it upright by hand");
      return;  // p is gone
    }
  } else {
    p.robot_lost_since_s = -1.0;
    command = safety.Limit(wrist->position_rad, out.tilt_velocity_rad_s,
                           1.0 / frames.rig().frame_rate_hz);
    robot.CommandWristVelocity(command);
  }
  last_command = command;
  times->command_ms = MsSince(t);
  times->total_ms = MsSince(arrival);
  t = std::chrono::steady_clock::now();
  if (p.recorder && p.record_error.empty()) {
    try {
      Record(frame, out, tilt, command, loop_now);
    } catch (const std::exception& e) {
      // The recording cannot go on (a full disk, say): stop the pour and turn the cup upright,
      // and write nothing more, so that what was recorded stays readable as it is.
      p.record_error = e.what();
      p.controller->Abort(control::StopCause::kRecording, "recording stopped: " + p.record_error);
      p.safety_stop = true;
      message = "safety stop: recording stopped: " + p.record_error;
    }
  }
  times->record_ms = MsSince(t);
  if (frame) {
    if (frame->truth) p.last_truth = frame->truth;
    if (frame->scale_ml) p.last_scale_ml = frame->scale_ml;
  }
  // Kept for Publish.
  p.pour_time_s = loop_now - p.start_s;
  p.last_output = out;
  p.last_tilt = tilt;
  if (out.phase == control::Phase::kDone) {
    if (p.upright_s < 0.0) {
      p.upright_s = loop_now;
      p.stop_reason = out.stop_reason;
      p.stop_cause = out.stop_cause;
      state = EngineState::kSettling;
    }
    if (loop_now - p.upright_s >= options.settle_s) FinishPour();  // destroys p: nothing after this
  }
}

void Engine::Impl::OpenRecording() {
  Pour& p = *pour;
  const sensors::RigDescription& rig = frames.rig();
  const geometry::Container& c = *p.request->container;
  dataset::SequenceMeta m;
  dataset::ApplyRig(rig, &m);
  m.software_version = SoftwareVersion();
  m.container_id = c.definition().id;
  m.container_name = c.definition().name;
  m.container_mesh_hash = dataset::MeshHash(c.solid().vertices, c.solid().triangles);
  m.source_container_id = p.request->source_container_id;
  m.initial_volume_ml = p.request->initial_ml;
  m.target_ml = p.target_ml;
  m.seed = p.request->seed;
  m.truth = rig.truth;
  m.producer = {{"name", "decant engine"},
                {"controller", options.controller},
                {"lead_s", OptionalJson(LeadS(options))},  // null for the paper's controller
                {"detector", ToString(options.detector)},
                {"detector_model", options.detector_model.string()},
                {"estimator", ToString(options.estimator)},
                {"bins", options.bins.count},
                {"interpolate_steps", options.interpolate_steps},
                {"no_progress_s", NoProgressS(options)},
                {"transition", options.transition.string()},  // empty: the pour prior
                {"outflow", options.outflow.string()},        // empty: none
                {"outflow_weight", options.outflow_weight},
                {"likelihood_scale", options.likelihood_scale},
                {"located_X_WR", sensors::ToRowMajor(p.located.X_WR)},
                {"located", p.located.message}};
  dataset::PourRecorderOptions ro;
  ro.writer.overwrite = p.request->overwrite;
  ro.writer.png_compression = options.png_compression;
  ro.max_queue = options.max_record_queue;
  ro.calibration = rig.calibration;
  if (!IsNetwork(options.detector)) {
    dataset::LabelsProvenance& labels = ro.labels.emplace();
    labels.method = "thermal adaptive threshold, live (the engine's detector)";
    labels.fraction = options.labels.fraction;
    labels.offset_c = options.labels.offset_c;
    labels.min_contrast_c = options.labels.min_contrast_c;
    labels.stream_filter_px = options.stream_filter_px;
    labels.calibration =
        rig.calibration.empty()
            ? std::string(perception::kCameraGeometryRegistration) + " (the rig's cameras)"
            : rig.calibration;
    labels.region = "located container";
  }
  ro.estimates_name = std::string(ToString(options.estimator)) + "-live";
  p.recorder = std::make_unique<dataset::PourRecorder>(p.request->sequence, std::move(m), ro);
}

void Engine::Impl::Record(const std::optional<sensors::Frame>& frame,
                          const control::ControllerOutput& out, double tilt, double command,
                          double now) {
  Pour& p = *pour;
  if (frame) {
    // What the detector saw becomes the sequence's labels (as `decant-cli label` would write
    // them), so that correcting a pour starts from what the robot acted on.
    const cv::Mat labels =
        p.last_labels.type() == CV_8UC1 ? p.last_labels : cv::Mat();  // a network's: none
    dataset::EstimateRow estimate;
    estimate.estimate_ml = p.estimate.median_ml;
    estimate.spread_ml = p.estimate.spread_ml;
    estimate.skipped = p.estimate.skipped;
    p.recorder->AddFrame(*frame, now - p.start_s, labels, estimate);
  }
  dataset::ControlRow row;
  row.time_s = now - p.start_s;
  row.has_frame = frame.has_value();
  row.phase = control::ToString(out.phase);
  row.target_ml = p.target_ml;
  row.estimate_ml = p.controlled_ml;
  row.spread_ml = p.estimate.spread_ml;
  row.valid = p.estimate.valid;
  row.skipped = p.estimate.skipped;
  row.tilt_rad = tilt;
  row.command_rad_s = command;
  row.error_ml = out.error_ml;
  row.estimate_rate_ml_s = out.estimate_rate_ml_s;
  row.predicted_ml = out.predicted_ml;
  row.stop_reason = out.stop_reason;
  row.filter_ml = p.estimate.mean_ml;
  p.recorder->AddControl(row);
}

void Engine::Impl::FinishPour(const std::string& error, control::StopCause cause) {
  if (!pour) return;
  Pour& p = *pour;
  PourOutcome o;
  o.error = error;
  o.stop_reason = !p.stop_reason.empty() ? p.stop_reason
                  : p.controller         ? p.last_output.stop_reason
                                         : error;
  if (o.stop_reason.empty()) o.stop_reason = error.empty() ? "engine stopped" : error;
  // The cause goes with the reason: the engine's own, else the controller's, else the caller's.
  o.stop_cause = p.stop_cause;
  if (o.stop_cause == control::StopCause::kNone && p.controller)
    o.stop_cause = p.last_output.stop_cause;
  if (o.stop_cause == control::StopCause::kNone)
    o.stop_cause = error.empty() ? control::StopCause::kEngineStopped : cause;
  o.safety_stop = p.safety_stop || !error.empty();
  o.duration_s = (p.upright_s >= 0.0 ? p.upright_s : loop_now) - p.start_s;
  if (!p.controller) o.duration_s = 0.0;
  o.max_tilt_rad = p.max_tilt_rad;
  o.final_estimate_ml = p.last_valid_ml;
  o.target_ml = p.target_ml;
  o.frames = p.recorder ? p.recorder->frames() : 0;  // queued (see PourRecorder::frames)
  if (p.last_truth) {
    o.recorded_target_ml = p.last_truth->target_ml;
    o.recorded_spilled_ml = p.last_truth->spilled_ml;
  }
  o.last_scale_ml = p.last_scale_ml;
  if (p.recorder) {
    o.sequence = p.request->sequence;
    try {
      p.recorder->Finish({{"stop_reason", o.stop_reason},
                          {"stop_cause", control::ToString(o.stop_cause)},
                          {"safety_stop", o.safety_stop},
                          {"duration_s", o.duration_s},
                          {"max_tilt_deg", o.max_tilt_rad * 180.0 / M_PI},
                          {"final_estimate_ml", o.final_estimate_ml},
                          {"target_ml", o.target_ml}},
                         o.target_ml);
    } catch (const std::exception& e) {
      o.error += std::string(o.error.empty() ? "" : "; ") + "recording: " + e.what();
    }
  }
  message = "pour finished: " + o.stop_reason;
  pour.reset();
  // The pour's stages and the recorder's queue are freed; hand back to the system what glibc
  // would keep of them, so that a lab's day of pours does not hold on to the longest queue the
  // disk ever let build (bench soak: the heap in use is flat, the resident memory was not).
#ifdef __GLIBC__
  malloc_trim(0);
#endif
  state = EngineState::kIdle;
  std::lock_guard lock(mutex);
  ++pours_finished;
  last_outcome = o;
}

void Engine::Impl::Publish(const std::optional<sensors::Frame>& frame,
                           const control::ControllerOutput& out, double tilt,
                           const StageTimes& times) {
  auto s = std::make_shared<Snapshot>();
  {
    std::lock_guard lock(mutex);
    *s = *latest;  // images carry over from the last frame when none came
    s->pours_finished = pours_finished;
    s->last_outcome = last_outcome;
  }
  if (frame) {
    s->frame_index = frame->index;
    s->time_s = frame->time_s;
    s->rgb = frame->rgb;
    s->thermal = frame->thermal;
    s->depth_mm = frame->depth_mm;
    s->truth = frame->truth;
  }
  s->state = state;
  s->message = message;
  s->thermal_scale = frames.rig().thermal_scale;
  s->stages = times;
  s->command_rad_s = last_command;
  s->bins = options.bins;
  if (pour) {
    s->control = pour->controller ? pour->last_output : out;
    s->tilt_rad = pour->controller ? pour->last_tilt : tilt;
    s->target_ml = pour->target_ml;
    s->pour_time_s = pour->pour_time_s;
    s->estimate = pour->estimate;
    if (pour->estimator) s->posterior = pour->estimator->posterior();
    s->regions = pour->located.regions;
    if (pour->detector) s->thermal_to_rgb = pour->detector->ThermalToRgb();
    if (frame) s->labels = pour->last_labels;
  } else {
    s->control = out;
    s->tilt_rad = tilt;
    s->pour_time_s = 0.0;
    s->posterior.clear();
    s->labels = cv::Mat();
  }
  std::lock_guard lock(mutex);
  latest = std::move(s);
}

Engine::Engine(sensors::FrameSource& frames, robot::RobotInterface& robot,
               const EngineOptions& options, EngineParts parts) {
  options.Validate();
  if (!frames.rig().has_thermal && !IsNetwork(options.detector)) {
    throw InputError("the rig (" + frames.name() +
                     ") has no thermal camera, and the thermal detector reads one: choose a colour "
                     "detector (--detector cnn, lstm or mf) with --estimator " +
                     ToString(EstimatorKind::kModelFree) + " or " +
                     ToString(EstimatorKind::kModelBasedDetector));
  }
  impl_ = std::make_unique<Impl>(frames, robot, options, std::move(parts));
}

Engine::~Engine() {
  Stop();
}

void Engine::Start() {
  DECANT_DEMAND(!impl_->thread.joinable());
  impl_->thread = std::thread([this] { impl_->Run(); });
}

void Engine::Post(Command command) {
  if (command.type == Command::Type::kStartPour) {
    if (!command.pour || !command.pour->container)
      throw InputError("start pour: a target container is required");
    const double capacity = command.pour->container->cavity().capacity_ml();
    if (!(std::isfinite(command.pour->target_ml) && command.pour->target_ml > 0.0 &&
          command.pour->target_ml <= capacity)) {
      throw InputError("start pour: target " + Num(command.pour->target_ml, 1) +
                       " ml; expected 0 < target <= " + Num(capacity, 1) +
                       " ml (the container's capacity)");
    }
    if (!impl_->options.outflow.empty() &&
        !(std::isfinite(command.pour->initial_ml) && command.pour->initial_ml > 0.0)) {
      throw InputError("start pour: the outflow prior '" + impl_->options.outflow.string() +
                       "' needs the volume in the source at the start (initial_ml)");
    }
    if (command.pour->target_ml > impl_->options.bins.max_ml) {
      throw InputError("start pour: target " + Num(command.pour->target_ml, 1) +
                       " ml is above the estimator's range (" + Num(impl_->options.bins.max_ml, 0) +
                       " ml)");
    }
  }
  if (command.type == Command::Type::kSetTarget &&
      !(std::isfinite(command.target_ml) && command.target_ml > 0.0)) {
    throw InputError("set target: " + Num(command.target_ml, 1) + " ml; expected > 0");
  }
  {
    std::lock_guard lock(impl_->mutex);
    impl_->commands.push_back(std::move(command));
  }
}

std::shared_ptr<const Snapshot> Engine::Latest() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->latest;
}

std::optional<PourOutcome> Engine::WaitForPours(int pours, double timeout_s) const {
  std::unique_lock lock(impl_->mutex);
  impl_->changed.wait_for(lock, std::chrono::duration<double>(timeout_s),
                          [&] { return impl_->pours_finished >= pours || impl_->source_finished; });
  return impl_->last_outcome;
}

void Engine::WaitForFrames(int frames, double timeout_s) const {
  std::unique_lock lock(impl_->mutex);
  const int goal = impl_->frames_seen + frames;
  impl_->changed.wait_for(lock, std::chrono::duration<double>(timeout_s),
                          [&] { return impl_->frames_seen >= goal || impl_->source_finished; });
}

std::vector<StageTimes> Engine::Timings() const {
  std::lock_guard lock(impl_->mutex);
  return {impl_->timings.begin(), impl_->timings.end()};
}

void Engine::Stop() {
  if (!impl_) return;
  impl_->quit = true;
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace decant::engine
