// decant-cli pour, bench pours, bench latency: the closed loop, its accuracy over the paper's
// protocol, and the engine's own latency per frame.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include <malloc.h>
#include <unistd.h>

#include "app/backends/backends.h"
#include "cli/cli_support.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"
#include "decant/base/number_format.h"
#include "decant/base/resources.h"
#include "decant/base/staged_output.h"
#include "decant/control/stop_model.h"
#include "decant/dataset/playback.h"
#include "decant/dataset/sequence.h"
#include "decant/engine/engine.h"
#include "decant/estimation/outflow.h"
#include "decant/eval/pipeline.h"
#include "decant/eval/plot.h"
#include "decant/eval/pour_budget.h"
#include "decant/learning/network_detector.h"
#include "decant/sim/closed_loop.h"
#include "decant/sim/record.h"
#include "decant/sim/sim_backend.h"
#include "decant/sim/world.h"
#include "decant/stages/stages.h"
#ifdef DECANT_HAVE_ROS
#include "decant/ros/bag_io.h"
#endif

namespace decant::cli {
namespace fs = std::filesystem;
namespace {

constexpr double kDeg = M_PI / 180.0;

struct EstimatorChoice {
  std::string estimator = ToString(estimation::EstimatorKind::kModelBasedThermal);
  std::string detector;  // default: thermal for model-based-thermal, lstm for model-based-detector
  // The estimator's network, a shipped name or a directory: the detector's under
  // model-based-detector, the volume network's under model-free.
  std::string model;
  std::string detector_model;  // the detector under model-free (default: the one the network was
                               // trained on)
  std::string controller = "paper";
  std::optional<double> lead_s;  // predictive: ControllerOptions::lead_s; unset: its default
  int stream_filter_px = 0;
  std::optional<int> bins;  // unset: engine::DefaultBins (100 with an outflow prior, else 20)
  bool interpolate_steps = false;  // the controller reads the estimate between the bin steps
  // EngineOptions::no_progress_s: the stall rule's window; 0 off; unset: the estimator's default.
  std::optional<double> no_progress_s;
  ObservationChoice observation;
  std::string stop_model;  // a StopModel JSON; empty: stop at the target
  std::string transition;  // a TransitionModel JSON; empty: the pour prior
  // An OutflowModel JSON, "none", or empty: the simulated rig's shipped prior under model-free in
  // the simulator, else none (DefaultOutflow).
  std::string outflow;
  OutflowFilterChoice filter;  // unset: kDefaultOutflowWeight, engine::DefaultLikelihoodScale
  bool no_thermal = false;     // sim: a rig with no thermal camera
};

// --no-thermal, into a simulator's configuration.
sim::SimConfig WithRig(sim::SimConfig config, const EstimatorChoice& e) {
  return app::WithThermalCamera(std::move(config), !e.no_thermal);
}

void AddEstimatorOptions(CLI::App* cmd, EstimatorChoice* e) {
  cmd->add_option("--estimator", e->estimator,
                  "Volume estimator: model-based-thermal (thermal labels, model-based HMM), "
                  "model-based-detector (a colour network's detections, model-based HMM) or "
                  "model-free (a volume network on the detections: no thermal camera, no "
                  "container model)")
      ->check(CLI::IsMember(estimation::EstimatorKindNames()))
      ->capture_default_str();
  cmd->add_option("--detector", e->detector,
                  "Liquid detector: thermal, or a colour network lstm, cnn, mf (default: what "
                  "the estimator needs)")
      ->check(CLI::IsMember(perception::DetectorKindNames()));
  cmd->add_option("--model", e->model,
                  "The estimator's network, a shipped name (decant-cli models) or a directory: "
                  "model-based-detector's detector (default " +
                      stages::DefaultDetectorModel(perception::DetectorKind::kLstm) +
                      ", or detector-<arch>), model-free's volume network (default " +
                      stages::DefaultVolumeModel() + ", the paper's choice)");
  cmd->add_option("--detector-model", e->detector_model,
                  "The colour detector under model-free (default: the one the volume network was "
                  "trained on, else detector-<arch>)");
  cmd->add_option("--controller", e->controller,
                  "paper (PD, stops at the target) or predictive (accounts for what is in flight)")
      ->check(CLI::IsMember({"paper", "predictive"}))
      ->capture_default_str();
  cmd->add_option("--lead-s", e->lead_s,
                  "predictive: stop when estimate + flow x this many seconds reaches the target "
                  "(what is in the air, the estimator's lag, what runs off while turning upright; "
                  "default " +
                      Fixed(control::ControllerOptions{}.lead_s, 1) + ")")
      ->check(CLI::Range(0.0, control::ControllerOptions::kMaxLeadS));
  cmd->add_option("--bins", e->bins,
                  "Volume bins over 0-400 ml (default: the paper's 20, of 20 ml; 100 of 4 ml with "
                  "an outflow prior)")
      ->check(CLI::Range(4, 400));
  cmd->add_option("--stream-filter-px", e->stream_filter_px,
                  "Drop detections narrower than this (the falling stream) before observing; 0 off")
      ->check(CLI::Range(0, 101))
      ->capture_default_str();
  cmd->add_flag("--interpolate-steps", e->interpolate_steps,
                "The controller reads the volume between the filter's bin steps: the bin edge the "
                "estimate last crossed plus the flow since (the rate at which it crosses edges), "
                "rather than the bin-stepped estimate itself");
  cmd->add_option("--no-progress-s", e->no_progress_s,
                  "Stop and turn upright when, once 80 ml is in the target, the estimate rises "
                  "less than 30 ml in this many seconds (the source empty, or the estimator no "
                  "longer seeing what arrives); 0 off, the paper's controller (default: 2 for "
                  "the colour estimators, 0 for model-based-thermal)")
      ->check(CLI::Range(0.0, 30.0));
  AddObservationOptions(cmd, &e->observation);
  cmd->add_option("--transition", e->transition,
                  "The filter's transition P(v_t | v_t-1), a JSON (decant-cli train-transition); "
                  "default: the pour prior (stay, or rise up to 40 ml/s)");
  cmd->add_option("--outflow", e->outflow,
                  "The source's outflow prior, a JSON (decant-cli train-outflow), or none: the "
                  "filter also carries the volume up by what the wrist's angle pours (default: "
                  "the simulated cup's, resources/sim/outflow.json, under model-free in the "
                  "simulator; none on a real rig)");
  AddOutflowFilterOptions(cmd, &e->filter);
  cmd->add_option("--stop-model", e->stop_model,
                  "A stop rule learned from training pours (decant-cli train-stop): how far short "
                  "of the target to stop");
  cmd->add_flag("--no-thermal", e->no_thermal,
                "A rig with no thermal camera (sim: none is rendered or recorded; ros: no thermal "
                "topic is subscribed). Needs a colour detector: --estimator model-free or "
                "model-based-detector");
}

// The estimator's networks by model name, as a stop model records them: "" for the thermal
// labels, the detector's for model-based-detector, "mf-det-ft4 on detector-lstm-ft4" for
// model-free.
std::string EstimatorNetworks(const engine::EngineOptions& o) {
  const std::string detector = o.detector_model.empty() ? "" : o.detector_model.filename().string();
  if (o.estimator != engine::EstimatorKind::kModelFree) return detector;
  return o.volume_model.filename().string() + " on " + detector;
}

// The --stop-model, read once; refused when fitted for another controller or lead, bins,
// estimator, networks or no-progress window than these options'.
std::optional<control::StopModel> LoadStopModel(const EstimatorChoice& e,
                                                const engine::EngineOptions& o) {
  if (e.stop_model.empty()) return std::nullopt;
  control::StopModel model = control::StopModel::Load(e.stop_model);
  model.CheckFits(e.controller, o.bins.count, e.interpolate_steps, e.estimator,
                  EstimatorNetworks(o), engine::NoProgressS(o), engine::LeadS(o));
  return model;
}

// The stop model's offset for this target container and target, into the controller's options
// (0 without a model).
double ApplyStopModel(const std::optional<control::StopModel>& model,
                      const std::string& container_id, double target_ml, engine::EngineOptions& o) {
  if (!model) return 0.0;
  o.control.stop_offset_ml = model->OffsetFor(container_id, target_ml);
  o.control.Validate();
  return o.control.stop_offset_ml;
}

// The outflow prior a pour runs with: --outflow's file, none for "none", else the engine's default
// for the estimator and the rig (engine::DefaultOutflow).
fs::path OutflowFor(const EstimatorChoice& e, engine::EstimatorKind estimator, bool simulated) {
  if (e.outflow == "none") return {};
  if (!e.outflow.empty()) return e.outflow;
  return engine::DefaultOutflow(estimator, simulated);
}

engine::EngineOptions EngineOptionsFor(const EstimatorChoice& e, bool simulated) {
  engine::EngineOptions o;
  const engine::EstimatorKind estimator = engine::EstimatorKindFromString(e.estimator);
  o.estimator = estimator;
  const bool model_free = estimator == engine::EstimatorKind::kModelFree;
  const bool network_estimator =
      estimator == engine::EstimatorKind::kModelBasedDetector || model_free;
  o.detector = engine::DetectorKindFromString(!e.detector.empty() ? e.detector
                                              : network_estimator ? "lstm"
                                                                  : "thermal");
  if (engine::IsNetwork(o.detector) != network_estimator)
    throw InputError("--detector " + std::string(engine::ToString(o.detector)) + ": the " +
                     e.estimator + " estimator needs " +
                     (network_estimator ? "a colour network (lstm, cnn or mf)" : "thermal"));
  const fs::path models = FindResourceDir() / "models";
  const std::string default_detector =
      engine::IsNetwork(o.detector) ? stages::DefaultDetectorModel(o.detector) : "";
  if (model_free) {
    o.volume_model =
        learning::ResolveModel(e.model.empty() ? stages::DefaultVolumeModel() : e.model, models);
    // The detector the network was trained on, unless another is asked for (--detector-model,
    // or --detector of another architecture than that one's).
    const fs::path trained = learning::TrainedDetector(o.volume_model, models);
    std::optional<engine::DetectorKind> trained_kind;
    if (!trained.empty()) trained_kind = stages::DetectorKindOfModel(trained);
    if (e.detector_model.empty() && trained_kind &&
        (e.detector.empty() || *trained_kind == o.detector)) {
      o.detector = *trained_kind;
      o.detector_model = trained;
    } else {
      o.detector_model = learning::ResolveModel(
          e.detector_model.empty() ? default_detector : e.detector_model, models);
    }
  } else {
    if (!e.detector_model.empty())
      throw InputError("--detector-model: only with --estimator model-free (use --model)");
    if (engine::IsNetwork(o.detector))
      o.detector_model =
          learning::ResolveModel(e.model.empty() ? default_detector : e.model, models);
  }
  o.controller = e.controller;
  if (e.lead_s) {
    if (e.controller != "predictive")
      throw InputError(
          "--lead-s: only with --controller predictive (the paper's controller "
          "stops at the estimate itself)");
    o.control.lead_s = *e.lead_s;
  }
  o.stream_filter_px = e.stream_filter_px;
  o.interpolate_steps = e.interpolate_steps;
  o.no_progress_s = e.no_progress_s;
  o.table = e.observation.Resolve();
  o.transition = e.transition;
  o.outflow = OutflowFor(e, estimator, simulated);
  o.outflow_weight = e.filter.Weight();
  o.likelihood_scale = e.filter.LikelihoodScale(o.outflow);
  o.bins = estimation::VolumeBins{0.0, 400.0, e.bins.value_or(engine::DefaultBins(o.outflow))};
  return o;
}

nlohmann::json PourJson(const sim::ClosedLoopResult& r, double target_ml) {
  return {{"target_ml", target_ml},
          {"actual_ml", r.actual_ml},
          {"error_ml", r.error_ml},
          {"spilled_ml", r.spilled_ml},
          {"duration_s", r.outcome.duration_s},
          {"max_tilt_deg", r.outcome.max_tilt_rad / kDeg},
          {"stop_reason", r.outcome.stop_reason},
          {"stop_cause", control::ToString(r.outcome.stop_cause)},
          {"safety_stop", r.outcome.safety_stop},
          {"final_estimate_ml", r.outcome.final_estimate_ml},
          {"error", r.outcome.error},
          {"sequence", r.outcome.sequence.string()},
          {"seconds_wall", r.seconds_wall}};
}

// " estimate bias -19 stop rule 0 ..." for a budget's parts (a budget object or their means).
std::string BudgetText(const nlohmann::json& budget) {
  std::ostringstream text;
  text.precision(3);
  int part_count = 0;
  const eval::BudgetPart* parts = eval::BudgetParts(&part_count);
  for (int k = 0; k < part_count; ++k)
    text << " " << parts[k].label << " " << budget[parts[k].key].get<double>();
  return text.str();
}

// The pour's error budget from its recording (null when it has no truth or never stopped).
nlohmann::json BudgetJson(const sim::ClosedLoopResult& r) {
  if (r.outcome.sequence.empty() || !r.outcome.error.empty()) return nullptr;
  const std::optional<eval::PourBudget> b = eval::ComputePourBudget(r.outcome.sequence);
  return b ? b->ToJson() : nlohmann::json(nullptr);
}

std::string DefaultPourDir(std::uint64_t seed) {
  return (fs::path("pours") / ("pour_seed" + std::to_string(seed))).string();
}

struct PourArgs {
  TargetChoice target;
  std::string backend = "sim", out, config;
  double initial_ml = 350.0, target_ml = 150.0;
  std::uint64_t seed = 0;
  bool overwrite = false;
  EstimatorChoice e;
  double frames_stop_s = -1.0, robot_silent_s = -1.0;
  // ros: the rig's cameras (rig_file, a meta.json; default: the /decant/rig parameter) and topics.
  app::RosRigOptions ros;
  double ros_timeout_s = 120.0;
  double robot_lost_s = 10.0;
};

// The ROS backend: Baxter and the rig's cameras over ROS1.
Output RunRosPour(const PourArgs& a);

void AddPour(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("pour", "Pour a chosen amount in closed loop (sim or ROS)");
  auto a = std::make_shared<PourArgs>();
  cmd->add_option("--backend", a->backend, "sim (in process) or ros (Baxter and cameras over ROS1)")
      ->check(CLI::IsMember({"sim", "ros"}))
      ->capture_default_str();
  AddTargetOptions(cmd, &a->target);
  cmd->add_option("--target-ml", a->target_ml, "Amount to pour, ml")->required();
  cmd->add_option("--initial-ml", a->initial_ml, "Liquid in the source cup, ml")->required();
  cmd->add_option("--seed", a->seed, "Seed of the simulated scene")->capture_default_str();
  cmd->add_option("--out", a->out,
                  "Sequence directory the pour is recorded in "
                  "(default pours/pour_seedN)");
  cmd->add_option("--config", a->config, "Simulator configuration JSON");
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing recording in --out");
  cmd->add_option("--fault-frames-stop-s", a->frames_stop_s,
                  "Simulated fault: the cameras stop sending at this time (s)");
  cmd->add_option("--fault-robot-silent-s", a->robot_silent_s,
                  "Simulated fault: the robot stops answering for 1 s from this time (s)");
  cmd->add_option("--robot-lost-s", a->robot_lost_s,
                  "End the pour when the robot cannot be moved (silent, disabled, faulted) this "
                  "long; nothing re-enables it (0.5..600)")
      ->capture_default_str();
  cmd->add_option("--rig", a->ros.rig_file,
                  "ros: the rig's cameras as a meta.json (default: the /decant/rig parameter)");
  cmd->add_option("--rgb-topic", a->ros.rgb_topic, "ros: sensor_msgs/Image, bgr8 or rgb8")
      ->capture_default_str();
  cmd->add_option("--depth-topic", a->ros.depth_topic, "ros: sensor_msgs/Image, 16UC1 millimetres")
      ->capture_default_str();
  cmd->add_option("--thermal-topic", a->ros.thermal_topic, "ros: sensor_msgs/Image, mono16 counts")
      ->capture_default_str();
  cmd->add_option("--ros-timeout-s", a->ros_timeout_s,
                  "ros: give up (and stop safely) after this many wall seconds")
      ->capture_default_str();
  AddEstimatorOptions(cmd, &a->e);
  Bind(cmd, [a]() {
    if (a->backend == "ros") return RunRosPour(*a);
    sim::ClosedLoopOptions o;
    o.config =
        WithRig(a->config.empty() ? sim::SimConfig{} : sim::SimConfig::Load(a->config), a->e);
    o.target = a->target.Load();
    o.source = BuiltinContainer(geometry::kSourceCupId);
    o.initial_ml = a->initial_ml;
    o.target_ml = a->target_ml;
    o.seed = a->seed;
    o.engine = EngineOptionsFor(a->e, true);
    o.engine.robot_lost_s = a->robot_lost_s;
    const double stop_offset = ApplyStopModel(LoadStopModel(a->e, o.engine),
                                              o.target->definition().id, a->target_ml, o.engine);
    o.sequence = a->out.empty() ? DefaultPourDir(a->seed) : a->out;
    o.overwrite = a->overwrite;
    if (a->frames_stop_s >= 0.0) o.backend.faults.frames_stop_s = a->frames_stop_s;
    if (a->robot_silent_s >= 0.0) o.backend.faults.robot_silent_s = a->robot_silent_s;
    ProgressBar bar("pouring");
    o.progress = [&bar](double t, double limit) {
      bar.Update(static_cast<int>(t * 10), static_cast<int>(limit * 10));
    };
    const sim::ClosedLoopResult r = sim::RunClosedLoopPour(o);
    bar.Finish();
    Output out;
    out.json = PourJson(r, a->target_ml);
    out.json["budget"] = BudgetJson(r);
    out.json["stop_offset_ml"] = stop_offset;
    std::ostringstream text;
    text.precision(4);
    text << "poured " << r.actual_ml << " ml into " << o.target->definition().id << " (target "
         << a->target_ml << " ml, error " << r.error_ml << " ml, spilled " << r.spilled_ml
         << " ml)\nstopped: " << r.outcome.stop_reason << " after " << r.outcome.duration_s
         << " s, max tilt " << r.outcome.max_tilt_rad / kDeg << " deg\nrecorded in "
         << r.outcome.sequence.string() << "\n";
    if (!r.outcome.error.empty()) text << "problem: " << r.outcome.error << "\n";
    if (!out.json["budget"].is_null())
      text << "error budget (ml):" << BudgetText(out.json["budget"]) << "\n";
    out.text = text.str();
    return out;
  });
}

// The paper's protocol: per container, pours with a target from 100..300 ml in 50s and an initial
// volume from 300/350/400 ml, at least 100 ml more in the source than the target. A container
// that holds less than 300 ml with 15 % to spare (the YCB mug holds 286 ml) draws only targets it
// holds so; the built-in containers hold them all, so their draws are the paper's.
struct ProtocolPour {
  std::string container;
  double initial_ml, target_ml;
  std::uint64_t seed;
};

constexpr double kProtocolHeadroom = 1.15;

std::vector<ProtocolPour> PaperProtocol(
    const std::vector<std::string>& names,
    const std::map<std::string, geometry::Container>& containers, int per, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double targets[] = {100, 150, 200, 250, 300};
  const double initials[] = {300, 350, 400};
  std::vector<ProtocolPour> pours;
  for (const auto& c : names) {
    const double capacity = containers.at(c).cavity().capacity_ml();
    if (targets[0] * kProtocolHeadroom > capacity) {
      throw InputError("container '" + c + "' holds " + std::to_string(std::lround(capacity)) +
                       " ml: the protocol's smallest target, 100 ml, needs " +
                       std::to_string(std::lround(targets[0] * kProtocolHeadroom)));
    }
    for (int k = 0; k < per; ++k) {
      double initial = 0, target = 0;
      do {
        initial = initials[std::uniform_int_distribution<int>(0, 2)(rng)];
        target = targets[std::uniform_int_distribution<int>(0, 4)(rng)];
      } while (initial - target < 100.0 || target * kProtocolHeadroom > capacity);
      pours.push_back({c, initial, target, rng() % 1000000});
    }
  }
  return pours;
}

// The paper's figure: actual against target, one colour per container, the diagonal for a
// perfect pour.
void WriteScatter(const fs::path& png, const nlohmann::json& pours, const std::string& title) {
  const double lo = 50, hi = 350;
  std::vector<std::string> names;
  std::vector<std::vector<double>> targets, actuals;
  for (const auto& p : pours) {
    const std::string c = p["container"];
    const auto k =
        static_cast<std::size_t>(std::find(names.begin(), names.end(), c) - names.begin());
    if (k == names.size()) {
      names.push_back(c);
      targets.emplace_back();
      actuals.emplace_back();
    }
    // A small horizontal jitter so that pours with one target do not hide each other.
    const double jitter = (static_cast<int>(p["seed"].get<std::uint64_t>() % 9) - 4) * 1.5;
    targets[k].push_back(p["target_ml"].get<double>() + jitter);
    // Clamped, so that a pour far off still shows, at the edge.
    actuals[k].push_back(std::clamp(p["actual_ml"].get<double>(), lo, hi));
  }
  eval::PlotOptions options;
  options.width_px = 640;
  options.height_px = 640;
  options.right_px = 160;
  options.legend = eval::LegendPlace::kRight;
  eval::Plot plot(title, options);
  plot.SetXAxis({"target (ml)", lo, hi, 50, 0});
  plot.SetYAxis({"actual (ml)", lo, hi, 50, 0});
  plot.AddDiagonal();
  for (std::size_t k = 0; k < names.size(); ++k)
    plot.AddPoints(names[k], std::move(targets[k]), std::move(actuals[k]),
                   eval::PaletteColour(static_cast<int>(k)));
  plot.Write(png);
}

// The error budget per container: a stacked bar of the mean signed parts (positive parts up from
// zero, negative ones down), with the mean signed error marked. Where the millilitres go.
void WriteBudgetPlot(const fs::path& png, const nlohmann::json& per_container,
                     const std::string& title) {
  int part_count = 0;
  const eval::BudgetPart* parts = eval::BudgetParts(&part_count);
  double lo = -10, hi = 10;
  std::vector<std::string> names;
  std::vector<std::vector<double>> values(part_count);
  std::vector<double> errors;
  for (const auto& [name, c] : per_container.items()) {
    names.push_back(name);
    const bool has = c.contains("budget");
    double up = 0, down = 0;
    for (int k = 0; k < part_count; ++k) {
      const double v = has ? c["budget"][parts[k].key].get<double>() : std::nan("");
      values[k].push_back(v);
      if (has) (v > 0 ? up : down) += v;
    }
    errors.push_back(has ? c["budget"]["error_ml"].get<double>() : std::nan(""));
    hi = std::max(hi, up + 2);
    lo = std::min(lo, down - 2);
  }
  const double step = hi - lo > 60 ? 10 : 5;
  lo = std::floor(lo / step) * step;
  hi = std::ceil(hi / step) * step;
  eval::PlotOptions options;
  options.width_px = 720;
  options.height_px = 520;
  options.right_px = 190;
  options.legend = eval::LegendPlace::kRight;
  options.bars = eval::BarLayout::kStacked;
  eval::Plot plot(title, options);
  plot.SetCategories(names);
  plot.SetYAxis({"ml (signed mean)", lo, hi, step, 0});
  for (int k = 0; k < part_count; ++k)
    plot.AddBars(parts[k].label, std::move(values[k]), eval::PaletteColour(k));
  plot.AddMarks("mean error", std::move(errors), cv::Scalar(0, 0, 0));
  plot.Write(png);
}

// Adds each budget part (and the error) of `budget` into `sums`, for means.
void AccumulateBudget(nlohmann::json& sums, const nlohmann::json& budget) {
  if (budget.is_null()) return;
  if (sums.is_null()) sums = nlohmann::json::object();
  int part_count = 0;
  const eval::BudgetPart* parts = eval::BudgetParts(&part_count);
  for (int k = 0; k < part_count; ++k)
    sums[parts[k].key] = sums.value(parts[k].key, 0.0) + budget[parts[k].key].get<double>();
  sums["error_ml"] = sums.value("error_ml", 0.0) + budget["error_ml"].get<double>();
  sums["pours"] = sums.value("pours", 0) + 1;
}

nlohmann::json MeanBudget(const nlohmann::json& sums) {
  if (sums.is_null() || sums.value("pours", 0) == 0) return nullptr;
  nlohmann::json mean = nlohmann::json::object();
  const double n = sums["pours"].get<int>();
  for (const auto& [k, v] : sums.items())
    if (k != "pours") mean[k] = v.get<double>() / n;
  mean["pours"] = sums["pours"];
  return mean;
}

// Keeps a bench pour's record (meta, CSVs) and drops its images, which are most of its size.
void DropImages(const fs::path& seq) {
  for (const char* d : {"rgb", "depth", "thermal", "truth", "labels"})
    fs::remove_all(seq / d);
}

void AddBenchPours(CLI::App* bench) {
  CLI::App* cmd = bench->add_subcommand(
      "pours",
      "The paper's experiment: closed-loop pours per container, errors and a scatter plot");
  struct Args {
    std::string protocol = "paper", out = "bench-pours", config;
    std::vector<std::string> containers{"tan_mug", "redgray_mug", "small_bowl"}, meshes;
    int per = 10;
    std::uint64_t seed = 0;
    bool keep = false;
    EstimatorChoice e;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--protocol", a->protocol, "paper: 10 pours per container, 25 s each")
      ->check(CLI::IsMember({"paper"}))
      ->capture_default_str();
  auto* c = cmd->add_option("--containers", a->containers, "Built-in target containers")
                ->delimiter(',')
                ->capture_default_str();
  auto* m = cmd->add_option("--container-mesh", a->meshes, "Target containers as meshes (metres)");
  c->excludes(m);
  cmd->add_option("--pours-per-container", a->per, "Pours per container")->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of the protocol's draws and scenes")->required();
  cmd->add_option("--out", a->out, "Directory for the pours' records and scatter.png")
      ->capture_default_str();
  cmd->add_option("--config", a->config, "Simulator configuration JSON");
  cmd->add_flag("--keep-sequences", a->keep, "Keep every pour's images (about 0.5 GB per pour)");
  AddEstimatorOptions(cmd, &a->e);
  Bind(cmd, [a]() {
    if (a->per < 1 || a->per > 100) throw InputError("--pours-per-container: expected 1..100");
    std::vector<std::string> names = a->meshes.empty() ? a->containers : a->meshes;
    std::map<std::string, geometry::Container> containers;
    for (const auto& n : names) {
      containers.emplace(n, a->meshes.empty() ? BuiltinContainer(n) : TargetChoice{"", n}.Load());
    }
    const auto protocol = PaperProtocol(names, containers, a->per, a->seed);
    fs::create_directories(a->out);
    const geometry::Container source = BuiltinContainer(geometry::kSourceCupId);
    const sim::SimConfig config =
        WithRig(a->config.empty() ? sim::SimConfig{} : sim::SimConfig::Load(a->config), a->e);
    nlohmann::json pours = nlohmann::json::array();
    std::map<std::string, std::pair<double, int>> per_container;
    std::map<std::string, nlohmann::json> budget_sums;
    nlohmann::json all_budget_sums;
    double total = 0.0;
    const engine::EngineOptions engine_options = EngineOptionsFor(a->e, true);
    const std::optional<control::StopModel> stop_model = LoadStopModel(a->e, engine_options);
    ProgressBar bar("pours");
    for (std::size_t i = 0; i < protocol.size(); ++i) {
      const ProtocolPour& p = protocol[i];
      sim::ClosedLoopOptions o;
      o.config = config;
      o.target = containers.at(p.container);
      o.source = source;
      o.initial_ml = p.initial_ml;
      o.target_ml = p.target_ml;
      o.seed = p.seed;
      o.engine = engine_options;
      const double stop_offset =
          ApplyStopModel(stop_model, o.target->definition().id, p.target_ml, o.engine);
      char dir[32];
      std::snprintf(dir, sizeof dir, "pour_%03zu", i);
      o.sequence = fs::path(a->out) / dir;
      o.overwrite = true;
      const sim::ClosedLoopResult r = sim::RunClosedLoopPour(o);
      if (!a->keep) DropImages(o.sequence);
      nlohmann::json j = PourJson(r, p.target_ml);
      const std::string label =
          a->meshes.empty() ? p.container : fs::path(p.container).stem().string();
      j["container"] = label;
      j["initial_ml"] = p.initial_ml;
      j["seed"] = p.seed;
      j["container_id"] = o.target->definition().id;
      j["stop_offset_ml"] = stop_offset;
      j["budget"] = BudgetJson(r);
      AccumulateBudget(budget_sums[label], j["budget"]);
      AccumulateBudget(all_budget_sums, j["budget"]);
      pours.push_back(j);
      per_container[label].first += std::abs(r.error_ml);
      per_container[label].second += 1;
      total += std::abs(r.error_ml);
      bar.Update(static_cast<int>(i + 1), static_cast<int>(protocol.size()));
    }
    bar.Finish();
    Output out;
    out.json["pours"] = pours;
    out.json["mean_abs_error_ml"] = total / static_cast<double>(protocol.size());
    out.json["controller"] = a->e.controller;
    if (const std::optional<double> lead = engine::LeadS(engine_options))
      out.json["lead_s"] = *lead;
    out.json["estimator"] = a->e.estimator;
    out.json["bins"] = engine_options.bins.count;
    out.json["interpolate_steps"] = a->e.interpolate_steps;
    out.json["no_progress_s"] = engine::NoProgressS(engine_options);
    out.json["observation"] = engine_options.table.ToJson();
    out.json["transition"] = engine_options.transition.string();  // empty: the pour prior
    out.json["outflow"] = engine_options.outflow.string();        // empty: none
    out.json["outflow_weight"] = engine_options.outflow_weight;
    out.json["likelihood_scale"] = engine_options.likelihood_scale;
    out.json["stop_model"] = a->e.stop_model;
    out.json["detector"] = engine::ToString(engine_options.detector);
    out.json["detector_model"] = engine_options.detector_model.string();
    out.json["volume_model"] = engine_options.volume_model.string();
    out.json["networks"] = EstimatorNetworks(engine_options);
    std::ostringstream text;
    text.precision(3);
    for (const auto& [name, sum] : per_container) {
      out.json["per_container"][name] = {{"mean_abs_error_ml", sum.first / sum.second},
                                         {"pours", sum.second}};
      text << name << ": mean |error| " << sum.first / sum.second << " ml over " << sum.second
           << " pours";
      const nlohmann::json budget = MeanBudget(budget_sums[name]);
      if (!budget.is_null()) {
        out.json["per_container"][name]["budget"] = budget;
        text << "; mean budget:" << BudgetText(budget);
      }
      text << "\n";
    }
    out.json["budget"] = MeanBudget(all_budget_sums);
    const fs::path plot = fs::path(a->out) / "scatter.png";
    std::ostringstream title;
    title.precision(3);
    title << a->e.controller << " controller, " << a->e.estimator << ": mean |error| "
          << out.json["mean_abs_error_ml"].get<double>() << " ml";
    WriteScatter(plot, pours, title.str());
    out.json["plot"] = plot.string();
    const fs::path budget_plot = fs::path(a->out) / "budget.png";
    WriteBudgetPlot(budget_plot, out.json["per_container"], title.str());
    out.json["budget_plot"] = budget_plot.string();
    text << "all: mean |error| " << out.json["mean_abs_error_ml"].get<double>() << " ml; plot "
         << plot.string() << "\n";
    // The whole result beside the pours, for train-stop.
    dataset::WriteFileAtomically(fs::path(a->out) / "bench.json", out.json.dump(1) + "\n");
    out.text = text.str();
    return out;
  });
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// What the allocator has handed out and not had back (MB), over every arena: unlike the resident
// memory, this does not count what glibc keeps after it is freed, so a leak shows here.
double HeapInUseMb() {
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 33))
  const struct mallinfo2 m = mallinfo2();
  return static_cast<double>(m.uordblks + m.hblkhd) / (1024.0 * 1024.0);
#else
  return std::nan("");  // not glibc: unknown
#endif
}

// The process's resident memory (MB) and open file descriptors, from /proc.
std::pair<double, int> ProcessUse() {
  double rss_mb = std::nan("");
  std::ifstream statm("/proc/self/statm");
  long pages_total = 0, pages_resident = 0;
  if (statm >> pages_total >> pages_resident)
    rss_mb = static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
             (1024.0 * 1024.0);
  int fds = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator("/proc/self/fd", ec); !ec && it != fs::directory_iterator();
       it.increment(ec))
    ++fds;
  return {rss_mb, fds};
}

// soak.json: the summary of the pours so far (first, last and most memory, open files) and each.
nlohmann::json WriteSoak(const fs::path& file, int planned, const nlohmann::json& pours,
                         std::chrono::steady_clock::time_point start) {
  double max_rss = 0.0, abs_error = 0.0;
  int reached = 0, with_error = 0;
  for (const auto& p : pours) {
    max_rss = std::max(max_rss, p["rss_mb"].get<double>());
    if (p["stop_cause"] == control::ToString(control::StopCause::kTargetReached)) ++reached;
    if (p["error_ml"].is_number()) {
      abs_error += std::abs(p["error_ml"].get<double>());
      ++with_error;
    }
  }
  const auto& first = pours.front();
  const auto& last = pours.back();
  const nlohmann::json j = {
      {"pours", pours.size()},
      {"planned", planned},
      {"target_reached", reached},
      {"mean_abs_error_ml", with_error ? abs_error / with_error : std::nan("")},
      {"rss_mb_first", first["rss_mb"]},
      {"rss_mb_last", last["rss_mb"]},
      {"rss_mb_max", max_rss},
      {"heap_in_use_mb_first", first["heap_in_use_mb"]},
      {"heap_in_use_mb_last", last["heap_in_use_mb"]},
      {"open_fds_first", first["open_fds"]},
      {"open_fds_last", last["open_fds"]},
      {"seconds_wall",
       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()},
      {"per_pour", pours}};
  dataset::WriteFileAtomically(file, j.dump(2) + "\n");
  return j;
}

// Many pours back to back in one engine on one simulated scene, the source refilled between
// them: what a lab's day does to memory and file descriptors.
void AddBenchSoak(CLI::App* bench) {
  CLI::App* cmd = bench->add_subcommand(
      "soak", "Pours back to back in one engine: resident memory and open files after each");
  struct Args {
    int pours = 100;
    std::string container = "tan_mug", out = "bench-soak";
    double initial_ml = 350.0, target_ml = 150.0;
    std::uint64_t seed = 0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--pours", a->pours, "Pours, 1..1000")->capture_default_str();
  cmd->add_option("--container", a->container, "Built-in target container")->capture_default_str();
  cmd->add_option("--initial-ml", a->initial_ml, "Liquid in the source before each pour")
      ->capture_default_str();
  cmd->add_option("--target-ml", a->target_ml, "Target of each pour")->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of the scene")->capture_default_str();
  cmd->add_option("--out", a->out,
                  "Directory for the pours' records (images dropped) and soak.json")
      ->capture_default_str();
  Bind(cmd, [a]() {
    if (a->pours < 1 || a->pours > 1000) throw InputError("--pours: expected 1..1000");
    if (!(a->target_ml > 0.0 && a->target_ml < a->initial_ml && a->initial_ml <= 2000.0))
      throw InputError("--target-ml, --initial-ml: expected 0 < target < initial <= 2000");
    const geometry::Container target = BuiltinContainer(a->container);
    auto world = std::make_unique<sim::World>(
        sim::SimConfig{}, target, BuiltinContainer(geometry::kSourceCupId), a->initial_ml, a->seed);
    sim::SimBackend backend(std::move(world));
    engine::EngineOptions eo;
    engine::Engine engine(backend.frames(), backend.robot(), eo);
    fs::create_directories(a->out);
    engine.Start();
    nlohmann::json pours = nlohmann::json::array(), summary;
    ProgressBar bar("soak");
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < a->pours; ++i) {
      backend.Refill(a->initial_ml);
      auto request = std::make_shared<engine::PourRequest>();
      request->container = std::make_shared<const geometry::Container>(target);
      request->target_ml = a->target_ml;
      request->initial_ml = a->initial_ml;
      request->source_container_id = geometry::kSourceCupId;
      char dir[32];
      std::snprintf(dir, sizeof dir, "pour_%03d", i);
      request->sequence = fs::path(a->out) / dir;
      request->overwrite = true;
      request->seed = a->seed;
      engine.Post({engine::Command::Type::kStartPour, request, 0.0});
      const auto outcome = engine.WaitForPours(i + 1, 600.0);
      if (!outcome)
        throw InputError("soak: pour " + std::to_string(i) + " did not finish in 600 s");
      DropImages(request->sequence);
      const auto [rss_mb, fds] = ProcessUse();
      pours.push_back(
          {{"pour", i},
           {"stop_reason", outcome->stop_reason},
           {"stop_cause", control::ToString(outcome->stop_cause)},
           {"error_ml", outcome->recorded_target_ml
                            ? nlohmann::json(*outcome->recorded_target_ml - a->target_ml)
                            : nlohmann::json(nullptr)},
           {"rss_mb", rss_mb},
           {"heap_in_use_mb", HeapInUseMb()},
           {"open_fds", fds}});
      // Written after every pour, so that a soak stopped early keeps what it measured.
      summary = WriteSoak(fs::path(a->out) / "soak.json", a->pours, pours, start);
      bar.Update(i + 1, a->pours);
    }
    bar.Finish();
    engine.Stop();
    Output out;
    out.json = summary;
    const auto& first = pours.front();
    const auto& last = pours.back();
    const int reached = out.json["target_reached"];
    const double max_rss = out.json["rss_mb_max"];
    std::ostringstream text;
    text.precision(4);
    text << a->pours << " pours in one engine (" << reached << " reached the target)\n"
         << "resident memory after the first " << first["rss_mb"].get<double>()
         << " MB, after the last " << last["rss_mb"].get<double>() << " MB, most " << max_rss
         << " MB\n"
         << "heap in use after the first " << first["heap_in_use_mb"].get<double>()
         << " MB, after the last " << last["heap_in_use_mb"].get<double>() << " MB\n"
         << "open files after the first " << first["open_fds"].get<int>() << ", after the last "
         << last["open_fds"].get<int>() << "\nwritten to "
         << (fs::path(a->out) / "soak.json").string() << "\n";
    out.text = text.str();
    return out;
  });
}

void AddBenchLatency(CLI::App* bench) {
  CLI::App* cmd = bench->add_subcommand(
      "latency", "The engine's own time per frame, on a recorded pour played back from memory");
  struct Args {
    std::string sequence;
    int frames = 600;
    EstimatorChoice e;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--sequence", a->sequence,
                  "A recorded pour (default: records a simulated pour of 10 s, or of the "
                  "frames timed where fewer, in a temporary directory first)");
  cmd->add_option("--frames", a->frames, "Frames to time (the recording loops)")
      ->capture_default_str();
  AddEstimatorOptions(cmd, &a->e);
  Bind(cmd, [a]() {
    if (a->frames < 10 || a->frames > 100000) throw InputError("--frames: expected 10..100000");
    fs::path seq = a->sequence;
    std::optional<fs::path> temporary;
    if (seq.empty()) {
      temporary = fs::temp_directory_path() / ("decant-latency-" + std::to_string(::getpid()));
      sim::RecordOptions r;
      r.target = BuiltinContainer("tan_mug");
      r.source = BuiltinContainer(geometry::kSourceCupId);
      r.initial_ml = 350;
      r.target_ml = 200;
      r.seed = 1;
      r.out = *temporary;
      r.overwrite = true;
      r.config = WithRig(r.config, a->e);
      // The frames the engine will time and no more: the first ones of a 10 s pour.
      r.pour_seconds = 10.0;
      r.seconds = std::min(r.pour_seconds, (a->frames + 2) / r.config.rig.frame_rate_hz);
      sim::RecordSequence(r);
      seq = *temporary;
    }
    dataset::PlaybackOptions po;
    po.preload = true;
    po.loop = true;
    dataset::Playback playback(seq, po);
    engine::EngineOptions eo = EngineOptionsFor(a->e, true);
    eo.control.max_duration_s = 600.0;  // the pour must last the whole measurement
    eo.no_progress_s = 0.0;             // a looped recording's estimate goes round, not up
    eo.safety.max_spread_ml = 1e9;
    engine::Engine engine(playback.frames(), playback.robot(), eo);
    auto request = std::make_shared<engine::PourRequest>();
    request->container = std::make_shared<const geometry::Container>(
        eval::SequenceContainer(playback.reader(), FindResourceDir()));
    request->target_ml = std::min(request->container->cavity().capacity_ml(), eo.bins.max_ml);
    request->initial_ml = playback.reader().meta().initial_volume_ml;  // the outflow prior's
    engine.Post({engine::Command::Type::kStartPour, request, 0.0});
    const auto t0 = std::chrono::steady_clock::now();
    engine.Start();
    engine.WaitForFrames(a->frames + 1, 600.0);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    engine.Stop();
    if (temporary) fs::remove_all(*temporary);
    const auto timings = engine.Timings();
    std::vector<double> total, detect, observe, control, command, record;
    double locate_ms = 0.0;
    for (const auto& t : timings) {
      if (t.locate_ms > 0.0) {
        locate_ms = t.locate_ms;
        continue;
      }
      total.push_back(t.total_ms);
      detect.push_back(t.detect_ms);
      observe.push_back(t.observe_ms);
      control.push_back(t.control_ms);
      command.push_back(t.command_ms);
      record.push_back(t.record_ms);
    }
    if (total.empty()) throw InputError("latency: the engine timed no frames");
    auto stage = [](const std::vector<double>& v) {
      return nlohmann::json{{"p50_ms", Percentile(v, 0.5)}, {"p99_ms", Percentile(v, 0.99)}};
    };
    Output out;
    const double p50 = Percentile(total, 0.5);
    const std::string sequence =
        a->sequence.empty() ? "the first " + std::to_string(playback.reader().frame_count()) +
                                  " frames of a simulated pour"
                            : a->sequence;
    out.json = {{"frames", total.size()},
                {"fps", 1000.0 / std::max(1e-9, Percentile(total, 0.5))},
                {"p50_ms", p50},
                {"p99_ms", Percentile(total, 0.99)},
                {"wall_fps", static_cast<double>(timings.size()) / wall},
                {"outflow", eo.outflow.string()},  // empty: none
                {"bins", eo.bins.count},
                {"likelihood_scale", eo.likelihood_scale},
                {"stages",
                 {{"locate_once_ms", locate_ms},
                  {"detect", stage(detect)},
                  {"observe_and_filter", stage(observe)},
                  {"safety_and_control", stage(control)},
                  {"command", stage(command)}}},
                {"sequence", sequence},
                {"estimator", a->e.estimator},
                {"detector", engine::ToString(eo.detector)},
                {"detector_model", eo.detector_model.string()}};
    std::ostringstream text;
    text.precision(3);
    text << total.size() << " frames: p50 " << p50 << " ms, p99 " << Percentile(total, 0.99)
         << " ms (" << 1000.0 / p50 << " fps); detect p50 " << Percentile(detect, 0.5)
         << " ms, observe+filter " << Percentile(observe, 0.5) << " ms, control "
         << Percentile(control, 0.5) << " ms; locate once " << locate_ms << " ms\n";
    out.text = text.str();
    return out;
  });
}

#ifdef DECANT_HAVE_ROS
Output RunRosPour(const PourArgs& a) {
  const geometry::Container target = a.target.Load();
  if (!(a.target_ml > 0.0 && a.target_ml < a.initial_ml))
    throw InputError("--target-ml: expected 0 < target < --initial-ml");
  app::RosRigOptions ros = a.ros;
  ros.node_name = "decant_pour";
  if (a.e.no_thermal) ros.thermal_topic.clear();
  std::unique_ptr<ui::Rig> rig = app::MakeRosRig(ros);
  engine::EngineOptions eo = EngineOptionsFor(a.e, false);  // a real rig
  eo.robot_lost_s = a.robot_lost_s;
  ApplyStopModel(LoadStopModel(a.e, eo), target.definition().id, a.target_ml, eo);
  if (const auto settle_s = rig->settle_s()) eo.settle_s = *settle_s;
  engine::Engine engine(rig->frames(), rig->robot(), eo);
  auto request = std::make_shared<engine::PourRequest>();
  request->container = std::make_shared<const geometry::Container>(target);
  request->target_ml = a.target_ml;
  request->initial_ml = a.initial_ml;
  request->source_container_id = geometry::kSourceCupId;
  request->sequence = a.out.empty() ? DefaultPourDir(a.seed) : a.out;
  request->overwrite = a.overwrite;
  const auto start = std::chrono::steady_clock::now();
  engine.Post({engine::Command::Type::kStartPour, request, 0.0});
  engine.Start();
  auto outcome = engine.WaitForPours(1, a.ros_timeout_s);
  if (!outcome) {
    engine.Post({engine::Command::Type::kStop, nullptr, 0.0});
    outcome = engine.WaitForPours(1, 10.0);
  }
  engine.Stop();
  rig.reset();
  app::ShutdownRos();
  if (!outcome) throw InputError("ros: the pour did not finish within --ros-timeout-s");
  sim::ClosedLoopResult r;
  r.outcome = *outcome;
  // What is in the target is what the scale under it says, never the estimate.
  r.actual_ml = outcome->last_scale_ml.value_or(std::nan(""));
  r.error_ml = r.actual_ml - a.target_ml;
  r.seconds_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Output out;
  out.json = PourJson(r, a.target_ml);
  out.json["spilled_ml"] = nullptr;  // a real rig cannot weigh what missed
  out.json["actual_ml"] = OptionalJson(outcome->last_scale_ml);
  out.json["error_ml"] =
      OptionalJson(outcome->last_scale_ml ? std::optional<double>(r.error_ml) : std::nullopt);
  std::ostringstream text;
  text << "poured " << r.actual_ml << " ml (scale) into " << target.definition().id << ", target "
       << a.target_ml << " ml; stopped: " << outcome->stop_reason << "\n";
  out.text = text.str();
  return out;
}
#else
Output RunRosPour(const PourArgs&) {
  throw InputError(
      "--backend ros: this decant-cli was built without ROS (install ROS with "
      "packaging/install-deps.sh and rebuild)");
}
#endif

void AddBagCommands(CLI::App& app) {
  struct Args {
    std::string in, out, rig;
    double tolerance_s = 0.02;
    bool overwrite = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* imp =
      app.add_subcommand("import-bag", "Turn a rosbag of the rig's topics into a sequence");
  imp->add_option("BAG", a->in, "The bag")->required();
  imp->add_option("--out", a->out, "Sequence directory to write")->required();
  imp->add_option("--rig", a->rig,
                  "The rig's cameras as a meta.json (default: the bag's /decant/rig)");
  imp->add_option("--sync-tolerance-s", a->tolerance_s, "Largest stamp gap within one frame")
      ->capture_default_str();
  imp->add_flag("--overwrite", a->overwrite, "Replace an existing sequence in --out");
  Bind(imp, [a]() {
#ifdef DECANT_HAVE_ROS
    ros_backend::BagImportOptions o;
    o.rig_file = a->rig;
    o.sync_tolerance_s = a->tolerance_s;
    o.overwrite = a->overwrite;
    ProgressBar bar("importing");
    o.progress = [&bar](int done, int total) { bar.Update(done, total); };
    const auto r = ros_backend::ImportBag(a->in, a->out, o);
    bar.Finish();
    Output out;
    out.json = {{"frames", r.frames},
                {"unmatched", r.unmatched},
                {"duration_s", r.duration_s},
                {"sequence", a->out}};
    out.text = "imported " + std::to_string(r.frames) + " frames (" + std::to_string(r.unmatched) +
               " RGB images without a match) into " + a->out + "\n";
    return out;
#else
    throw InputError("import-bag: this decant-cli was built without ROS");
    return Output{};
#endif
  });
  auto b = std::make_shared<Args>();
  CLI::App* exp =
      app.add_subcommand("export-bag", "Write a sequence to a rosbag on the rig's topics");
  exp->add_option("SEQ", b->in, "The sequence")->required();
  exp->add_option("--out", b->out, "The bag to write")->required();
  exp->add_flag("--overwrite", b->overwrite, "Replace the bag if it exists");
  Bind(exp, [b]() {
#ifdef DECANT_HAVE_ROS
    // Written under a temporary name: a failed export leaves no bag for import-bag to accept.
    StagedOutputs staged(b->overwrite);
    ros_backend::ExportBag(b->in, staged.Add(b->out));
    staged.Commit();
    Output out;
    out.json = {{"bag", b->out}};
    out.text = "wrote " + b->out + "\n";
    return out;
#else
    throw InputError("export-bag: this decant-cli was built without ROS");
    return Output{};
#endif
  });
}

// train-stop: the stop rule's offsets from the budgets of training pours (bench pours folders).
void AddTrainStop(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "train-stop",
      "Learn how far short of the target to stop, from the error budgets of training pours");
  struct Args {
    std::vector<std::string> benches;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("BENCH", a->benches,
                  "Folders written by `decant-cli bench pours` (their bench.json), run on "
                  "training seeds with the configuration the model is for")
      ->required();
  cmd->add_option("--out", a->out, "Stop model JSON to write")->required();
  Bind(cmd, [a]() {
    control::StopModel model;
    std::map<std::string, std::vector<std::pair<double, double>>> by_container;
    std::vector<std::pair<double, double>> every;
    std::string first;
    for (const std::string& dir : a->benches) {
      const fs::path file = fs::path(dir) / "bench.json";
      const nlohmann::json j = ReadJsonFile(file, "bench pours result");
      const JsonFields f(j, "'" + file.string() + "'");
      const std::string controller = f.String("controller");
      const int bins = f.Integer("bins");
      const bool steps = f.Boolean("interpolate_steps", false);
      const std::string stop_model = f.String("stop_model", "");
      if (!stop_model.empty())
        throw InputError("'" + file.string() + "': its pours already used a stop model (" +
                         stop_model + "); train on pours without one");
      const std::string estimator = f.String("estimator");
      const std::string networks = f.String("networks", "");
      const double no_progress_s = f.Number("no_progress_s", 0.0);  // none before the rule
      const std::string transition = f.String("transition", "");    // none before --transition
      // The predictive controller's lead (at its default before --lead-s); none for the paper's.
      std::optional<double> lead_s;
      if (controller == "predictive") {
        lead_s = f.Number("lead_s", control::ControllerOptions{}.lead_s);
        if (!(*lead_s >= 0.0 && *lead_s <= control::ControllerOptions::kMaxLeadS))
          f.Fail("lead_s", "0.." + Shortest(control::ControllerOptions::kMaxLeadS) + " s");
      }
      // Shortest: two leads that differ at all make different configurations.
      const std::string config =
          controller + (lead_s ? " (lead " + Shortest(*lead_s) + " s)" : "") + ", " +
          std::to_string(bins) + " bins" + (steps ? " read between steps" : "") + ", " +
          f.Raw("observation").dump() + ", transition " +
          (transition.empty() ? "the pour prior" : transition) + ", " + estimator +
          (networks.empty() ? "" : " (" + networks + ")") + ", no-progress " +
          Fixed(no_progress_s, 1) + " s";
      if (first.empty()) {
        first = config;
        model.controller = controller;
        model.bins = bins;
        model.interpolate_steps = steps;
        model.estimator = estimator;
        model.networks = networks;
        model.no_progress_s = no_progress_s;
        model.lead_s = lead_s;
      } else if (config != first) {
        throw InputError("'" + file.string() + "': pours of another configuration (" + config +
                         ") than the first folder's (" + first + ")");
      }
      const nlohmann::json& pours = f.Raw("pours");
      if (!pours.is_array()) f.Fail("pours", "an array");
      for (const auto& p : pours) {
        const JsonFields pf(p, "'" + file.string() + "' pour");
        if (!pf.Has("budget"))
          throw InputError("'" + file.string() + "': a pour with no error budget (" +
                           pf.String("sequence", "?") + ")");
        const double error = pf.Object("budget").Number("error_ml");
        const double target = pf.Number("target_ml");
        by_container[pf.String("container_id")].emplace_back(target, error);
        every.emplace_back(target, error);
      }
    }
    const int n = static_cast<int>(every.size());
    if (n == 0) throw InputError("train-stop: no pours in the folders given");
    for (const auto& [id, xy] : by_container)
      model.per_container[id] = control::StopModel::Fit(xy);
    model.all = control::StopModel::Fit(every);
    std::ostringstream provenance;
    provenance << "a line through the signed errors against the targets of " << n
               << " training pours in";
    for (const auto& d : a->benches)
      provenance << " " << d;
    provenance << " (" << first << ")";
    model.provenance = provenance.str();
    model.Save(a->out);
    Output out;
    out.json = model.ToJson();
    out.json["out"] = a->out;
    std::ostringstream text;
    text.precision(3);
    text << "wrote " << a->out << ": stop " << model.all.offset_ml << " ml + " << model.all.per_ml
         << " x target short over all " << n << " pours";
    for (const auto& [id, e] : model.per_container)
      text << "; " << id << " " << e.offset_ml << " + " << e.per_ml << " x target";
    text << "\n";
    out.text = text.str();
    return out;
  });
}

}  // namespace

void AddPourCommand(CLI::App& app) {
  AddBagCommands(app);
  AddPour(app);
  AddTrainStop(app);
  CLI::App* bench = app.add_subcommand("bench", "Closed-loop accuracy and engine latency");
  bench->require_subcommand(1);
  AddBenchPours(bench);
  AddBenchSoak(bench);
  AddBenchLatency(bench);
}

}  // namespace decant::cli
