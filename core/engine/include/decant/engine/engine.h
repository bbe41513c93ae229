// The engine: the paper's closed loop on its own thread, one iteration per camera frame.
//
//   frame -> (once per pour) container localisation -> liquid detection -> volume observation
//         -> HMM filter -> safety supervisor -> pour controller -> robot command -> recording
//
// Stages are chosen in EngineOptions (the detector: the thermal labeller or a colour network; the
// estimator: model-based on either, or model-free on a network's), and tests may inject their own
// (EngineParts). Commands come in through a
// thread-safe queue (Post); the latest state goes out through a mailbox (Latest) that the loop
// fills and never waits on, so a slow consumer misses snapshots but never slows the loop. Every
// pour is recorded as a sequence (the dataset format) with control.csv beside it: per frame, the
// estimate the controller was given (estimate_ml) and the filter's own (filter_ml), the
// controller's state and the command.
//
// When no frame comes within frame_wait_s, the loop still runs its checks and keeps commanding the
// robot from its joint state, so a pour whose cameras fall silent stops and turns upright. The
// estimator never sees the simulator: it gets frames and joint states only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

#include "decant/control/pour_controller.h"
#include "decant/control/safety.h"
#include "decant/estimation/estimator.h"
#include "decant/estimation/hmm.h"
#include "decant/estimation/model_based.h"
#include "decant/estimation/step_interpolator.h"
#include "decant/geometry/container.h"
#include "decant/perception/container_locator.h"
#include "decant/perception/liquid_detector.h"
#include "decant/perception/thermal_labels.h"
#include "decant/robot/robot_interface.h"
#include "decant/sensors/frame_source.h"
#include "decant/stages/stages.h"

namespace decant::engine {

// The detector stage: the thermal labeller, or one of the paper's colour networks (a model
// directory in EngineOptions::detector_model). Its family (perception/liquid_detector.h) defines
// the choice.
using perception::DetectorKind;
using perception::DetectorKindFromString;
using perception::IsNetwork;
using perception::ToString;

// The volume estimator, by the paper's names; its family (estimation/estimator.h) defines it.
using estimation::EstimatorKind;
using estimation::EstimatorKindFromString;
using estimation::ToString;

// The controller's stall rule (control::ControllerOptions::stall_window_s) by default for an
// estimator: on (2 s) for the colour networks, whose estimate can stop rising while the target
// fills (a network reads no more than its training pours held), off for the thermal labels,
// whose estimate follows the liquid to the top (the paper's loop, as it was measured).
double DefaultNoProgressS(EstimatorKind estimator);

// The source's outflow prior a pour gets unless told otherwise (stages::StageOptions::outflow):
// the simulated rig's cup's, resources/sim/outflow.json, for a model-free pour in the simulator;
// none otherwise (the shipped prior describes the simulator's cup, not a real one, and the
// model-based estimators are the paper's filter). Empty: none.
std::filesystem::path DefaultOutflow(EstimatorKind estimator, bool simulated);
// The observation's scale that goes with an outflow prior (or 1, the paper's, without one).
double DefaultLikelihoodScale(const std::filesystem::path& outflow);
// The filter's bins over 0-400 ml that go with it: with an outflow prior 100 of 4 ml (the volume
// network's own classes; a prior that moves the volume a few ml a frame would smear across 20 ml
// bins, each frame's fraction of a bin moving a fraction of the mass), else the paper's 20.
int DefaultBins(const std::filesystem::path& outflow);

struct EngineOptions;
// The stall rule's window a pour with these options runs with: EngineOptions::no_progress_s, or
// the estimator's default.
double NoProgressS(const EngineOptions& options);
// The lead a pour with these options runs with: the predictive controller's
// (control::ControllerOptions::lead_s); none for the paper's, which stops at the estimate itself.
std::optional<double> LeadS(const EngineOptions& options);

// The stages' choices and settings (detector, detector_model, roi, estimator, volume_model, bins,
// table, transition, labels, stream_filter_px) are stages::StageOptions' fields: the registry
// builds the pour's stages from them. The thermal detector goes with model-based-thermal, a
// network detector with model-based-detector or model-free.
struct EngineOptions : stages::StageOptions {
  std::string controller = "paper";  // "paper" or "predictive"
  // Every field but stall_window_s, which the engine sets from NoProgressS(*this).
  control::ControllerOptions control;
  // The controller's stall rule's window (ControllerOptions::stall_window_s; 0 off); unset: the
  // estimator's default, DefaultNoProgressS.
  std::optional<double> no_progress_s;
  control::SafetyOptions safety;
  // The controller reads the volume between the filter's bin steps (estimation::StepInterpolator:
  // the edge last crossed plus the flow since); off, the filter's mean, as the paper did.
  bool interpolate_steps = false;
  estimation::StepInterpolatorOptions interpolation;
  perception::LocatorOptions locator;
  double wrist_upright_rad = 0.0;  // the wrist joint angle at which the source cup is upright
  double frame_wait_s = 0.1;       // one iteration waits this long for a frame; (0, 1]
  int max_skipped_frames = 15;     // unusable observations in a row that lose the estimate; >= 1
  double settle_s = 1.5;           // recording goes on this long after upright; [0, 10]
  // A robot that cannot be moved (silent, disabled or faulted) for this long ends the pour, with
  // the tilt it was left at in the outcome's error: nothing here re-enables a robot. [0.5, 600]
  double robot_lost_s = 10.0;
  int png_compression = -1;           // for recordings, 0..9; -1 the fast default
  std::size_t max_record_queue = 90;  // frames waiting for the disk before the loop waits

