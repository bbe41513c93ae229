// The main window opens offscreen, shows its panels, grabs to a PNG, and closes cleanly.
#include <QDir>
#include <QImage>
#include <QPixmap>
#include <QTableWidget>
#include <QtTest>

#include "ui/main_window.h"
#include "ui/panels/containers_panel.h"

class MainWindowTest : public QObject {
  Q_OBJECT

 private Q_SLOTS:
  void opensGrabsAndCloses() {
    decant::ui::MainWindow window;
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
};

QTEST_MAIN(MainWindowTest)
#include "main_window_test.moc"
