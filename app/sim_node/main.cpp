// decant-sim-node: the simulator served over exactly the ROS topics a real Baxter and its cameras
// use (see decant/ros/ros_backend.h), so that `decant-cli pour --backend ros` runs the whole ROS
// path against it. Publishes /clock (simulated time, use_sim_time) and paces itself to
// --real-time-factor of the wall clock. Runs until interrupted.
//
// Faults, for tests of the ROS path (--fault KIND, --fault-after-s T: simulated seconds after the
// first wrist command): thermal-stall (the thermal camera stops; RGB and depth go on),
// robot-error (the robot reports an error and disables itself), robot-disabled (it disables
// itself), clock-back (/clock and every stamp jump back 5 s, as a bag's clock does when it loops).
// A disabled robot ignores commands until the node is restarted.
#include <chrono>
#include <csignal>
#include <iostream>
#include <optional>
#include <thread>

#include <CLI/CLI.hpp>

#include "cli/unsigned_options.h"

#include "decant/base/allocator.h"
#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/geometry/container.h"
#include "decant/ros/rig_publisher.h"
#include "decant/sim/world.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) {
  g_stop = 1;
}

decant::geometry::Container Builtin(const std::string& id) {
  return decant::geometry::ReadCatalogContainer(decant::FindResourceDir() / "containers", id);
}

}  // namespace

int main(int argc, char** argv) {
  decant::TuneAllocator();
  CLI::App app{"decant-sim-node: the simulated rig over Baxter's and the cameras' ROS topics"};
  app.set_version_flag("--version", std::string("decant-sim-node ") + DECANT_VERSION);
  std::string container = "tan_mug", mesh, config;
  double initial_ml = 350.0, rtf = 1.0, max_seconds = 600.0, frames_stop_s = -1.0;
  std::uint64_t seed = 0;
  app.add_option("--container", container, "Built-in target container")->capture_default_str();
  app.add_option("--container-mesh", mesh, "Target container as a closed solid mesh (metres)");
  app.add_option("--initial-ml", initial_ml, "Liquid in the source cup")->capture_default_str();
  app.add_option("--seed", seed, "Seed of the scene")->capture_default_str();
  app.add_option("--config", config, "Simulator configuration JSON");
  app.add_option("--real-time-factor", rtf, "Simulated seconds per wall second (0.05..4)")
      ->capture_default_str();
  app.add_option("--max-seconds", max_seconds, "Stop after this much simulated time")
      ->capture_default_str();
  app.add_option("--fault-frames-stop-s", frames_stop_s,
                 "Simulated fault: stop publishing images at this simulated time");
  std::string fault = "none";
  double fault_after_s = 3.0;
  app.add_option("--fault", fault, "Simulated fault (see --fault-after-s)")
      ->check(
          CLI::IsMember({"none", "thermal-stall", "robot-error", "robot-disabled", "clock-back"}))
      ->capture_default_str();
  app.add_option("--fault-after-s", fault_after_s,
                 "The fault begins this many simulated seconds after the first wrist command")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  bool no_thermal = false;
  app.add_flag("--no-thermal", no_thermal,
               "A rig with no thermal camera: no thermal topic, and /decant/rig names none");
  decant::cli::CheckUnsignedOptions(app);
  CLI11_PARSE(app, argc, argv);
  try {
    if (!(rtf >= 0.05 && rtf <= 4.0))
      throw decant::InputError("--real-time-factor: expected 0.05..4");
    decant::sim::SimConfig cfg =
        config.empty() ? decant::sim::SimConfig{} : decant::sim::SimConfig::Load(config);
    if (no_thermal) cfg.rig.has_thermal = false;
    decant::geometry::Container target =
        mesh.empty() ? Builtin(container) : decant::geometry::Container::FromMeshFile(mesh, {});
    decant::sim::World world(cfg, target, Builtin(decant::geometry::kSourceCupId), initial_ml,
                             seed);
    decant::ros_backend::InitRos("decant_sim_node", 10.0);
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    decant::ros_backend::RosTopics topics;
    decant::ros_backend::RigPublisher rig(topics, world.Meta(0.0).ToJson().dump(), true);
    const double period = world.frame_period_s();
    const double timeout = 0.2;  // Baxter's command timeout
    auto next = std::chrono::steady_clock::now();
    std::cerr << "decant-sim-node: serving " << target.definition().id << " with " << initial_ml
              << " ml in the source, seed " << seed << ", real-time factor " << rtf << "\n";
    bool first = true;
    std::optional<double> first_command_s;  // world time of the first wrist command
    constexpr double kClockBackS = 5.0;
    constexpr double kEpochS = 100.0;  // ROS time at the world's 0: it may go back 5 s and stay > 0
    while (!g_stop && world.time_s() < max_seconds) {
      const double t = world.time_s();
      const bool faulty =
          fault != "none" && first_command_s && t >= *first_command_s + fault_after_s;
      const bool robot_down = faulty && (fault == "robot-error" || fault == "robot-disabled");
      // Every stamp, /clock included, is on this time line: the world's from kEpochS, or 5 s
      // behind it once the clock has jumped back.
      auto stamp = [&](double world_s) {
        return kEpochS + world_s - (faulty && fault == "clock-back" ? kClockBackS : 0.0);
      };
      rig.PublishClock(stamp(t));
      double v = 0.0;
      const auto c = rig.LatestCommand();
      if (c && !first_command_s) first_command_s = t;
      // A command stamped after now came before the clock jumped back: stale, as for Baxter.
      if (const double age = c ? stamp(t) - c->received_s : -1.0;
          c && rig.enable_requested() && !robot_down && age >= 0.0 && age <= timeout) {
        v = c->mode == 2 ? c->value
                         : std::clamp(5.0 * (c->value - world.wrist_angle_rad()), -4.0, 4.0);
      }
      if (!first) world.Advance(v);
      first = false;
      const double now = stamp(world.time_s());
      rig.PublishClock(now);
      rig.PublishJointState(world.wrist_angle_rad(), world.wrist_velocity_rad_s(), now);
      if (world.frame_index() % 3 == 0)
        rig.PublishRobotState(rig.enable_requested() && !robot_down,
                              faulty && fault == "robot-error");
      if (frames_stop_s < 0.0 || world.time_s() < frames_stop_s)
        rig.PublishFrame(world.Capture(), now,
                         !no_thermal && !(faulty && fault == "thermal-stall"));
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(period / rtf));
      std::this_thread::sleep_until(next);
    }
    decant::ros_backend::ShutdownRos();
    return 0;
  } catch (const decant::InputError& e) {
    std::cerr << "decant-sim-node: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "decant-sim-node: internal error: " << e.what() << "\n";
    return 1;
  }
}
