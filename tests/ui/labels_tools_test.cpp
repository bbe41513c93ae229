// The labelling panel's tools over a recorded simulated pour with its thermal labels: polygon and
// flood fill, carrying a label forward and re-running the thermal threshold over a frame range
// (each one undo step), scale anchors that move the re-run ground truth, the jump to the next
// frame to review, play and step, linked zoom, hover read-outs, and export for other tools.
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QMouseEvent>
#include <QSpinBox>
#include <QUndoStack>
#include <QtTest>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/dataset/derived_files.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/detection.h"
#include "decant/eval/pipeline.h"
#include "decant/learning/network_detector.h"
#include "support/csv_table.h"
#include "support/fixtures.h"
#include "support/shared_pours.h"
#include "support/test_support.h"
#include "ui/panels/labels_panel.h"
#include "ui/widgets/image_view.h"
#include "ui/widgets/label_canvas.h"
#include "ui/widgets/volume_chart.h"

using namespace decant;
namespace fs = std::filesystem;

namespace {

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

void Click(QWidget* w, QPoint at, Qt::KeyboardModifiers modifiers = Qt::NoModifier) {
  QTest::mouseClick(w, Qt::LeftButton, modifiers, at);
}

double LastGroundTruth(const fs::path& seq) {
  return decant::testing::CsvTable::Read(seq / "groundtruth.csv").LastNumber("volume_ml");
}

}  // namespace

class LabelsToolsTest : public QObject {
  Q_OBJECT

 private:
  decant::testing::TempDir tmp_;
  fs::path seq_;
  int liquid_frame_ = -1;  // a frame whose thermal label has liquid

  QString Seq() const { return QString::fromStdString(seq_.string()); }

 private Q_SLOTS:
  void initTestCase() {
    seq_ = tmp_ / "pour";
    QVERIFY(decant::testing::SharedPour(seq_, /*labelled=*/true) > 50.0);
    const eval::SequenceContext context(seq_, decant::testing::BuiltinContainer("tan_mug"));
    dataset::LabelLayer layer(seq_);
    for (int f = 0; f < context.reader().frame_count(); ++f) {
      if (cv::countNonZero(layer.Original(f)) > 500) liquid_frame_ = f;
    }
    QVERIFY(liquid_frame_ > 0);
  }

  void polygonAndFloodFillAreBinaryAndUndoable() {
    ui::LabelsPanel panel;
    panel.resize(1100, 800);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QVERIFY(panel.Open(Seq()));
    auto* canvas = panel.canvas();
    const cv::Mat original = panel.currentLabel();
    canvas->SetTool(ui::LabelCanvas::Tool::kPolygon);
    Click(canvas, canvas->ImageToWidget({100, 100}));
    Click(canvas, canvas->ImageToWidget({200, 100}));
    Click(canvas, canvas->ImageToWidget({200, 180}));
    QCOMPARE(canvas->polygon().size(), std::size_t(3));
    QTest::keyClick(canvas, Qt::Key_Return);
    QVERIFY(canvas->polygon().empty());
    const cv::Mat filled = panel.currentLabel();
    QCOMPARE(int(filled.at<uchar>(110, 180)), 255);  // inside the triangle
    QCOMPARE(int(filled.at<uchar>(170, 110)), int(original.at<uchar>(170, 110)));  // outside
    QCOMPARE(cv::countNonZero((filled != 0) & (filled != 255)), 0);
    QCOMPARE(panel.undoStack()->count(), 1);
    QCOMPARE(panel.undoStack()->text(0), QStringLiteral("polygon fill"));

    // Flood fill from a table pixel: more tolerance, more region; Shift-click takes it away.
    canvas->SetTool(ui::LabelCanvas::Tool::kFlood);
    panel.undoStack()->undo();
    canvas->SetFloodTolerance(0);
    QVERIFY(canvas->FloodFill({20, 460}));
    const int tight = cv::countNonZero(panel.currentLabel());
    panel.undoStack()->undo();
    QVERIFY(Same(panel.currentLabel(), original));
    canvas->SetFloodTolerance(40);
    Click(canvas, canvas->ImageToWidget({20, 460}));
    const int loose = cv::countNonZero(panel.currentLabel());
    QVERIFY(loose > tight);
    Click(canvas, canvas->ImageToWidget({20, 460}), Qt::ShiftModifier);
    QCOMPARE(int(panel.currentLabel().at<uchar>(460, 20)), 0);
    QCOMPARE(panel.undoStack()->count(), 2);
  }

