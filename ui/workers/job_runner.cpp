#include "ui/workers/job_runner.h"

#include <QEventLoop>
#include <QMetaObject>
#include <exception>
#include <memory>

namespace decant::ui {

void JobControl::Progress(int done, int total, const QString& message) const {
  const auto now = std::chrono::steady_clock::now();
  if (done > 0 && done < total && now - last_report_ < std::chrono::milliseconds(20)) return;
  last_report_ = now;
  JobRunner* runner = runner_;
  const quint64 id = id_;
  QMetaObject::invokeMethod(
      runner,
      [runner, id, done, total, message] {
        if (runner->running_ && runner->id_ == id) Q_EMIT runner->progress(done, total, message);
      },
      Qt::QueuedConnection);
}

JobRunner::JobRunner(QObject* parent) : QObject(parent) {}

JobRunner::~JobRunner() {
  cancel_ = true;
  Join();
}

void JobRunner::Join() {
  if (thread_.joinable()) thread_.join();
}

bool JobRunner::Start(const QString& title, Job job, Failed failed) {
  if (running_) return false;
  Join();  // the previous job's thread, whose end was delivered
  cancel_ = false;
  running_ = true;
  title_ = title;
  failed_ = std::move(failed);
  const quint64 id = ++id_;
  thread_ = std::thread([this, id, job = std::move(job)] {
    // Shared, so that the delivery stays copyable whatever the result holds.
    auto apply = std::make_shared<Apply>();
    QString error;
    bool cancelled = false;
    try {
      *apply = job(JobControl(this, id, cancel_));
    } catch (const JobControl::Cancelled&) {
      cancelled = true;
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    } catch (...) {
      error = tr("an unknown error");
    }
    if (cancel_) cancelled = true;
    QMetaObject::invokeMethod(
        this, [this, id, apply, error, cancelled] { Deliver(id, *apply, error, cancelled); },
        Qt::QueuedConnection);
  });
  Q_EMIT started(title);
  return true;
}

void JobRunner::Cancel() {
  if (running_) cancel_ = true;
}

void JobRunner::Stop() {
  if (!running_) return;
  cancel_ = true;
  Join();
  running_ = false;  // the queued delivery finds the job ended and drops it
  failed_ = {};
  last_ok_ = false;
  Q_EMIT finished(false, true, QString());
}

void JobRunner::Deliver(quint64 id, const Apply& apply, const QString& error, bool cancelled) {
  if (!running_ || id != id_) return;  // stopped already
  Join();
  running_ = false;
  // A Cancel() that came after the job returned still counts: nothing is applied.
  cancelled = cancelled || cancel_;
  const Failed failed = std::move(failed_);
  failed_ = {};
  QString message = error;
  last_ok_ = !cancelled && message.isEmpty();
  // The result, or the failure, may start the next job (running_ is already false).
  if (last_ok_ && apply) {
    try {
      apply();
    } catch (const std::exception& e) {
      message = QString::fromStdString(e.what());
      last_ok_ = false;
    }
  }
  if (!cancelled && !message.isEmpty() && failed) failed(message);
  Q_EMIT finished(!cancelled && message.isEmpty(), cancelled, message);
}

bool JobRunner::Wait() {
  while (running_) {
    QEventLoop loop;
    connect(this, &JobRunner::finished, &loop, &QEventLoop::quit);
    loop.exec();
  }
  return last_ok_;
}

}  // namespace decant::ui
