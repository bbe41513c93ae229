// The calibration panel drives the real widgets over simulated heated-board pairs and over
// OpenCV's own checkerboard sample: the boards are found (or the panel says why not), a solve
// meets the paper's accuracy, excluding a view by its checkbox solves again without it, the
// residual bars and coverage bars follow, the overlay changes with its blend slider, and what is
// saved is what the core reads back. Finding the boards and solving run in the background: the
// solve returns at once and fits what the core fits, and a cancelled open changes nothing. The
// simulated views come from the injected backends (app/ builds them).
#include <QBarSet>
#include <QCheckBox>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QSlider>
#include <QTableWidget>
#include <QtTest>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/backends/backends.h"
#include "decant/calibration/board.h"
#include "decant/calibration/thermal_to_rgb.h"
#include "support/test_support.h"
#include "ui/panels/calibration_panel.h"
#include "ui/workers/job_runner.h"

using namespace decant;
namespace fs = std::filesystem;
using Panel = ui::CalibrationPanel;

class CalibrationPanelTest : public QObject {
  Q_OBJECT

 private:
  decant::testing::TempDir tmp_;

 private Q_SLOTS:
  void solvesSimulatedViewsThenExcludesOneAndSolvesAgain() {
    Panel panel(app::MakeBackends("decant_ui_test"));
    panel.resize(1280, 720);
    panel.show();
    const QString views = QString::fromStdString((tmp_ / "views").string());
    QVERIFY2(panel.CaptureSimulated(views, 10, 1), qPrintable(panel.status()->text()));
    QCOMPARE(panel.mode(), Panel::Mode::kThermalToRgb);
    QCOMPARE(panel.viewCount(), 10);
    QCOMPARE(panel.viewTable()->rowCount(), 10);
    QVERIFY(!panel.solved());
    // Every view either shows its corners or says why it has none.
    int unusable = 0;
    for (int i = 0; i < panel.viewCount(); ++i) {
      const QString thermal = panel.viewTable()->item(i, Panel::kThermal)->text();
      if (thermal == QLatin1String("not found")) {
        ++unusable;
        QVERIFY(panel.viewTable()->item(i, Panel::kReason)->text().contains("thermal"));
        QVERIFY(!(panel.viewTable()->item(i, Panel::kUse)->flags() & Qt::ItemIsUserCheckable));
      } else {
        QCOMPARE(thermal, QStringLiteral("48 corners"));
      }
    }
    QVERIFY(unusable < 5);
    QVERIFY(!panel.rgbImage().isNull());
    QVERIFY(panel.overlayImage().isNull());  // nothing to check before a solve

    QVERIFY2(panel.Solve(), qPrintable(panel.status()->text()));
    QVERIFY(panel.rmsPx() > 0.0 && panel.rmsPx() <= 1.0);
    QVERIFY(panel.status()->text().contains("RMS"));
    QVERIFY(panel.coverageBar(0)->value() > 0);
    QVERIFY(panel.coverageBar(2)->value() > 0);
    int first = -1, used = 0;
    for (int i = 0; i < panel.viewCount(); ++i) {
      if (!panel.usedInFit(i)) continue;
      ++used;
      if (first < 0) first = i;
      QCOMPARE(panel.usedBars()->at(i), panel.residualPx(i));
      QCOMPARE(panel.unusedBars()->at(i), 0.0);
    }
    QVERIFY(first >= 0 && used >= 5);
    const double rms_before = panel.rmsPx();

    // Untick the first used view: it is solved again without it, and its bar turns grey.
    panel.viewTable()->item(first, Panel::kUse)->setCheckState(Qt::Unchecked);
    QVERIFY(panel.jobs()->Wait());  // solved again in the background
    QVERIFY(panel.isExcluded(first));
    QVERIFY(!panel.usedInFit(first));
    QVERIFY(panel.rmsPx() != rms_before);
    QCOMPARE(panel.viewTable()->item(first, Panel::kReason)->text(),
             QStringLiteral("excluded by the user"));
    QCOMPARE(panel.usedBars()->at(first), 0.0);
    QVERIFY(panel.unusedBars()->at(first) > 0.0);  // its residual under the new fit, in grey

    // The overlay is the fit's thermal warped onto RGB; the slider changes the blend.
    panel.SelectView(first);
    QVERIFY(!panel.overlayImage().isNull());
    panel.overlayBlend()->setValue(0);
    const QImage rgb_only = panel.overlayImage();
    panel.overlayBlend()->setValue(100);
    QVERIFY(panel.overlayImage() != rgb_only);

    // What is saved is what the core reads, and loading it back shows the same fit.
    const QString yaml = QString::fromStdString((tmp_ / "thermal_to_rgb.yaml").string());
    QSignalSpy changed(&panel, &Panel::calibrationChanged);
    QVERIFY(panel.SaveYaml(yaml));
    QCOMPARE(changed.count(), 1);
    const auto saved = calibration::ThermalCalibration::Load(yaml.toStdString());
    QCOMPARE(saved.rms_px, panel.rmsPx());
    QCOMPARE(saved.views_used(), used - 1);
    panel.SetExcluded(first, false);  // solves again with it
    QVERIFY(panel.jobs()->Wait());
    QVERIFY(panel.usedInFit(first));
    QVERIFY(panel.LoadYaml(yaml));
    QCOMPARE(panel.rmsPx(), saved.rms_px);
  }

