// The 3D view of a recorded pour: the depth points, the table, the located container and the
// liquid's surface at the recorded volume. Under Xvfb (the suite's command) VTK draws into the
// Qt6 OpenGL widget and the picture shows the liquid; without a display the scene is still built
// and the view says it has no OpenGL.
#include <QApplication>
#include <QImage>
#include <QLabel>
#include <QtTest>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "support/fixtures.h"
#include "support/shared_pours.h"
#include "support/test_support.h"
#include "ui/panels/scene_panel.h"
#include "ui/widgets/scene_view.h"

using namespace decant;
namespace fs = std::filesystem;

class ScenePanelTest : public QObject {
  Q_OBJECT

 private:
  decant::testing::TempDir tmp_;

 private Q_SLOTS:
  void showsPointsTableContainerAndLiquid() {
    const fs::path seq = tmp_ / "pour";
    QVERIFY(decant::testing::SharedPour(seq, /*labelled=*/false) > 50.0);

    ui::ScenePanel panel;
    panel.resize(800, 600);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QVERIFY2(panel.Open(QString::fromStdString(seq.string())), qPrintable(panel.status()->text()));
    // Frame 0: nothing poured yet, so points, table and container only.
    QCOMPARE(panel.view()->sceneActors(), 3);
    QVERIFY(panel.liquidHeightM() < 0.0);
    QVERIFY(panel.status()->text().contains("points"));
    const QImage before = panel.view()->Render();
    panel.ShowFrame(panel.frameCount() - 1);
    QCOMPARE(panel.view()->sceneActors(), 4);
    // The surface stands where the poured volume fills the mug: above the floor, below the rim.
    QVERIFY(panel.liquidHeightM() > 0.01 && panel.liquidHeightM() < 0.12);
    QVERIFY(panel.status()->text().contains("simulated truth"));
    if (!panel.view()->hasGl())
      QSKIP("no OpenGL here (offscreen): the scene was checked, not drawn");
    const QImage after = panel.view()->Render();
    QVERIFY(!after.isNull());
    // Both pictures are drawn, not uninitialised memory: most of the view is the background
    // (0.12, 0.12, 0.14), the corners included. (A widget framebuffer that VTK had spoilt on its
    // first render read back as noise, and the liquid's count below passed on noise.)
    auto background = [](const QImage& image) {
      auto is_background = [&](int x, int y) {
        const QColor c = image.pixelColor(x, y);
        return std::abs(c.red() - 31) <= 3 && std::abs(c.green() - 31) <= 3 &&
               std::abs(c.blue() - 36) <= 3;
      };
      const int w = image.width() - 1, h = image.height() - 1;
      if (!is_background(0, 0) || !is_background(w, 0) || !is_background(0, h) ||
          !is_background(w, h))
        return 0.0;
      int n = 0, all = 0;
      for (int y = 0; y <= h; y += 2) {
        for (int x = 0; x <= w; x += 2, ++all)
          n += is_background(x, y) ? 1 : 0;
      }
      return static_cast<double>(n) / all;
    };
    QVERIFY2(background(before) > 0.5, qPrintable(QString::number(background(before))));
    QVERIFY2(background(after) > 0.5, qPrintable(QString::number(background(after))));
    // The liquid is drawn: light blue pixels that frame 0's picture did not have.
    auto blue = [](const QImage& image) {
      int n = 0;
      for (int y = 0; y < image.height(); y += 2) {
        for (int x = 0; x < image.width(); x += 2) {
          const QColor c = image.pixelColor(x, y);
          if (c.blue() > 150 && c.blue() > c.red() + 80 && c.green() > 60) ++n;
        }
      }
      return n;
    };
    QVERIFY2(blue(after) > blue(before) + 20,
             qPrintable(QStringLiteral("%1 vs %2").arg(blue(after)).arg(blue(before))));
  }
};

int main(int argc, char** argv) {
  // The suite runs under xvfb-run; by hand without a display, build the scene offscreen.
  if (qEnvironmentVariableIsEmpty("DISPLAY")) qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  ScenePanelTest test;
  return QTest::qExec(&test, argc, argv);
}
#include "scene_panel_test.moc"