  void Validate() const;  // throws InputError naming the field
};

struct PourRequest {
  std::shared_ptr<const geometry::Container> container;  // the target; required
  double target_ml = 0.0;
  // What the operator says is in the source: recorded, and read by the outflow prior (0: not said,
  // which a pour with a prior refuses).
  double initial_ml = 0.0;
  std::string source_container_id;
  std::filesystem::path sequence;  // where to record; empty: no recording
  bool overwrite = false;
  std::optional<std::uint64_t> seed;  // of the simulated scene, for the record
};

struct Command {
  enum class Type { kStartPour, kSetTarget, kStop, kEmergencyStop };
  Type type = Type::kStop;
  std::shared_ptr<const PourRequest> pour;  // kStartPour
  double target_ml = 0.0;                   // kSetTarget
};

enum class EngineState { kIdle, kLocating, kPouring, kSettling };
const char* ToString(EngineState state);

// Milliseconds spent per stage in one iteration (0 for stages that did not run).
struct StageTimes {
  double locate_ms = 0.0;  // once per pour
  double detect_ms = 0.0;
  // The observation and the filter together: an estimator (VolumeEstimator::Update) is one step.
  double observe_ms = 0.0;
  double control_ms = 0.0;
  double command_ms = 0.0;
  double record_ms = 0.0;
  double total_ms = 0.0;  // frame arrival to robot command
};

struct PourOutcome {
  std::string stop_reason;  // "target reached", "time limit", "no progress: ...", or what the
                            // supervisor said
  control::StopCause stop_cause = control::StopCause::kNone;  // the same, for code to branch on
  bool safety_stop = false;  // the supervisor, not the controller, ended it
  double duration_s = 0.0;   // from the start of the pour to upright
  double max_tilt_rad = 0.0;
  double final_estimate_ml = 0.0;
  double target_ml = 0.0;
  int frames = 0;
  std::filesystem::path sequence;  // empty when not recorded
  std::string error;               // set when the pour could not run (no container found, ...)
  // What the recording's last frame holds, for evaluation only: the simulator's truth and the
  // scale's last reading. The loop never reads these.
  std::optional<double> recorded_target_ml, recorded_spilled_ml, last_scale_ml;
};

struct Snapshot {
  int frame_index = -1;  // of the frame source; -1 before the first
  double time_s = 0.0;
  double pour_time_s = 0.0;  // since the pour started (0 when idle)
  EngineState state = EngineState::kIdle;
  control::ControllerOutput control;
  double target_ml = 0.0;
  double tilt_rad = 0.0;
  double command_rad_s = 0.0;
  estimation::Estimate estimate;
  std::vector<double> posterior;  // over the bins; empty when not pouring
  estimation::VolumeBins bins;
  cv::Mat rgb;       // the frame's, BGR
  cv::Mat thermal;   // raw counts
  cv::Mat depth_mm;  // CV_16UC1, registered to RGB
  // The simulator's truth, when the source is simulated: for display and evaluation, as the
  // recording keeps it; the engine's stages never read it.
  std::optional<sensors::FrameTruth> truth;
  cv::Matx33d thermal_to_rgb = cv::Matx33d::zeros();  // the detector's registration; 0 if none
  sensors::ThermalScale thermal_scale;
  cv::Mat labels;   // liquid detections in RGB pixels, CV_8UC1
  cv::Mat regions;  // the located container, as LocateResult::regions
  StageTimes stages;
  std::string message;  // the latest notable event, for a status line
  int pours_finished = 0;
  std::optional<PourOutcome> last_outcome;
};

// The stages, for injecting other implementations (tests). Their interfaces live with their
// families: the detector's in perception, the estimator's in estimation.
using Detector = perception::LiquidDetector;
using VolumeEstimator = estimation::VolumeEstimator;
// What a pour's stages are built from, once the container has been located.
struct PourSetup {
  const sensors::RigDescription* rig = nullptr;
  const geometry::Container* container = nullptr;
  const perception::LocateResult* located = nullptr;
  const EngineOptions* options = nullptr;
  std::optional<double> source_ml;  // what the operator says the source held; unset: not said
};
struct EngineParts {
  std::function<std::unique_ptr<Detector>(const PourSetup&)> detector;
  std::function<std::unique_ptr<VolumeEstimator>(const PourSetup&)> estimator;
};
std::unique_ptr<Detector> MakeDetector(const PourSetup& setup);
std::unique_ptr<VolumeEstimator> MakeEstimator(const PourSetup& setup);

class Engine {
 public:
  // The source and robot must outlive the engine. Throws InputError for invalid options.
  Engine(sensors::FrameSource& frames, robot::RobotInterface& robot, const EngineOptions& options,
         EngineParts parts = {});
  ~Engine();  // stops the loop (a pour in progress is stopped safely first)
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  void Start();  // starts the loop's thread
  // Thread-safe; never blocks on the loop. A kStartPour with an invalid request is refused with an
  // InputError here, before it reaches the loop.
  void Post(Command command);
  std::shared_ptr<const Snapshot> Latest() const;
  // Blocks until `pours` pours have finished or the timeout passes (wall clock); returns the last
  // outcome, if any. Also returns when the source is finished.
  std::optional<PourOutcome> WaitForPours(int pours, double timeout_s) const;
  // Blocks until the loop has handled `frames` more frames or the timeout passes.
  void WaitForFrames(int frames, double timeout_s) const;
  void Stop();  // ends the loop; idempotent
  // The stage times of every iteration that handled a frame during the latest pour (at most its
  // latest 100000); a new pour starts them afresh.
  std::vector<StageTimes> Timings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace decant::engine
