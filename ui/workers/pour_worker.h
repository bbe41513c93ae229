// A closed-loop pour for the GUI, in the simulator (in process) or on Baxter and the rig's cameras
// over ROS1 (a real robot, or decant-sim-node): owns the rig and the engine (which runs on its own
// thread), takes the operator's commands, and hands out the engine's latest snapshot. The GUI polls
// `latest()` on a timer: the mailbox never makes the loop wait, so a busy GUI only misses
// snapshots.
//
// The rig comes from the injected backends (ui/backends.h: app/ builds the simulator or Baxter over
// ROS1); the worker never builds one itself.
//
// Before a pour the rig is prepared: the robot is connected and enabled, the target container is
// located in the first depth frame, and the calibration is known (a YAML, or the cameras' own
// geometry). The panel lets the operator pour only when all three are there, and says which is
// not. Preparing runs in the background; `prepared()` says when it is done.
#pragma once

#include <QObject>
#include <QString>
#include <QTimer>
#include <future>
#include <memory>
#include <optional>

#include "decant/engine/engine.h"
#include "decant/geometry/container.h"
#include "ui/backends.h"

namespace decant::ui {

struct PourSettings {
  geometry::Container target;
  double initial_ml = 350.0;
  double target_ml = 150.0;
  std::uint64_t seed = 0;
  QString controller = QStringLiteral("paper");
  QString sequence;     // where to record
  QString calibration;  // a thermal-to-RGB YAML; empty: the simulated cameras' geometry
  QString backend = QStringLiteral("sim");  // "sim" or "ros"
  // ros: the rig's cameras as a meta.json; empty: the /decant/rig parameter.
  QString rig_file;
  // The liquid detector: "thermal", or a colour network ("lstm", "cnn", "mf") with its model
  // directory.
  QString detector = QStringLiteral("thermal");
  QString detector_model;
  // The estimator: empty for the model-based HMM (the container's model), or a model-free
  // volume network's directory (reads the colour detector's detections).
  QString volume_model;
  // sim: the simulated rig has a thermal camera; false: a colour-only rig (`--no-thermal`).
  bool thermal_camera = true;
  // The controller reads the volume between the filter's bin steps (EngineOptions).
  bool interpolate_steps = false;
};

// What a pour needs, each with what the panel shows for it.
struct Readiness {
  bool robot = false, located = false, calibration = false;
  QString robot_text, located_text, calibration_text;
  bool ready() const { return robot && located && calibration; }
  // "container not located: ...", joined; empty when ready.
  QString missing() const;
};

class PourWorker : public QObject {
  Q_OBJECT

 public:
  explicit PourWorker(Backends backends, QObject* parent = nullptr);
  ~PourWorker() override;

  // Whether the backends can pour over ROS1.
  bool hasRos() const { return backends_.has_ros; }

  // Builds the rig for `request` (its scene: container, source volume, seed, calibration) and
  // checks it in the background; `prepared()` follows. Ignored while pouring.
  void Prepare(const PourSettings& request);
  // The same, waiting for it (with the event loop running).
  Readiness PrepareNow(const PourSettings& request);
  bool preparing() const { return preparing_.valid(); }
  const Readiness& readiness() const { return readiness_; }

  // Starts pouring on the prepared rig (preparing first if the scene changed); false (with the
  // reason in `error`) when something is missing or the engine refuses.
  bool Start(const PourSettings& request, QString* error);
  void SetTarget(double target_ml);
  void Stop();
  void EmergencyStop();
  bool running() const { return engine_ != nullptr && timer_.isActive(); }
  std::shared_ptr<const engine::Snapshot> latest() const;
  // The wrist as the robot backend reports it (after a pour too, until the next).
  std::optional<double> wristVelocity() const;
  std::optional<double> wristAngle() const;
  // The robot's state as its backend reports it ("enabled", "disabled", "e-stop", "error: ...").
  QString robotState() const;

 Q_SIGNALS:
  void prepared();                       // readiness() has changed
  void updated();                        // a new snapshot may be there (about 15 Hz)
  void finished(const QString& reason);  // the pour ended

 private:
  struct Prepared;
  void Poll();
  void CollectPrepared();
  static QString SceneKey(const PourSettings& r);

  Backends backends_;
  std::unique_ptr<Prepared> rig_;  // the prepared (or pouring) rig
  std::future<std::unique_ptr<Prepared>> preparing_;
  QString preparing_key_;
  Readiness readiness_;
  std::unique_ptr<engine::Engine> engine_;
  std::shared_ptr<const engine::Snapshot> last_;
  QTimer timer_;
  QTimer prepare_timer_;
  int pours_seen_ = 0;
  int generation_ = 0;  // which pour a delayed halt belongs to
};

}  // namespace decant::ui
