// The containers panel drives the real widgets: selecting a row redraws the fill curve, and the
// volume box reads out the height the core computes.
#include <QDoubleSpinBox>
#include <QLabel>
#include <QTableWidget>
#include <QtTest>

#include "decant/geometry/container.h"
#include "support/test_support.h"
#include "ui/models/fill_curve.h"
#include "ui/panels/containers_panel.h"
#include "ui/widgets/fill_curve_chart.h"

using namespace decant;

class ContainersPanelTest : public QObject {
  Q_OBJECT

 private:
  static std::vector<geometry::Container> Load() { return decant::testing::BuiltinContainers(); }

 private Q_SLOTS:
  void fillCurveIsMonotoneAndSpansTheCavity() {
    const auto containers = Load();
    for (const auto& c : containers) {
      const auto curve = ui::SampleFillCurve(c.cavity(), 50);
      QCOMPARE(static_cast<int>(curve.size()), 50);
      QCOMPARE(curve.front().volume_ml, 0.0);
      QVERIFY(qAbs(curve.back().volume_ml - c.cavity().capacity_ml()) < 1e-9);
      for (size_t i = 1; i < curve.size(); ++i)
        QVERIFY(curve[i].volume_ml >= curve[i - 1].volume_ml);
    }
  }

  void selectingARowShowsItsCurveAndHeight() {
    ui::ContainersPanel panel;
    auto containers = Load();
    const double bowl_height_mm = [&] {
      for (const auto& c : containers) {
        if (c.definition().id == "small_bowl") return c.cavity().HeightForVolumeM(150.0) * 1000.0;
      }
      return -1.0;
    }();
    panel.SetContainers(std::move(containers));
    panel.show();
    QCOMPARE(panel.table()->rowCount(), 4);
    QCOMPARE(panel.chart()->pointCount(), 64);

    int bowl_row = -1;
    for (int r = 0; r < panel.table()->rowCount(); ++r) {
      if (panel.table()->item(r, 0)->text() == QStringLiteral("small_bowl")) bowl_row = r;
    }
    QVERIFY(bowl_row >= 0);
    panel.table()->selectRow(bowl_row);
    panel.volumeInput()->setValue(150.0);
    const QString expected = QString::number(bowl_height_mm, 'f', 1) + QStringLiteral(" mm");
    QVERIFY2(panel.heightReadout()->text().startsWith(expected),
             qPrintable(panel.heightReadout()->text() + QStringLiteral(" vs ") + expected));
  }

  void showsWhyContainersFailedToLoad() {
    ui::ContainersPanel panel;
    panel.SetContainers({}, QStringLiteral("mesh 'x.obj': no such file"));
    panel.show();
    QCOMPARE(panel.table()->rowCount(), 0);
    bool found = false;
    for (auto* label : panel.findChildren<QLabel*>())
      found |= label->text().contains(QStringLiteral("x.obj"));
    QVERIFY(found);
  }
};

QTEST_MAIN(ContainersPanelTest)
#include "containers_panel_test.moc"
