// The Pour tab over ROS1, for real: a ROS master of the test's own, decant-sim-node serving the
// simulator on Baxter's and the cameras' topics, and the panel switched to "Baxter over ROS1".
// Pour waits until the robot (enabled through /robot/set_super_enable), the container (located in
// a depth frame from the topics) and the calibration are there, then pours to the target.
#include <QComboBox>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QtTest>
#include <filesystem>

#include "app/backends/backends.h"
#include "decant/geometry/container.h"
#include "support/ros_master.h"
#include "support/test_support.h"
#include "ui/panels/pour_panel.h"

using namespace decant;

class PourPanelRosTest : public QObject {
  Q_OBJECT

 private Q_SLOTS:
  void poursOnBaxterOverRos() {
    decant::testing::TempDir tmp;
    const decant::testing::LocalRosMaster master(tmp.path());
    QVERIFY2(master.up(), master.uri().c_str());
    const decant::testing::Child node(
        std::string(DECANT_SIM_NODE_PATH) +
        " --container small_bowl --initial-ml 350 --seed 11 --real-time-factor 1 > " +
        (tmp / "node.log").string() + " 2>&1");
    const decant::testing::ScopedCurrentPath in_tmp(tmp.path());
    ui::PourPanel panel(app::MakeBackends("decant_ui_test"));
    panel.SetContainers(decant::testing::BuiltinContainers());
    QVERIFY(panel.SelectContainer(QStringLiteral("small_bowl")));
    panel.SetInitialMl(350);
    panel.SetTargetMl(150);
    panel.backendChooser()->setCurrentIndex(
        panel.backendChooser()->findData(QStringLiteral("ros")));
    // The node takes a moment to come up: ask again until the rig is ready.
    bool ready = false;
    for (int i = 0; i < 10 && !ready; ++i) {
      ready = panel.WaitUntilPrepared();
      if (!ready) QTest::qWait(1000);
    }
    QVERIFY2(ready, qPrintable(panel.missing()));
    QVERIFY(panel.pourButton()->isEnabled());
    QVERIFY(panel.readinessLabel()->text().contains(QStringLiteral("enabled")));
    QSignalSpy finished(&panel, &ui::PourPanel::pourFinished);
    QVERIFY2(panel.StartPour(), qPrintable(panel.status()->text()));
    QTRY_VERIFY_WITH_TIMEOUT(panel.framesShown() > 10, 60000);
    QVERIFY(panel.status()->text().contains(QStringLiteral("Baxter")));
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 200000);
    QCOMPARE(panel.lastStopReason(), QStringLiteral("target reached"));
  }
};

QTEST_MAIN(PourPanelRosTest)
#include "pour_panel_ros_test.moc"
