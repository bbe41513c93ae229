#include "ui/workers/pour_worker.h"

#include <QCoreApplication>
#include <QFileInfo>
#include <chrono>
#include <utility>

#include "decant/base/error.h"
#include "decant/perception/container_locator.h"

namespace decant::ui {

struct PourWorker::Prepared {
  QString key;
  std::unique_ptr<Rig> rig;  // from the backends; null when building it failed
  bool ros = false;
  Readiness readiness;

  bool ok() const { return rig != nullptr; }
  sensors::FrameSource& Frames() { return rig->frames(); }
  robot::RobotInterface& Robot() { return rig->robot(); }
};

namespace {

// The robot connected and enabled, the container located in the first depth frame.
void CheckRig(const geometry::Container& target, robot::RobotInterface& robot,
              sensors::FrameSource& frames, double wait_s, Readiness* r) {
  r->robot = robot.Enable(wait_s) && robot.State().enabled;
  const auto state = robot.State();
  r->robot_text =
      r->robot ? QObject::tr("%1, enabled").arg(QString::fromStdString(robot.name()))
               : QObject::tr("%1 did not enable%2")
                     .arg(QString::fromStdString(robot.name()),
                          state.message.empty()
                              ? QString()
                              : QStringLiteral(": ") + QString::fromStdString(state.message));
  const auto frame = frames.Next(wait_s);
  if (!frame) {
    r->located_text = QObject::tr("no frame from the cameras in %1 s").arg(wait_s);
    return;
  }
  const auto& rig = frames.rig();
  const auto located = perception::LocateContainer(frame->depth_mm, rig.depth, target, rig.rgb);
  r->located = located.ok();
  r->located_text =
      r->located ? QObject::tr("located (fit %1 mm)").arg(located.fit_rmse_m * 1000.0, 0, 'f', 1)
                 : QString::fromStdString(located.message);
}

}  // namespace

QString Readiness::missing() const {
  QStringList parts;
  if (!robot) parts << QObject::tr("robot: %1").arg(robot_text);
  if (!located) parts << QObject::tr("container: %1").arg(located_text);
  if (!calibration) parts << QObject::tr("calibration: %1").arg(calibration_text);
  return parts.join(QStringLiteral("; "));
}

PourWorker::PourWorker(Backends backends, QObject* parent)
    : QObject(parent), backends_(std::move(backends)) {
  timer_.setInterval(66);
  connect(&timer_, &QTimer::timeout, this, &PourWorker::Poll);
  prepare_timer_.setInterval(50);
  connect(&prepare_timer_, &QTimer::timeout, this, &PourWorker::CollectPrepared);
  readiness_.robot_text = tr("not connected");
  readiness_.located_text = tr("not located yet");
  readiness_.calibration_text = tr("not loaded");
}

PourWorker::~PourWorker() {
  if (engine_) engine_->Stop();
  if (preparing_.valid()) preparing_.wait();
}

QString PourWorker::SceneKey(const PourSettings& r) {
  return QStringLiteral("%1|%2|%3|%4|%5|%6|%7")
      .arg(QString::fromStdString(r.target.definition().id))
      .arg(r.initial_ml)
      .arg(r.seed)
      .arg(r.calibration, r.backend, r.rig_file)
      .arg(r.thermal_camera ? 1 : 0);
}

void PourWorker::Prepare(const PourSettings& request) {
  if (running()) return;
  const QString key = SceneKey(request);
  if ((rig_ && rig_->key == key) || (preparing_.valid() && preparing_key_ == key)) return;
  if (preparing_.valid()) preparing_.wait();  // a scene being prepared is replaced
  preparing_key_ = key;
  readiness_ = Readiness{};
  readiness_.robot_text = tr("connecting...");
  readiness_.located_text = tr("locating...");
  readiness_.calibration_text = tr("loading...");
  Q_EMIT prepared();
  // Building the world (ray-tracing the scene) and locating the container take about a second.
  preparing_ = std::async(std::launch::async, [request, key, make_rig = backends_.make_rig] {
    auto rig = std::make_unique<Prepared>();
    rig->key = key;
    rig->ros = request.backend == QLatin1String("ros");
    Readiness& r = rig->readiness;
    try {
      if (!make_rig) throw InputError("no robot and camera backends were given to this window");
      RigRequest build;
      build.backend = request.backend.toStdString();
      build.target = std::make_shared<const geometry::Container>(request.target);
      build.initial_ml = request.initial_ml;
      build.seed = request.seed;
      build.calibration = request.calibration.toStdString();
      // The thermal checkbox is the simulator's: a ROS rig's cameras say whether it has one.
      build.thermal_camera = rig->ros || request.thermal_camera;
      build.rig_file = request.rig_file.toStdString();
      rig->rig = make_rig(build);
      if (rig->ros) {
        const std::string calibration = rig->Frames().rig().calibration;
        r.calibration =
            calibration.empty() || QFileInfo::exists(QString::fromStdString(calibration));
        r.calibration_text = calibration.empty()
                                 ? QObject::tr("the rig's camera geometry (no YAML in the rig)")
                                 : QString::fromStdString(calibration);
      } else if (request.calibration.isEmpty()) {
        r.calibration = true;
        r.calibration_text = QObject::tr("the simulated cameras' geometry");
      } else {
        r.calibration = QFileInfo::exists(request.calibration);
        r.calibration_text = r.calibration ? QFileInfo(request.calibration).fileName()
                                           : QObject::tr("%1 is missing").arg(request.calibration);
      }
      CheckRig(request.target, rig->Robot(), rig->Frames(), rig->ros ? 5.0 : 1.0, &r);
    } catch (const std::exception& e) {
      r.robot = r.located = r.calibration = false;
      r.robot_text = r.located_text = r.calibration_text = QString::fromStdString(e.what());
    }
    return rig;
  });
  prepare_timer_.start();
}

void PourWorker::CollectPrepared() {
  if (!preparing_.valid() ||
      preparing_.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return;
  prepare_timer_.stop();
  // The engine runs on the old rig's frames, robot and clock: stop it before they go.
  if (engine_) {
    engine_->Stop();
    engine_.reset();
  }
  rig_ = preparing_.get();
  readiness_ = rig_->readiness;
  Q_EMIT prepared();
}

Readiness PourWorker::PrepareNow(const PourSettings& request) {
  Prepare(request);
  while (preparing_.valid()) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
    CollectPrepared();
  }
  return readiness_;
}

bool PourWorker::Start(const PourSettings& r, QString* error) {
  try {
    if (!(r.target_ml > 0.0 && r.target_ml < r.initial_ml))
      throw InputError("the target must be more than 0 and less than what is in the source");
    if (engine_) {
      engine_->Stop();
      engine_.reset();
    }
    // A rig is poured on once: the next pour prepares a fresh scene.
    if (!rig_ || rig_->key != SceneKey(r) || !rig_->ok()) PrepareNow(r);
    if (!readiness_.ready()) throw InputError(readiness_.missing().toStdString());
    engine::EngineOptions options;
    options.controller = r.controller.toStdString();
    options.interpolate_steps = r.interpolate_steps;
    options.detector = engine::DetectorKindFromString(r.detector.toStdString());
    options.detector_model = r.detector_model.toStdString();
    options.estimator = !r.volume_model.isEmpty() ? engine::EstimatorKind::kModelFree
                        : engine::IsNetwork(options.detector)
                            ? engine::EstimatorKind::kModelBasedDetector
                            : engine::EstimatorKind::kModelBasedThermal;
    options.volume_model = r.volume_model.toStdString();
    options.outflow = engine::DefaultOutflow(options.estimator, r.backend == QStringLiteral("sim"));
    options.likelihood_scale = engine::DefaultLikelihoodScale(options.outflow);
    options.bins.count = engine::DefaultBins(options.outflow);
    if (const auto settle_s = rig_->rig->settle_s()) options.settle_s = *settle_s;
    engine_ = std::make_unique<engine::Engine>(rig_->Frames(), rig_->Robot(), options);
    auto request = std::make_shared<engine::PourRequest>();
    request->container = std::make_shared<const geometry::Container>(r.target);
    request->target_ml = r.target_ml;
    request->initial_ml = r.initial_ml;
    request->source_container_id = geometry::kSourceCupId;
    request->sequence = r.sequence.toStdString();
    request->overwrite = true;
    request->seed = r.seed;
    engine_->Post({engine::Command::Type::kStartPour, request, 0.0});
    engine_->Start();
    rig_->key += QStringLiteral("|poured");  // never prepared-for-a-pour again
    pours_seen_ = 0;
    ++generation_;
    timer_.start();
    return true;
  } catch (const std::exception& e) {
    if (error) *error = QString::fromStdString(e.what());
    engine_.reset();
    return false;
  }
}

void PourWorker::SetTarget(double target_ml) {
  if (engine_ && target_ml > 0.0)
    engine_->Post({engine::Command::Type::kSetTarget, nullptr, target_ml});
}

void PourWorker::Stop() {
  if (engine_) engine_->Post({engine::Command::Type::kStop, nullptr, 0.0});
}

void PourWorker::EmergencyStop() {
  if (engine_) {
    engine_->Post({engine::Command::Type::kEmergencyStop, nullptr, 0.0});
  } else if (rig_ && rig_->ok()) {
    rig_->Robot().SafeStop();
  }
}

std::shared_ptr<const engine::Snapshot> PourWorker::latest() const {
  return engine_ ? engine_->Latest() : last_;
}

std::optional<double> PourWorker::wristVelocity() const {
  if (!rig_ || !rig_->ok()) return std::nullopt;
  const auto w = rig_->Robot().Wrist();
  return w ? std::optional<double>(w->velocity_rad_s) : std::nullopt;
}

std::optional<double> PourWorker::wristAngle() const {
  if (!rig_ || !rig_->ok()) return std::nullopt;
  const auto w = rig_->Robot().Wrist();
  return w ? std::optional<double>(w->position_rad) : std::nullopt;
}

QString PourWorker::robotState() const {
  if (!rig_ || !rig_->ok()) return tr("not connected");
  const auto s = rig_->Robot().State();
  if (s.error) return tr("error: %1").arg(QString::fromStdString(s.message));
  if (s.stopped) return tr("e-stop asserted");
  return s.enabled ? tr("enabled") : tr("disabled");
}

void PourWorker::Poll() {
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
