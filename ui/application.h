// The Qt application, with one last guard. An exception that escapes an event handler (a slot,
// a paint, a timer) would reach Qt's event loop and abort the process, losing unsaved labels.
// Here it is caught, written to stderr and announced (errorEscaped), and the application goes
// on: the main window shows it in its status bar. Panels report their own errors first; this is
// for the one a panel did not expect.
#pragma once

#include <QApplication>
#include <QString>

namespace decant::ui {

class Application : public QApplication {
  Q_OBJECT

 public:
  Application(int& argc, char** argv);
  bool notify(QObject* receiver, QEvent* event) override;
  // The message of the last exception caught here; empty when there was none.
  const QString& lastError() const { return last_error_; }

 Q_SIGNALS:
  void errorEscaped(const QString& message);

 private:
  void Report(const QString& message);
  QString last_error_;
};

}  // namespace decant::ui
