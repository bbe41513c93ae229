// The sequence panel drives the real widgets over a real (simulated) recording: the slider moves
// every view and the chart's cursor, the opacity changes the overlay, bad folders are refused.
#include <QImage>
#include <QLabel>
#include <QSlider>
#include <QtTest>

#include "decant/sim/record.h"
#include "support/test_support.h"
#include "ui/models/volume_series.h"
#include "ui/panels/sequence_panel.h"

using namespace decant;

class SequencePanelTest : public QObject {
  Q_OBJECT

 private:
  decant::testing::TempDir* dir_ = nullptr;
  QString seq_;

 private Q_SLOTS:
  void initTestCase() {
    dir_ = new decant::testing::TempDir;
    sim::RecordOptions r;
    r.target = decant::testing::BuiltinContainer("tan_mug");
    r.source = decant::testing::BuiltinContainer("source_cup");
    r.initial_ml = 380;
    r.target_ml = 150;
    r.seconds = 0.5;
    r.seed = 3;
    r.out = dir_->path() / "pour";
    sim::RecordSequence(r);
    seq_ = QString::fromStdString(r.out.string());
  }
  void aSequenceDeletedWhileOpenIsReportedNotCrashedOn() {
    decant::testing::TempDir tmp;
    std::filesystem::copy(seq_.toStdString(), tmp / "copy",
                          std::filesystem::copy_options::recursive);
    ui::SequencePanel panel;
    panel.resize(1000, 700);
    panel.show();
    QVERIFY(panel.Open(QString::fromStdString((tmp / "copy").string())));
    panel.TogglePlay();
    std::filesystem::remove_all(tmp / "copy");
    panel.slider()->setValue(9);  // as playback or the operator would
    QVERIFY(panel.status()->text().contains(QStringLiteral("is gone (deleted or moved")));
    QVERIFY(!panel.slider()->isEnabled());
    QTest::qWait(200);  // playback stopped: no timer asks for frames of a missing folder
    QVERIFY(panel.status()->text().contains(QStringLiteral("is gone")));
    QVERIFY(!std::filesystem::exists(tmp / "copy"));
    // It opens again once it is back.
    std::filesystem::copy(seq_.toStdString(), tmp / "copy",
                          std::filesystem::copy_options::recursive);
    QVERIFY(panel.Open(QString::fromStdString((tmp / "copy").string())));
    QVERIFY(panel.slider()->isEnabled());
  }
  void cleanupTestCase() { delete dir_; }

  // A colour-only rig's recording (sim record --no-thermal) plays with its thermal view saying
  // there is no thermal camera, not crashing on the image that is not there.
  void aSequenceWithNoThermalCameraPlaysAndSaysSo() {
    sim::RecordOptions r;
    r.target = decant::testing::BuiltinContainer("tan_mug");
    r.source = decant::testing::BuiltinContainer("source_cup");
    r.initial_ml = 380;
    r.target_ml = 150;
    r.seconds = 0.3;
    r.seed = 3;
    r.config.rig.has_thermal = false;
    r.out = dir_->path() / "colour-only";
    sim::RecordSequence(r);
    ui::SequencePanel panel;
    panel.resize(1000, 700);
    panel.show();
    QVERIFY(panel.Open(QString::fromStdString(r.out.string())));
    panel.slider()->setValue(3);
    QCOMPARE(panel.currentFrame(), 3);
    QVERIFY(panel.status()->text().contains(QStringLiteral("frame 4 of")));
    QVERIFY(panel.status()->text().contains(QStringLiteral("no thermal camera")));
    QVERIFY(!panel.rgbView()->pixmap().isNull());
  }

  void seriesComeFromTheRecording() {
    const ui::VolumeSeries s = ui::LoadVolumeSeries(seq_.toStdString());
    QCOMPARE(static_cast<int>(s.time_s.size()), 15);
    QCOMPARE(static_cast<int>(s.truth_ml.size()), 15);
    QVERIFY(s.groundtruth_ml.empty());
    QVERIFY(!s.scale_ml.empty());
  }

  void sliderDrivesTheViews() {
    ui::SequencePanel panel;
    panel.resize(1000, 700);
    panel.show();
    QVERIFY(panel.Open(seq_));
    QCOMPARE(panel.frameCount(), 15);
    QCOMPARE(panel.slider()->maximum(), 14);
    QCOMPARE(panel.cursorPoints(), 2);
    panel.slider()->setValue(7);
    QCOMPARE(panel.currentFrame(), 7);
    QVERIFY(panel.status()->text().contains(QStringLiteral("frame 8 of 15")));
    QVERIFY(!panel.rgbView()->pixmap().isNull());
    panel.StepForward();
    QCOMPARE(panel.currentFrame(), 8);
    panel.StepBack();
    panel.StepBack();
    QCOMPARE(panel.currentFrame(), 6);
    // Opacity changes the overlay only where there is liquid; here there is none yet, so the
    // picture stays; the control is live and bounded.
    panel.opacity()->setValue(100);
    QCOMPARE(panel.opacity()->value(), 100);
  }

  void refusesWhatIsNotASequence() {
    ui::SequencePanel panel;
    QVERIFY(!panel.Open(QString::fromStdString((dir_->path() / "nothing").string())));
    QVERIFY(panel.status()->text().contains(QStringLiteral("Cannot open")));
    QCOMPARE(panel.frameCount(), 0);
  }
};

QTEST_MAIN(SequencePanelTest)
#include "sequence_panel_test.moc"
