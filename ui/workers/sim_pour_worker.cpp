#include "ui/workers/sim_pour_worker.h"

#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "decant/sim/sim_backend.h"
#include "decant/sim/world.h"

namespace decant::ui {

SimPourWorker::SimPourWorker(QObject* parent) : QObject(parent) {
  timer_.setInterval(66);
  connect(&timer_, &QTimer::timeout, this, &SimPourWorker::Poll);
}

SimPourWorker::~SimPourWorker() {
  if (engine_) engine_->Stop();
}

bool SimPourWorker::Start(const SimPourRequest& r, QString* error) {
  try {
    if (engine_) {
      engine_->Stop();
      engine_.reset();
    }
    const geometry::Container source =
        geometry::ReadCatalogContainer(FindResourceDir() / "containers", "source_cup");
    if (!(r.target_ml > 0.0 && r.target_ml < r.initial_ml))
      throw InputError("the target must be more than 0 and less than what is in the source");
    auto world =
        std::make_unique<sim::World>(sim::SimConfig{}, r.target, source, r.initial_ml, r.seed);
    // Lock step: the simulation runs as fast as the loop, on its own clock.
    backend_ = std::make_unique<sim::SimBackend>(std::move(world));
    engine::EngineOptions options;
    options.controller = r.controller.toStdString();
    engine_ = std::make_unique<engine::Engine>(backend_->frames(), backend_->robot(), options);
    auto request = std::make_shared<engine::PourRequest>();
    request->container = std::make_shared<const geometry::Container>(r.target);
    request->target_ml = r.target_ml;
    request->initial_ml = r.initial_ml;
    request->source_container_id = "source_cup";
    request->sequence = r.sequence.toStdString();
    request->overwrite = true;
    request->seed = r.seed;
    engine_->Post({engine::Command::Type::kStartPour, request, 0.0});
    engine_->Start();
    pours_seen_ = 0;
    ++generation_;
    timer_.start();
    return true;
  } catch (const std::exception& e) {
    if (error) *error = QString::fromStdString(e.what());
    engine_.reset();
    backend_.reset();
    return false;
  }
}

void SimPourWorker::SetTarget(double target_ml) {
  if (engine_ && target_ml > 0.0)
    engine_->Post({engine::Command::Type::kSetTarget, nullptr, target_ml});
}

void SimPourWorker::Stop() {
  if (engine_) engine_->Post({engine::Command::Type::kStop, nullptr, 0.0});
}

void SimPourWorker::EmergencyStop() {
  if (engine_) engine_->Post({engine::Command::Type::kEmergencyStop, nullptr, 0.0});
}

std::shared_ptr<const engine::Snapshot> SimPourWorker::latest() const {
  return engine_ ? engine_->Latest() : last_;
}

std::optional<double> SimPourWorker::wristVelocity() const {
  if (!backend_) return std::nullopt;
  const auto w = backend_->robot().Wrist();
  return w ? std::optional<double>(w->velocity_rad_s) : std::nullopt;
}

std::optional<double> SimPourWorker::wristAngle() const {
  if (!backend_) return std::nullopt;
  const auto w = backend_->robot().Wrist();
  return w ? std::optional<double>(w->position_rad) : std::nullopt;
}

void SimPourWorker::Poll() {
  if (!engine_ || !timer_.isActive()) return;
  last_ = engine_->Latest();
  Q_EMIT updated();
  if (last_->pours_finished > pours_seen_) {
    pours_seen_ = last_->pours_finished;
    timer_.stop();
    // Let the rig run on for a second (the arm comes to rest, the liquid lands), then halt it;
    // it stays until the next pour.
    QTimer::singleShot(1000, this, [this, generation = generation_] {
      if (generation != generation_ || !engine_) return;
      engine_->Stop();
      engine_.reset();
    });
    Q_EMIT finished(last_->last_outcome ? QString::fromStdString(last_->last_outcome->stop_reason)
                                        : QString());
  }
}

}  // namespace decant::ui