  void carryForwardAndRethresholdAreOneUndoStepEach() {
    ui::LabelsPanel panel;
    QVERIFY(panel.Open(Seq()));
    const int first = liquid_frame_ - 10;
    panel.ShowFrame(first);
    panel.canvas()->SetTool(ui::LabelCanvas::Tool::kBrush);
    panel.canvas()->SetLabel(cv::Mat::zeros(480, 640, CV_8UC1));
    QVERIFY(panel.canvas()->FloodFill({320, 470}));  // something to carry
    const cv::Mat carried = panel.currentLabel();
    const cv::Mat before_last = panel.WorkingLabel(first + 5);
    panel.rangeEnd()->setValue(first + 5);
    panel.CarryForward();
    for (int f = first + 1; f <= first + 5; ++f)
      QVERIFY(Same(panel.WorkingLabel(f), carried));
    QVERIFY(!Same(panel.WorkingLabel(first + 6), carried));
    panel.undoStack()->undo();
    QVERIFY(Same(panel.WorkingLabel(first + 5), before_last));

    // Re-running the threshold unchanged gives back the thermal labels exactly; raising it labels
    // less liquid.
    dataset::LabelLayer layer(seq_);
    panel.ShowFrame(liquid_frame_);
    panel.rangeEnd()->setValue(liquid_frame_);
    panel.thresholdOffset()->setValue(0.0);
    const int steps = panel.undoStack()->index();
    QVERIFY2(panel.Rethreshold(), qPrintable(panel.status()->text()));
    QVERIFY(Same(panel.currentLabel(), layer.Original(liquid_frame_)));
    panel.thresholdOffset()->setValue(6.0);
    QVERIFY(panel.Rethreshold());
    QCOMPARE(panel.undoStack()->index(), steps + 2);
    const int raised = cv::countNonZero(panel.currentLabel());
    QVERIFY(raised < cv::countNonZero(layer.Original(liquid_frame_)));
    QVERIFY(cv::countNonZero(panel.currentLabel() & ~layer.Original(liquid_frame_)) == 0);
    QVERIFY(panel.Save());
    std::ifstream log(seq_ / "labels_edited" / "edits.jsonl");
    const std::string text((std::istreambuf_iterator<char>(log)), {});
    QVERIFY(text.find("offset 6") != std::string::npos);
    // Leave the sequence as it was for the other tests.
    fs::remove_all(seq_ / "labels_edited");
  }

  void proposeFromDetectorIsOneUndoStepAndReviewFindsDisagreement() {
    // A small, untrained single-frame CNN: what it proposes is whatever it says, exactly.
    const fs::path model = tmp_ / "tiny-cnn";
    learning::DetectorConfig config;
    config.arch = learning::DetectorArch::kCnn;
    config.input_size_px = 32;
    learning::DetectorNet(config, 7).Save(model, {});
    ui::LabelsPanel panel;
    QVERIFY(panel.Open(Seq()));
    const int first = liquid_frame_ - 2;
    panel.ShowFrame(first);
    panel.rangeEnd()->setValue(liquid_frame_);
    const cv::Mat before = panel.WorkingLabel(liquid_frame_).clone();
    const int steps = panel.undoStack()->index();
    QVERIFY2(panel.ProposeFromDetector(QString::fromStdString(model.string())),
             qPrintable(panel.status()->text()));
    QCOMPARE(panel.undoStack()->index(), steps + 1);
    eval::SequenceContext context(seq_, decant::testing::BuiltinContainer("tan_mug"));
    learning::DetectorNet net = learning::DetectorNet::Load(model);
    const cv::Rect roi = eval::SequenceRoi(context);
    for (int f = first; f <= liquid_frame_; ++f) {
      const cv::Mat expected =
          learning::DetectInRoi(net, context.reader().ReadFrame(f, dataset::kRgb).rgb, roi) >= 0.5f;
      QVERIFY2(Same(panel.WorkingLabel(f), expected), qPrintable(QString::number(f)));
    }
    panel.undoStack()->undo();
    QVERIFY(Same(panel.WorkingLabel(liquid_frame_), before));
    QVERIFY(!panel.ProposeFromDetector(QString::fromStdString((tmp_ / "none").string())));
    QVERIFY(panel.status()->text().contains(QStringLiteral("no model.json")));

    // Saved detections that disagree with the thermal label send Review there.
    // (A run that did not finish, without its detections.json, is not read.)
    {
      dataset::DetectionsWriter detections(seq_, "tiny-cnn");
      for (int f = 0; f <= 5; ++f)
        detections.Write(f, cv::Mat(480, 640, CV_8UC1, cv::Scalar(f == 5 ? 255 : 0)));
      ui::LabelsPanel unfinished;
      QVERIFY(unfinished.Open(Seq()));
      const auto none = unfinished.ReviewFrames();
      QVERIFY(!none.count(5) || !none.at(5).contains(QStringLiteral("disagree")));
      detections.Finish({});
    }
    ui::LabelsPanel again;
    QVERIFY(again.Open(Seq()));
    const auto review = again.ReviewFrames();
    QVERIFY(review.count(5));
    QVERIFY(review.at(5).contains(QStringLiteral("disagree")));
    fs::remove_all(seq_ / "detections");
  }

