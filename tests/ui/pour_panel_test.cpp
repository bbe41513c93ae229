// The live pour view drives a real closed-loop pour in the simulator: the posterior histogram
// fills, the target slider reaches the engine mid-pour, Stop turns the cup upright, and a
// request the engine refuses is reported instead of started. The rig comes from the injected
// backends (app/ builds them), and a panel given none says so.
#include <QCheckBox>
#include <QComboBox>
#include <QFile>
#include <QFileInfo>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QSlider>
#include <QStandardItemModel>
#include <QtTest>
#include <filesystem>
#include <memory>
#include <vector>

#include "app/backends/backends.h"
#include "decant/dataset/sequence.h"
#include "decant/geometry/container.h"
#include "support/test_support.h"
#include "ui/models/detector_models.h"
#include "ui/panels/pour_panel.h"
#include "ui/widgets/colour_bar.h"
#include "ui/widgets/image_view.h"

using namespace decant;

class PourPanelTest : public QObject {
  Q_OBJECT

 private:
  static std::vector<geometry::Container> Load() { return decant::testing::BuiltinContainers(); }

 private Q_SLOTS:
  void pourShowsThePosteriorTakesATargetChangeAndStops() {
    decant::testing::TempDir tmp;
    const decant::testing::ScopedCurrentPath in_tmp(tmp.path());  // the panel records under ./pours
    ui::PourPanel panel(app::MakeBackends("decant_ui_test"));
    panel.resize(1200, 700);
    panel.show();
    panel.SetContainers(Load());
    QVERIFY(panel.SelectContainer(QStringLiteral("small_bowl")));
    QVERIFY(!panel.SelectContainer(QStringLiteral("source_cup")));  // not a target
    panel.SetInitialMl(350);
    panel.SetTargetMl(250);
    panel.betweenSteps()->setChecked(true);
    QSignalSpy finished(&panel, &ui::PourPanel::pourFinished);
    QVERIFY(panel.StartPour());
    QVERIFY(panel.pouring());
    QTRY_VERIFY_WITH_TIMEOUT(panel.framesShown() >= 20, 120000);
    QCOMPARE(panel.histogramBins(), 20);
    QVERIFY(std::abs(panel.histogramMass() - 1.0) < 1e-6);
    // The registered thermal image blends over RGB, with its range in Celsius.
    QVERIFY(panel.thermalRange()->text().isEmpty());
    panel.thermalBlend()->setValue(60);
    QTRY_VERIFY_WITH_TIMEOUT(panel.thermalRange()->text().contains(QStringLiteral("°C")), 60000);
    QTRY_VERIFY_WITH_TIMEOUT(panel.thermalBar()->hi() > panel.thermalBar()->lo(), 60000);
    QCOMPARE(panel.heatmapBar()->hi(), 1.0);
    // The simulated truth is drawn beside the estimate; the status names backend, robot, fps
    // and each stage's time.
    QTRY_VERIFY_WITH_TIMEOUT(panel.truthPoints() > 5, 60000);
    QVERIFY(panel.status()->text().contains(QStringLiteral("robot enabled")));
    QVERIFY(panel.status()->text().contains(QStringLiteral("fps")));
    QVERIFY(panel.status()->text().contains(QStringLiteral("detect")));
    // Hovering the RGB view reads out the pixel: colour, P(liquid), depth and temperature.
    QTest::mouseMove(panel.rgbView(), panel.rgbView()->ImageToWidget({320, 300}).toPoint());
    QVERIFY2(panel.readout()->text().contains(QStringLiteral("P(liquid)")),
             qPrintable(panel.readout()->text()));
    QVERIFY(panel.readout()->text().contains(QStringLiteral("depth")));
    QVERIFY(panel.readout()->text().contains(QStringLiteral("°C")));
    panel.targetSlider()->setValue(200);
    QTRY_VERIFY_WITH_TIMEOUT(panel.status()->text().contains(QStringLiteral("target 200")), 60000);
    panel.Stop();
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 120000);
    QCOMPARE(panel.lastStopReason(), QStringLiteral("operator stop"));
    QVERIFY(!panel.pouring());
    // The pour was recorded.
    bool recorded = false;
    for (const auto& e : std::filesystem::directory_iterator(tmp.path() / "pours")) {
      if (!std::filesystem::exists(e.path() / "control.csv")) continue;
      recorded = true;
      // With the estimate read between the bin steps, as the panel asked.
      QVERIFY(dataset::SequenceReader(e.path()).meta().producer.value("interpolate_steps", false));
    }
    QVERIFY(recorded);
  }

  void escapeIsAnEmergencyStopThatReachesTheRobot() {
    decant::testing::TempDir tmp;
    const decant::testing::ScopedCurrentPath in_tmp(tmp.path());
    ui::PourPanel panel(app::MakeBackends("decant_ui_test"));
    panel.show();
    panel.SetContainers(Load());
    QVERIFY(panel.SelectContainer(QStringLiteral("tan_mug")));
    QVERIFY(panel.targetLabel()->text().contains(QStringLiteral("% full")));
    QVERIFY(panel.emergencyStopButton()->isEnabled());  // always, even before a pour
    panel.SetTargetMl(250);
    QSignalSpy finished(&panel, &ui::PourPanel::pourFinished);
    QVERIFY(panel.StartPour());
    // Wait until the wrist is moving (the pre-tilt), then press Esc.
    QTRY_VERIFY_WITH_TIMEOUT(panel.wristVelocity() && std::abs(*panel.wristVelocity()) > 0.1,
                             120000);
    QTest::keyClick(&panel, Qt::Key_Escape);
    QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 60000);
    QCOMPARE(panel.lastStopReason(), QStringLiteral("emergency stop"));
    // The simulated robot got the safe stop: its wrist comes to rest (within its servo lag).
    QTRY_VERIFY_WITH_TIMEOUT(panel.wristVelocity() && std::abs(*panel.wristVelocity()) < 1e-3,
                             5000);
  }

  void pourWaitsForRobotContainerAndCalibrationAndSaysWhichIsMissing() {
    ui::PourPanel panel(app::MakeBackends("decant_ui_test"));
    panel.SetContainers(Load());
    QVERIFY(panel.SelectContainer(QStringLiteral("redgray_mug")));
    QVERIFY(panel.WaitUntilPrepared());
    QVERIFY(panel.pourButton()->isEnabled());
    QVERIFY(panel.missing().isEmpty());
    QVERIFY(panel.readinessLabel()->text().contains(QStringLiteral("enabled")));
    QVERIFY(panel.readinessLabel()->text().contains(QStringLiteral("located")));
    // A calibration that is not there: Pour stays disabled and says why.
    panel.SetCalibration(QStringLiteral("/nonexistent/thermal_to_rgb.yaml"));
    QVERIFY(!panel.WaitUntilPrepared());
    QVERIFY(!panel.pourButton()->isEnabled());
    QVERIFY2(panel.missing().contains(QStringLiteral("calibration")), qPrintable(panel.missing()));
    QVERIFY(!panel.StartPour());
    panel.SetCalibration(QString());
    QVERIFY(panel.WaitUntilPrepared());
    // Presets: half the chosen mug's capacity, or a round amount.
    const int half = panel.presets()->findText(QStringLiteral("half full"));
    QVERIFY(half > 0);
    panel.presets()->activated(half);
    QVERIFY(panel.targetLabel()->text().contains(QStringLiteral("(50 % full)")));
    panel.presets()->activated(panel.presets()->findText(QStringLiteral("200 ml")));
    QCOMPARE(panel.targetSlider()->value(), 200);
    // Only the simulator is driven from here; the ROS choice is shown, disabled, with the way.
    QCOMPARE(panel.backendChooser()->currentData().toString(), QStringLiteral("sim"));
    // The detector: the thermal threshold by default, or any shipped colour network.
    QComboBox* detector = panel.detectorChooser();
    QCOMPARE(detector->count(), 1 + static_cast<int>(ui::ShippedDetectors().size()));
    QCOMPARE(detector->currentData().toStringList().value(0), QStringLiteral("thermal"));
    for (int i = 1; i < detector->count(); ++i) {
      const QStringList choice = detector->itemData(i).toStringList();
      QVERIFY(QStringList({"lstm", "cnn", "mf"}).contains(choice.value(0)));
      QVERIFY(QFileInfo::exists(choice.value(1) + QStringLiteral("/model.json")));
    }
    // The estimator: model-based by default, or a model-free network. Choosing one chooses the
    // detector it was trained on (its model.json names it); it needs a colour detector, so with
    // the thermal one chosen after it Pour stays disabled and says so.
    QComboBox* estimator = panel.estimatorChooser();
    QCOMPARE(estimator->count(), 1 + static_cast<int>(ui::ShippedVolumeModels().size()));
    QVERIFY(estimator->currentData().toString().isEmpty());
    QVERIFY2(estimator->count() > 1, "the shipped mf-det is offered");
    estimator->setCurrentIndex(estimator->findText(QStringLiteral("(mf-det)"), Qt::MatchEndsWith));
    QVERIFY(estimator->currentIndex() > 0);
    QJsonObject mf_det;
    {
      QFile f(estimator->currentData().toString() + QStringLiteral("/model.json"));
      QVERIFY(f.open(QIODevice::ReadOnly));
      mf_det = QJsonDocument::fromJson(f.readAll()).object();
    }
    QCOMPARE(QFileInfo(detector->currentData().toStringList().value(1)).fileName(),
             mf_det.value(QStringLiteral("detector")).toString());
    QVERIFY(panel.pourButton()->isEnabled());
    QVERIFY(panel.missing().isEmpty());
    detector->setCurrentIndex(0);
    QVERIFY(!panel.pourButton()->isEnabled());
    QVERIFY2(panel.missing().contains(QStringLiteral("colour")), qPrintable(panel.missing()));
    detector->setCurrentIndex(1);
    QVERIFY(panel.pourButton()->isEnabled());
    QVERIFY(panel.missing().isEmpty());
    // A colour-only simulated rig: the model-free pour is ready on it; the thermal detector is
    // not, and Pour says why.
    panel.thermalCamera()->setChecked(false);
    QVERIFY(panel.WaitUntilPrepared());
    QVERIFY(panel.pourButton()->isEnabled());
    estimator->setCurrentIndex(0);
    detector->setCurrentIndex(0);
    QVERIFY(!panel.pourButton()->isEnabled());
    QVERIFY2(panel.missing().contains(QStringLiteral("no thermal camera")),
             qPrintable(panel.missing()));
    panel.thermalCamera()->setChecked(true);
    QVERIFY(panel.WaitUntilPrepared());
    QVERIFY(panel.missing().isEmpty());
  }

  void buildsItsRigOnlyThroughTheInjectedBackends() {
    // Given no backends, the panel says so and pours nothing; ROS is not offered.
    ui::PourPanel bare{ui::Backends{}};
    bare.SetContainers(Load());
    QVERIFY(bare.SelectContainer(QStringLiteral("tan_mug")));
    QVERIFY(!bare.WaitUntilPrepared());
    QVERIFY2(bare.missing().contains(QStringLiteral("no robot and camera backends")),
             qPrintable(bare.missing()));
    QVERIFY(!bare.StartPour());
    auto* model = qobject_cast<QStandardItemModel*>(bare.backendChooser()->model());
    QVERIFY(model && !model->item(1)->isEnabled());
    // The rig is what the injected factory builds, for the panel's scene. (Read after the prepare
    // has been collected: the factory ran on another thread, and the future orders it before.)
    auto asked = std::make_shared<std::vector<ui::RigRequest>>();
    ui::Backends backends = app::MakeBackends("decant_ui_test");
    backends.make_rig = [asked](const ui::RigRequest& r) {
      asked->push_back(r);
      return app::MakeSimRig(r);
    };
    ui::PourPanel panel(backends);
    panel.SetContainers(Load());
    QVERIFY(panel.SelectContainer(QStringLiteral("redgray_mug")));
    panel.SetInitialMl(300);
    QVERIFY2(panel.WaitUntilPrepared(), qPrintable(panel.missing()));
    QVERIFY(!asked->empty());
    QCOMPARE(asked->back().backend, std::string("sim"));
    QCOMPARE(asked->back().target->definition().id, std::string("redgray_mug"));
    QCOMPARE(asked->back().initial_ml, 300.0);
    QVERIFY(asked->back().thermal_camera);
  }

  void refusesATargetAboveTheSource() {
    ui::PourPanel panel(app::MakeBackends("decant_ui_test"));
    panel.SetContainers(Load());
    QVERIFY(panel.SelectContainer(QStringLiteral("tan_mug")));
    panel.SetInitialMl(100);
    panel.SetTargetMl(200);
    QVERIFY(!panel.StartPour());
    QVERIFY(panel.status()->text().contains(QStringLiteral("Cannot pour")));
    QVERIFY(!panel.pouring());
  }
};

QTEST_MAIN(PourPanelTest)
#include "pour_panel_test.moc"
