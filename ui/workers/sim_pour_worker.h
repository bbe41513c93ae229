// A closed-loop pour in the simulator for the GUI: owns the simulated rig and the engine (which
// runs on its own thread), takes the operator's commands, and hands out the engine's latest
// snapshot. The GUI polls `latest()` on a timer: the mailbox never makes the loop wait, so a busy
// GUI only misses snapshots.
#pragma once

#include <QObject>
#include <QString>
#include <QTimer>
#include <memory>
#include <optional>

#include "decant/engine/engine.h"
#include "decant/geometry/container.h"

namespace decant::sim {
class SimBackend;
}

namespace decant::ui {

struct SimPourRequest {
  geometry::Container target;
  double initial_ml = 350.0;
  double target_ml = 150.0;
  std::uint64_t seed = 0;
  QString controller = QStringLiteral("paper");
  QString sequence;  // where to record
};

class SimPourWorker : public QObject {
  Q_OBJECT

 public:
  explicit SimPourWorker(QObject* parent = nullptr);
  ~SimPourWorker() override;

  // Builds a fresh simulated rig and starts pouring; false (with the reason in `error`) for a
  // request the engine refuses.
  bool Start(const SimPourRequest& request, QString* error);
  void SetTarget(double target_ml);
  void Stop();
  void EmergencyStop();
  bool running() const { return engine_ != nullptr && timer_.isActive(); }
  std::shared_ptr<const engine::Snapshot> latest() const;
  // The simulated wrist as the robot backend reports it (after a pour too, until the next).
  std::optional<double> wristVelocity() const;
  std::optional<double> wristAngle() const;

 Q_SIGNALS:
  void updated();                        // a new snapshot may be there (about 15 Hz)
  void finished(const QString& reason);  // the pour ended

 private:
  void Poll();

  std::unique_ptr<sim::SimBackend> backend_;
  std::unique_ptr<engine::Engine> engine_;
  std::shared_ptr<const engine::Snapshot> last_;
  QTimer timer_;
  int pours_seen_ = 0;
  int generation_ = 0;  // which pour a delayed halt belongs to
};

}  // namespace decant::ui
