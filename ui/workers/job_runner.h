// Runs a panel's long job (re-threshold a frame range, find the boards in a folder) on a
// background thread, one at a time, so that the window stays responsive. The job computes on
// copies it was given and returns the step that applies its result; that step runs on the GUI
// thread, in one go, only when the job ended without being cancelled. Progress and the end are
// queued signals. Cancel is cooperative: the job polls JobControl, and once Cancel() is called
// nothing it computed is applied. Exceptions never leave the thread: a job that throws ends with
// the message (an InputError's text).
#pragma once

#include <QObject>
#include <QString>
#include <atomic>
#include <chrono>
#include <functional>
#include <thread>

namespace decant::ui {

// What a running job sees: whether it was cancelled, and where to report progress. Used on the
// worker thread only.
class JobControl {
 public:
  // Thrown by ThrowIfCancelled (and so from a core callback) to end the job; the runner catches
  // it. Not a std::exception, so that no `catch (const std::exception&)` on the way swallows it.
  struct Cancelled {};

  bool cancelled() const { return cancel_.load(); }
  void ThrowIfCancelled() const {
    if (cancelled()) throw Cancelled{};
  }
  // `done` of `total` steps; `message` (optional) says what is being done. Reports closer than
  // 20 ms apart are dropped, except the first and the last.
  void Progress(int done, int total, const QString& message = QString()) const;

 private:
  friend class JobRunner;
  JobControl(class JobRunner* runner, quint64 id, const std::atomic<bool>& cancel)
      : runner_(runner), id_(id), cancel_(cancel) {}
  JobRunner* runner_;
  quint64 id_;
  const std::atomic<bool>& cancel_;
  mutable std::chrono::steady_clock::time_point last_report_{};
};

class JobRunner : public QObject {
  Q_OBJECT

 public:
  // Runs on the GUI thread when the job ends uncancelled: applies what the job computed.
  using Apply = std::function<void()>;
  // Runs on the worker thread; returns the step that applies its result (may be empty).
  using Job = std::function<Apply(const JobControl&)>;
  // Runs on the GUI thread when the job threw, with the exception's message.
  using Failed = std::function<void(const QString& error)>;

  explicit JobRunner(QObject* parent = nullptr);
  ~JobRunner() override;  // cancels and waits for a job in progress; applies nothing

  // Starts `job`; false when one is running (until its end has been delivered).
  bool Start(const QString& title, Job job, Failed failed = {});
  // Asks the job to stop; from now on nothing it computed is applied. `finished` follows when
  // the thread has stopped.
  void Cancel();
  // Cancels, waits for the thread (a job polls often) and delivers the end now.
  void Stop();
  // Runs the event loop until no job is running (one job's result may start another); true when
  // the last one ended uncancelled and without an error. For scripts and tests; a panel's
  // buttons never wait.
  bool Wait();

  bool running() const { return running_; }
  QString title() const { return title_; }

 Q_SIGNALS:
  void started(const QString& title);
  void progress(int done, int total, const QString& message);
  // After the result was applied (ok), or not: `cancelled`, or `error` with the message.
  void finished(bool ok, bool cancelled, const QString& error);

 private:
  friend class JobControl;
  void Join();
  void Deliver(quint64 id, const Apply& apply, const QString& error, bool cancelled);

  std::thread thread_;
  std::atomic<bool> cancel_{false};
  quint64 id_ = 0;  // of the current job; a delivery for another is stale and dropped
  bool running_ = false;
  bool last_ok_ = false;
  QString title_;
  Failed failed_;
};

}  // namespace decant::ui
