// The main window opens offscreen, shows its panels, grabs to a PNG, and closes cleanly.
#include <QDir>
#include <QImage>
#include <QPixmap>
#include <QTableWidget>
#include <QtTest>

#include <QAction>
#include <QSignalSpy>
#include <cmath>
#include <filesystem>

#include "app/backends/backends.h"
#include "support/test_support.h"
#include "ui/main_window.h"
#include "ui/panels/containers_panel.h"
#include "ui/panels/pour_panel.h"

class MainWindowTest : public QObject {
  Q_OBJECT

 private Q_SLOTS:
  void opensGrabsAndCloses() {
    decant::ui::MainWindow window(decant::app::MakeBackends("decant_ui_test"));
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QCOMPARE(window.containersPanel()->containerCount(), 4);
    QVERIFY(window.ShowPanel(QStringLiteral("containers")));
    QVERIFY(!window.ShowPanel(QStringLiteral("no-such-panel")));

    const QPixmap shot = window.grab();
    QVERIFY(!shot.isNull());
    QVERIFY(shot.width() >= 800);
    const QString dir = qEnvironmentVariable("DECANT_TEST_OUTPUT_DIR", QDir::tempPath());
    QDir().mkpath(dir);
    const QString file = dir + QStringLiteral("/main_window.png");
    QVERIFY(shot.save(file));
    // The picture is not blank: the table and the chart put many colours on it.
    const QImage image(file);
    QVERIFY(!image.isNull());
    QSet<QRgb> colours;
    for (int y = 0; y < image.height(); y += 7) {
      for (int x = 0; x < image.width(); x += 7)
        colours.insert(image.pixel(x, y));
    }
    QVERIFY2(colours.size() > 20,
             qPrintable(QStringLiteral("only %1 colours").arg(colours.size())));

    QVERIFY(window.close());
    QVERIFY(!window.isVisible());
  }

  // The emergency stop is in the window's toolbar, on Esc from any panel, and reaches the robot.
  void escapeFromAnyPanelStopsThePour() {
    decant::testing::TempDir tmp;
    const decant::testing::ScopedCurrentPath in_tmp(tmp.path());
    decant::ui::MainWindow window(decant::app::MakeBackends("decant_ui_test"));
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    auto* pour = window.pourPanel();
    QVERIFY(pour->SelectContainer(QStringLiteral("tan_mug")));
    pour->SetTargetMl(250);
    QSignalSpy finished(pour, &decant::ui::PourPanel::pourFinished);
    QVERIFY(pour->StartPour());
    QTRY_VERIFY_WITH_TIMEOUT(pour->wristVelocity() && std::abs(*pour->wristVelocity()) > 0.1,
                             120000);
    QVERIFY(window.ShowPanel(QStringLiteral("labels")));  // away from the pour view
    QVERIFY(window.emergencyStop()->isEnabled());
    QTest::keyClick(&window, Qt::Key_Escape);
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    QCOMPARE(pour->lastStopReason(), QStringLiteral("emergency stop"));
    QTRY_VERIFY_WITH_TIMEOUT(pour->wristVelocity() && std::abs(*pour->wristVelocity()) < 1e-3,
                             5000);
  }
};

QTEST_MAIN(MainWindowTest)
#include "main_window_test.moc"
