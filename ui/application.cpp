#include "ui/application.h"

#include <cstdio>
#include <exception>

namespace decant::ui {

Application::Application(int& argc, char** argv) : QApplication(argc, argv) {}

bool Application::notify(QObject* receiver, QEvent* event) {
  try {
    return QApplication::notify(receiver, event);
  } catch (const std::exception& e) {
    Report(QString::fromStdString(e.what()));
  } catch (...) {
    Report(QStringLiteral("an unknown error"));
  }
  return true;  // the event was handled, badly: nothing else should see it
}

void Application::Report(const QString& message) {
  last_error_ = message;
  std::fprintf(stderr, "decant: %s\n", qPrintable(message));
  Q_EMIT errorEscaped(message);
}

}  // namespace decant::ui
