// Trains a colour detector for the GUI on a background thread (the Dataset tab's "Train
// detector..."): loads the chosen sequences' crops and labels, runs learning::TrainDetector, and
// reports progress and the end as queued signals, so the window stays responsive. Cancel stops at
// the next iteration with a checkpoint written (the CLI's --resume continues it). Exceptions never
// leave the thread: they end the job with the message.
#pragma once

#include <QObject>
#include <QString>
#include <QStringList>
#include <atomic>
#include <thread>

#include "decant/learning/detector_training.h"

namespace decant::ui {

// Where models trained in the GUI go (beside the shipped ones, in the detector choosers).
QString UserModelsDir();

class TrainWorker : public QObject {
  Q_OBJECT

 public:
  explicit TrainWorker(QObject* parent = nullptr);
  ~TrainWorker() override;  // cancels and waits for a job in progress

  // Starts training on `sequences` (directories with labels) into `model_dir`; false when a job
  // is already running.
  bool Start(const QStringList& sequences, const QString& model_dir,
             const learning::DetectorTrainOptions& options);
  void Cancel();
  bool running() const { return running_.load(); }

 Q_SIGNALS:
  void loading(int done, int total);
  void progress(int iteration, int iterations, double loss, double iterations_per_s);
  // `error` empty on success; `cancelled` when stopped by Cancel (a checkpoint is in model_dir).
  void finished(const QString& model_dir, const QString& error, bool cancelled);

 private:
  std::thread thread_;
  std::atomic<bool> cancel_{false};
  std::atomic<bool> running_{false};
};

}  // namespace decant::ui