  void anchorsMoveTheGroundTruth() {
    ui::LabelsPanel panel;
    QVERIFY(panel.Open(Seq()));
    QVERIFY2(panel.RerunGroundTruth(), qPrintable(panel.status()->text()));
    const double plain = LastGroundTruth(seq_);
    // Every static reading after the pour said to be 40 ml more.
    const dataset::SequenceReader reader(seq_);
    int anchored = 0;
    for (const auto& r : reader.records()) {
      if (r.index < reader.frame_count() - 40 || !r.scale_ml) continue;
      panel.ShowFrame(r.index);
      panel.anchorMl()->setValue(*r.scale_ml + 40.0);
      panel.SetAnchor();
      ++anchored;
    }
    QVERIFY(anchored >= 10);
    QCOMPARE(int(panel.anchors().size()), anchored);
    QCOMPARE(panel.volumeChart()->anchorPoints(), anchored);
    QVERIFY(panel.hasUnsavedChanges());
    QVERIFY(panel.RerunGroundTruth());  // saves first
    QVERIFY(!panel.hasUnsavedChanges());
    QCOMPARE(int(dataset::LabelLayer(seq_).ScaleAnchors().size()), anchored);
    QVERIFY(LastGroundTruth(seq_) > plain + 15.0);
    // Undo takes an anchor back; frames.csv never changed.
    panel.undoStack()->undo();
    QCOMPARE(int(panel.anchors().size()), anchored - 1);
    QVERIFY(!dataset::SequenceReader(seq_).records().back().scale_ml ||
            *dataset::SequenceReader(seq_).records().back().scale_ml < plain + 30.0);

    // Export for other tools carries the anchors beside the readings.
    const fs::path out = tmp_ / "export";
    QVERIFY(panel.Export(QString::fromStdString(out.string())));
    QVERIFY(fs::exists(out / "labels_coco.json"));
    QVERIFY(fs::exists(out / "masks" / "000000.png"));
    std::ifstream csv(out / "volumes.csv");
    std::string header;
    std::getline(csv, header);
    QVERIFY(header.find("scale_anchor_ml") != std::string::npos);
    QVERIFY(header.find("groundtruth_ml") != std::string::npos);
    fs::remove_all(seq_ / "labels_edited");
  }

  void reviewJumpPlayStepZoomAndReadout() {
    ui::LabelsPanel panel;
    panel.resize(1100, 800);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QVERIFY(panel.Open(Seq()));
    // An edit at frame 100: the next frame to review after 90 is it, or something flagged sooner.
    panel.ShowFrame(100);
    QVERIFY(panel.canvas()->FloodFill({320, 470}));
    panel.ShowFrame(90);
    panel.NextReview();
    const auto review = panel.ReviewFrames();
    QCOMPARE(review.at(100), QStringLiteral("edited, unsaved"));
    QCOMPARE(panel.currentFrame(), review.upper_bound(90)->first);
    QVERIFY(panel.currentFrame() <= 100);
    QVERIFY(panel.status()->text().contains("review:"));
    panel.ShowFrame(100);
    panel.PreviousReview();
    QVERIFY(panel.currentFrame() < 100);

    // Transport: steps, then play at 4x until it moves, and pause.
    panel.ShowFrame(10);
    panel.StepForward();
    QCOMPARE(panel.currentFrame(), 11);
    panel.StepBack();
    QCOMPARE(panel.currentFrame(), 10);
    panel.speed()->setCurrentIndex(panel.speed()->findData(4.0));
    panel.TogglePlay();
    QVERIFY(panel.playing());
    QTRY_VERIFY(panel.currentFrame() > 14);
    panel.TogglePlay();
    QVERIFY(!panel.playing());

    // One viewport for every image view.
    panel.canvas()->SetViewport(4.0, {0.3, 0.6});
    QCOMPARE(panel.thermalView()->zoom(), 4.0);
    QCOMPARE(panel.depthView()->centreFraction(), QPointF(0.3, 0.6));
    panel.depthView()->SetViewport(2.0, {0.5, 0.5});
    QCOMPARE(panel.canvas()->zoom(), 2.0);

    // Hovering reads out the pixel.
    const QPoint at = panel.canvas()->ImageToWidget({320, 300});
    QTest::mouseMove(panel.canvas(), at);
    QVERIFY2(panel.readout()->text().contains("RGB"), qPrintable(panel.readout()->text()));
    QVERIFY(panel.readout()->text().contains("depth"));
  }
};

QTEST_MAIN(LabelsToolsTest)
#include "labels_tools_test.moc"
