#include "decant/sim/world.h"

#include <algorithm>
#include <cmath>
#include <future>

#include "decant/base/error.h"
#include "decant/base/version.h"

namespace decant::sim {
namespace {

std::mt19937_64 SampleRng(std::uint64_t seed) {
  return std::mt19937_64(seed * 0x2545F4914F6CDD1DULL + 17);
}

sensors::SensorNoise SensorNoiseOf(const SceneSample& sample, std::uint64_t seed) {
  sensors::SensorNoise n;
  n.seed = seed ^ 0x5DEECE66DULL;
  n.rgb_sigma_levels = sample.rgb_sigma;
  n.depth_scale = sample.depth_noise_scale;
  n.thermal_sigma_counts = sample.thermal_sigma_c / kThermalKelvinPerCount;
  return n;
}

}  // namespace

World::World(const SimConfig& config, geometry::Container target, geometry::Container source,
             double initial_ml, std::uint64_t seed)
    : config_(config),
      target_(std::move(target)),
      source_(std::move(source)),
      seed_(seed),
      sample_([&] {
        config.Validate();
        auto rng = SampleRng(seed);
        SceneSample s = SceneSample::Draw(config, target_.definition(), source_.definition(), rng);
        // Stand the target with its opening, not its mesh origin, where the pour aims: a scanned
        // mesh's origin can be anywhere.
        Eigen::Vector3d rim_centre = Eigen::Vector3d::Zero();
        for (const auto& p : target_.cavity().rim_points())
          rim_centre += p;
        rim_centre /= static_cast<double>(target_.cavity().rim_points().size());
        s.X_WR.translation() -=
            s.X_WR.linear() * Eigen::Vector3d(rim_centre.x(), rim_centre.y(), 0.0);
        return s;
      }()),
      rig_(config_, sample_),
      scale_rng_(seed ^ 0xC0FFEEULL) {
  PourParameters p;
  p.discharge_coefficient = sample_.discharge_coefficient;
  p.slosh_frequency_hz = sample_.slosh_frequency_hz;
  p.slosh_damping_ratio = sample_.slosh_damping_ratio;
  p.stream_speed_factor = config_.liquid.stream_speed_factor;
  p.water_temperature_c = config_.liquid.water_temperature_c;
  p.room_temperature_c = config_.thermal.room_temperature_c;
  p.cooling_time_constant_s = config_.liquid.cooling_time_constant_s;
  physics_parameters_ = p;
  // The renderer is built beside the physics: each is about half of a world's start-up, and both
  // only read the containers and the scene.
  auto renderer = std::async(std::launch::async, [&] {
    return std::make_unique<Renderer>(config_, rig_, sample_, target_, source_, seed);
  });
  physics_ =
      std::make_unique<PourPhysics>(source_.cavity(), target_.cavity(), rig_.X_WR(), initial_ml, p);
  // Shared: a recording's writer checks the frames' noise with the same tables.
  noise_ = sensors::SensorNoiseModel::Shared(SensorNoiseOf(sample_, seed));
  renderer_ = renderer.get();
  joint_rad_ = config_.rig.wrist_upright_rad;
}

World::~World() = default;

void World::Refill(double initial_ml) {
  physics_ = std::make_unique<PourPhysics>(source_.cavity(), target_.cavity(), rig_.X_WR(),
                                           initial_ml, physics_parameters_);
}

bool World::TargetAtRest() const {
  const PourState& s = physics_->state();
  return s.in_flight_ml <= 0.0 && s.flow_ml_s <= 0.0 && s.time_s - s.last_arrival_s >= 1.0;
}

RenderState World::MakeRenderState() const {
  const PourState& s = physics_->state();
  RenderState r;
  r.frame_index = frame_index_;
  r.time_s = time_s();
  r.X_WS = rig_.X_WS(tilt_rad());
  r.target_ml = s.target_ml;
  r.target_surface_z_W = physics_->TargetSurfaceHeightW();
  r.target_temperature_c = s.target_temperature_c;
  r.source_temperature_c = s.source_temperature_c;
  r.wetted_height_m = s.wetted_height_m;
  r.flow_ml_s = s.flow_ml_s;
  // The stream: in-flight parcels, newest (at the lip) first, split where the flow paused.
  const double t = s.time_s;
  const double gap = 2.5 * frame_period_s() / config_.liquid.physics_substeps;
  std::vector<StreamPoint> line;
  double last_emitted = 0.0;
  const auto& parcels = physics_->parcels();
  for (auto it = parcels.rbegin(); it != parcels.rend(); ++it) {
    if (it->ends_s < t) continue;
    if (!line.empty() && last_emitted - it->emitted_s > gap) {
      if (line.size() >= 2) r.stream.push_back(line);
      line.clear();
    }
    const double tau = t - it->emitted_s;
    const Eigen::Vector3d velocity = it->v0_W + Eigen::Vector3d(0, 0, -kGravity * tau);
    const double speed = std::max(velocity.norm(), 0.05);
    const double radius =
        std::clamp(std::sqrt(it->flow_ml_s * 1e-6 / (M_PI * speed)), 0.0008, 0.006);
    line.push_back({it->Position(t), radius});
    last_emitted = it->emitted_s;
  }
  if (line.size() >= 2) r.stream.push_back(line);
  return r;
}

sensors::Frame World::Capture() const {
  sensors::Frame f = CaptureNoiseFree();
  auto clean = std::make_shared<sensors::NoiseFreeImages>();
  clean->rgb = f.rgb.clone();
  clean->depth_mm = f.depth_mm.clone();
  clean->thermal = f.thermal.clone();
  clean->noise = noise_->noise();
  clean->noise_frame = f.index;
  noise_->Apply(f.index, &f.rgb, &f.depth_mm, &f.thermal);
  f.noise_free = std::move(clean);
  return f;
}

sensors::Frame World::CaptureNoiseFree() const {
  return Render(Now());
}

World::Instant World::Now() const {
  const PourState& s = physics_->state();
  Instant now;
  now.render = MakeRenderState();
  sensors::Frame& f = now.frame;
  f.index = frame_index_;
  f.time_s = time_s();
  f.wrist_angle_rad = joint_rad_;
  f.wrist_velocity_rad_s = joint_velocity_;
  f.truth = sensors::FrameTruth{s.source_ml, s.in_flight_ml, s.target_ml, s.spilled_ml};
  if (TargetAtRest()) {
    std::normal_distribution<double> noise(0.0, config_.noise.scale_sigma_ml);
    f.scale_ml = std::max(0.0, std::round(s.target_ml + noise(scale_rng_)));
  }
  return now;
}

sensors::Frame World::Render(Instant now) const {
  RenderedImages images = renderer_->Render(now.render);
  sensors::Frame f = std::move(now.frame);
  f.rgb = std::move(images.rgb);
  f.depth_mm = std::move(images.depth_mm);
  f.thermal = std::move(images.thermal);
  f.truth_mask = std::move(images.truth_mask);
  return f;
}

void World::Advance(double command) {
  const auto& r = config_.rig;
  if (!std::isfinite(command)) command = 0.0;
  command = std::clamp(command, -r.wrist_velocity_limit_rad_s, r.wrist_velocity_limit_rad_s);
  const int n = config_.liquid.physics_substeps;
  const double dt = frame_period_s() / n;
  const double blend = r.wrist_response_s > 0.0 ? 1.0 - std::exp(-dt / r.wrist_response_s) : 1.0;
  for (int i = 0; i < n; ++i) {
    joint_velocity_ += (command - joint_velocity_) * blend;
    joint_rad_ += joint_velocity_ * dt;
    if (std::abs(joint_rad_) > r.wrist_limit_rad) {
      joint_rad_ = std::clamp(joint_rad_, -r.wrist_limit_rad, r.wrist_limit_rad);
      joint_velocity_ = 0.0;
    }
    physics_->Step(dt, rig_.X_WS(tilt_rad()), tilt_rad());
  }
  ++frame_index_;
}

dataset::SequenceMeta World::Meta(double target_ml) const {
  dataset::SequenceMeta m;
  m.source = "sim";
  m.software_version = SoftwareVersion();
  m.container_id = target_.definition().id;
  m.container_name = target_.definition().name;
  m.container_mesh_hash = dataset::MeshHash(target_.solid().vertices, target_.solid().triangles);
  m.source_container_id = source_.definition().id;
  m.frame_rate_hz = config_.rig.frame_rate_hz;
  m.rgb = rig_.rgb_camera();
  m.depth = rig_.depth_camera();
  m.depth.name = "depth";
  m.has_thermal = config_.rig.has_thermal;
  m.thermal = rig_.thermal_camera();
  m.thermal_scale.kelvin_per_count = kThermalKelvinPerCount;
  m.initial_volume_ml = physics_->initial_ml();
  m.target_ml = target_ml;
  m.seed = seed_;
  m.truth = {{"X_WR", sensors::ToRowMajor(rig_.X_WR())},
             {"target_capacity_ml", target_.cavity().capacity_ml()},
             {"discharge_coefficient", sample_.discharge_coefficient},
             {"slosh_frequency_hz", sample_.slosh_frequency_hz},
             {"sim_config", config_.ToJson()}};
  if (const auto& mesh = target_.definition().mesh) {
    m.truth["target_mesh"] = target_.definition().MeshDescription();
    // How the file was read: a reader that read it otherwise would see another container.
    m.truth["target_mesh_load"] = {{"scale", mesh->load.scale},
                                   {"up", geometry::ToString(mesh->load.up)}};
  }
  m.producer = {{"name", "decant sim"}};
  return m;
}

}  // namespace decant::sim
