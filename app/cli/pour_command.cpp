// decant-cli pour, bench pours, bench latency: the closed loop, its accuracy over the paper's
// protocol, and the engine's own latency per frame.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli/cli_support.h"
#include "cli/commands.h"
#include "cli/progress.h"
#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/dataset/playback.h"
#include "decant/engine/engine.h"
#include "decant/eval/pipeline.h"
#include "decant/sim/closed_loop.h"

namespace decant::cli {
namespace fs = std::filesystem;
namespace {

constexpr double kDeg = M_PI / 180.0;

struct EstimatorChoice {
  std::string estimator = "model-based-thermal";
  std::string controller = "paper";
};

void AddEstimatorOptions(CLI::App* cmd, EstimatorChoice* e) {
  cmd->add_option("--estimator", e->estimator,
                  "Volume estimator: model-based-thermal (thermal labels, model-based HMM)")
      ->check(CLI::IsMember({"model-based-thermal"}))
      ->capture_default_str();
  cmd->add_option("--controller", e->controller,
                  "paper (PD, stops at the target) or predictive (accounts for what is in flight)")
      ->check(CLI::IsMember({"paper", "predictive"}))
      ->capture_default_str();
}

engine::EngineOptions EngineOptionsFor(const EstimatorChoice& e) {
  engine::EngineOptions o;
  o.detector = "thermal";
  o.observer = "model-based";
  o.controller = e.controller;
  return o;
}

geometry::Container LoadTarget(const std::string& id, const std::string& mesh, double scale,
                               const std::string& up) {
  if (id.empty() == mesh.empty())
    throw CLI::ValidationError("give one of --container and --container-mesh");
  if (mesh.empty()) return BuiltinContainer(id);
  geometry::MeshLoadOptions load;
  load.scale = scale;
  load.up = geometry::ParseUpAxis(up);
  return geometry::Container::FromMeshFile(mesh, load);
}

nlohmann::json PourJson(const sim::ClosedLoopResult& r, double target_ml) {
  return {{"target_ml", target_ml},
          {"actual_ml", r.actual_ml},
          {"error_ml", r.error_ml},
          {"spilled_ml", r.spilled_ml},
          {"duration_s", r.outcome.duration_s},
          {"max_tilt_deg", r.outcome.max_tilt_rad / kDeg},
          {"stop_reason", r.outcome.stop_reason},
          {"safety_stop", r.outcome.safety_stop},
          {"final_estimate_ml", r.outcome.final_estimate_ml},
          {"error", r.outcome.error},
          {"sequence", r.outcome.sequence.string()},
          {"seconds_wall", r.seconds_wall}};
}

std::string DefaultPourDir(std::uint64_t seed) {
  return (fs::path("pours") / ("pour_seed" + std::to_string(seed))).string();
}

struct PourArgs {
  std::string backend = "sim", container, mesh, up = "z", out, config;
  double scale = 1.0, initial_ml = 350.0, target_ml = 150.0;
  std::uint64_t seed = 0;
  bool overwrite = false;
  EstimatorChoice e;
  double frames_stop_s = -1.0, robot_silent_s = -1.0;
};

// The ROS backend: Baxter and the rig's cameras over ROS1 (see ros_pour.cpp).
Output RunRosPour(const PourArgs& a);

void AddPour(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("pour", "Pour a chosen amount in closed loop (sim or ROS)");
  auto a = std::make_shared<PourArgs>();
  cmd->add_option("--backend", a->backend, "sim (in process) or ros (Baxter and cameras over ROS1)")
      ->check(CLI::IsMember({"sim", "ros"}))
      ->capture_default_str();
  auto* c = cmd->add_option("--container", a->container, "Built-in target container id");
  auto* m = cmd->add_option("--container-mesh", a->mesh, "Target container as a closed solid mesh");
  c->excludes(m);
  cmd->add_option("--scale", a->scale, "Scale of --container-mesh (0.001 for millimetres)")->needs(m);
  cmd->add_option("--up", a->up, "Up axis of --container-mesh")
      ->check(CLI::IsMember({"z", "y"}))
      ->needs(m);
  cmd->add_option("--target-ml", a->target_ml, "Amount to pour, ml")->required();
  cmd->add_option("--initial-ml", a->initial_ml, "Liquid in the source cup, ml")->required();
  cmd->add_option("--seed", a->seed, "Seed of the simulated scene")->capture_default_str();
  cmd->add_option("--out", a->out, "Sequence directory the pour is recorded in "
                                   "(default pours/pour_seedN)");
  cmd->add_option("--config", a->config, "Simulator configuration JSON");
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing recording in --out");
  cmd->add_option("--fault-frames-stop-s", a->frames_stop_s,
                  "Simulated fault: the cameras stop sending at this time (s)");
  cmd->add_option("--fault-robot-silent-s", a->robot_silent_s,
                  "Simulated fault: the robot stops answering for 1 s from this time (s)");
  AddEstimatorOptions(cmd, &a->e);
  Bind(cmd, [a]() {
    if (a->backend == "ros") return RunRosPour(*a);
    sim::ClosedLoopOptions o;
    o.config = a->config.empty() ? sim::SimConfig{} : sim::SimConfig::Load(a->config);
    o.target = LoadTarget(a->container, a->mesh, a->scale, a->up);
    o.source = BuiltinContainer("source_cup");
    o.initial_ml = a->initial_ml;
    o.target_ml = a->target_ml;
    o.seed = a->seed;
    o.engine = EngineOptionsFor(a->e);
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
    std::ostringstream text;
    text.precision(4);
    text << "poured " << r.actual_ml << " ml into " << o.target->definition().id << " (target "
         << a->target_ml << " ml, error " << r.error_ml << " ml, spilled " << r.spilled_ml
         << " ml)\nstopped: " << r.outcome.stop_reason << " after " << r.outcome.duration_s
         << " s, max tilt " << r.outcome.max_tilt_rad / kDeg << " deg\nrecorded in "
         << r.outcome.sequence.string() << "\n";
    if (!r.outcome.error.empty()) text << "problem: " << r.outcome.error << "\n";
    out.text = text.str();
    return out;
  });
}

Output RunRosPour(const PourArgs&) {
  throw InputError("--backend ros: not built in this version");
}

}  // namespace

void AddPourCommand(CLI::App& app) { AddPour(app); }

}  // namespace decant::cli
