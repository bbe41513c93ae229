// The application's last guard: an exception escaping an event handler is reported and the
// application goes on, instead of Qt aborting it (issue 18: "no exception may reach the top").
#include <QEvent>
#include <QSignalSpy>
#include <QStatusBar>
#include <QtTest>
#include <stdexcept>

#include "app/backends/backends.h"
#include "ui/application.h"
#include "ui/main_window.h"

namespace {

// Throws from its event handler the first time, counts the events after.
class Thrower : public QObject {
 public:
  int handled = 0;
  bool event(QEvent* e) override {
    if (e->type() != QEvent::User) return QObject::event(e);
    if (handled++ == 0) throw std::runtime_error("label '000041.png': 16-bit, 1 channel(s)");
    return true;
  }
};

}  // namespace

class ApplicationTest : public QObject {
  Q_OBJECT

 private Q_SLOTS:
  void anEscapedExceptionIsReportedAndTheApplicationGoesOn() {
    auto* app = qobject_cast<decant::ui::Application*>(QCoreApplication::instance());
    QVERIFY(app != nullptr);
    decant::ui::MainWindow window(decant::app::MakeBackends("decant_ui_test"));
    QObject::connect(app, &decant::ui::Application::errorEscaped, &window,
                     &decant::ui::MainWindow::ReportError);
    QSignalSpy spy(app, &decant::ui::Application::errorEscaped);
    Thrower thrower;
    QCoreApplication::postEvent(&thrower, new QEvent(QEvent::User));
    QCoreApplication::processEvents();
    QCOMPARE(spy.count(), 1);
    QVERIFY(app->lastError().contains("000041.png"));
    QVERIFY(window.statusBar()->currentMessage().contains("000041.png"));
    // The loop survived: the next event is delivered and handled.
    QCoreApplication::postEvent(&thrower, new QEvent(QEvent::User));
    QCoreApplication::processEvents();
    QCOMPARE(thrower.handled, 2);
    QCOMPARE(spy.count(), 1);
  }

  void aSequenceThatCannotBeOpenedSaysWhy() {
    decant::ui::MainWindow window(decant::app::MakeBackends("decant_ui_test"));
    QVERIFY(!window.OpenSequence(QStringLiteral("/nonexistent/seq")));
    QVERIFY(window.statusBar()->currentMessage().contains("not a directory"));
  }
};

int main(int argc, char** argv) {
  decant::ui::Application app(argc, argv);
  ApplicationTest test;
  return QTest::qExec(&test, argc, argv);
}

#include "application_test.moc"