  void solvesOneCamerasIntrinsicsAndSavesCameraInfo() {
    Panel panel(app::MakeBackends("decant_ui_test"));
    panel.boardEdit()->setText(QStringLiteral("9x6"));
    panel.fixAspect()->setChecked(true);
    const QString dir =
        QString::fromStdString((decant::testing::TestDataDir() / "opencv_stereo_left").string());
    QVERIFY2(panel.OpenFolder(dir), qPrintable(panel.status()->text()));
    QCOMPARE(panel.mode(), Panel::Mode::kIntrinsics);
    QVERIFY(panel.viewTable()->isColumnHidden(Panel::kThermal));
    QVERIFY2(panel.Solve(), qPrintable(panel.status()->text()));
    // OpenCV's own result for this sample (left_intrinsics.yml): fx = fy = 535.9, RMS 0.39 px.
    QVERIFY(panel.status()->text().contains("fx 53"));
    QVERIFY(std::abs(panel.rmsPx() - 0.39) < 0.1);
    QVERIFY(panel.coverageBar(3)->value() > 0);
    QVERIFY(!panel.overlayImage().isNull());  // undistorted over the original
    const QString yaml = QString::fromStdString((tmp_ / "left.yaml").string());
    QVERIFY(panel.SaveYaml(yaml));
    std::ifstream in(yaml.toStdString());
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    QVERIFY(text.find("distortion_model: plumb_bob") != std::string::npos);
    QVERIFY(text.find("camera_name: opencv_stereo_left") != std::string::npos);
  }

  void findingAndSolvingRunInTheBackgroundAndCancelChangesNothing() {
    Panel panel(app::MakeBackends("decant_ui_test"));
    panel.resize(1280, 720);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    const fs::path views = tmp_ / "views-jobs";
    QVERIFY2(panel.CaptureSimulated(QString::fromStdString(views.string()), 4, 2),
             qPrintable(panel.status()->text()));
    // The solve returns at once, the table waits for it, and its fit is the core's.
    QVERIFY(panel.StartSolve());
    QVERIFY(panel.jobs()->running());
    QVERIFY(!panel.viewTable()->isEnabled());
    QVERIFY(panel.jobProgress()->isVisible());
    QVERIFY2(panel.jobs()->Wait(), qPrintable(panel.status()->text()));
    QVERIFY(panel.viewTable()->isEnabled());
    calibration::ThermalCalibrationOptions o;
    o.board = calibration::ParseBoard("8x6", 0.03);
    const auto expected = calibration::Resolve(
        calibration::DetectBoards(calibration::LoadImagePairs(views), o), {}, o);
    QCOMPARE(panel.rmsPx(), expected.rms_px);

    // Opening another folder, cancelled: the views and the fit stay as they were.
    const double rms = panel.rmsPx();
    const QString caption = panel.viewCaption()->text();
    panel.boardEdit()->setText(QStringLiteral("9x6"));
    QSignalSpy finished(panel.jobs(), &ui::JobRunner::finished);
    QVERIFY(panel.StartOpenFolder(
        QString::fromStdString((decant::testing::TestDataDir() / "opencv_stereo_left").string())));
    QVERIFY(!panel.boardEdit()->isEnabled());
    QTest::mouseClick(panel.cancelButton(), Qt::LeftButton);
    QVERIFY(!panel.jobs()->Wait());
    QCOMPARE(finished.count(), 1);
    QCOMPARE(finished.at(0).at(1).toBool(), true);  // cancelled
    QVERIFY(panel.status()->text().contains("cancelled"));
    QCOMPARE(panel.mode(), Panel::Mode::kThermalToRgb);
    QCOMPARE(panel.viewCount(), 4);
    QVERIFY(panel.solved());
    QCOMPARE(panel.rmsPx(), rms);
    QCOMPARE(panel.viewCaption()->text(), caption);
    QVERIFY(panel.boardEdit()->isEnabled());
  }

  void badInputIsReportedNotCrashed() {
    Panel panel(app::MakeBackends("decant_ui_test"));
    QVERIFY(!panel.OpenFolder(QStringLiteral("/nonexistent/views")));
    QVERIFY(panel.status()->text().contains("not a directory"));
    QVERIFY(!panel.Solve());
    panel.boardEdit()->setText(QStringLiteral("9x"));
    QVERIFY(!panel.OpenFolder(QString::fromStdString(tmp_.path().string())));
    QVERIFY(panel.status()->text().startsWith("Board:"));
    // A folder of blank images: nothing found, and the solve says so, view by view.
    panel.boardEdit()->setText(QStringLiteral("8x6"));
    const fs::path blank = tmp_ / "blank";
    fs::create_directories(blank);
    for (const char* name : {"a.png", "b.png", "c.png"})
      cv::imwrite((blank / name).string(), cv::Mat(120, 160, CV_8UC1, cv::Scalar(128)));
    QVERIFY(panel.OpenFolder(QString::fromStdString(blank.string())));
    QVERIFY(!panel.Solve());
    QVERIFY(panel.status()->text().contains("found in 0 image(s)"));
    QVERIFY(!panel.LoadYaml(QString::fromStdString((blank / "a.png").string())));
    // A panel given no simulator (the backends are injected) says so instead of capturing.
    Panel bare{ui::Backends{}};
    QVERIFY(!bare.CaptureSimulated(QString::fromStdString((tmp_ / "none").string()), 2, 1));
    QVERIFY2(bare.status()->text().contains("no simulator"), qPrintable(bare.status()->text()));
    QVERIFY(!fs::exists(tmp_ / "none"));
  }
};

QTEST_MAIN(CalibrationPanelTest)
#include "calibration_panel_test.moc"
