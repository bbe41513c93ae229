// The labels panel drives the real widgets: a brush stroke changes the label, undo and redo walk
// it back and forth, a save round-trips the label file exactly into the layer (never over the
// thermal original), copying the previous frame works, and unsaved work survives a crash.
#include <QLabel>
#include <QMouseEvent>
#include <QUndoStack>
#include <QtTest>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/dataset/sequence.h"
#include "decant/sim/record.h"
#include "support/test_support.h"
#include "ui/panels/labels_panel.h"
#include "ui/widgets/label_canvas.h"

using namespace decant;
namespace fs = std::filesystem;

namespace {

void Drag(ui::LabelCanvas* canvas, QPointF from, QPointF to) {
  const QPoint a = canvas->ImageToWidget(from), b = canvas->ImageToWidget(to);
  QMouseEvent press(QEvent::MouseButtonPress, a, canvas->mapToGlobal(a), Qt::LeftButton,
                    Qt::LeftButton, Qt::NoModifier);
  QCoreApplication::sendEvent(canvas, &press);
  for (int i = 1; i <= 4; ++i) {
    const QPoint p = a + (b - a) * i / 4;
    QMouseEvent move(QEvent::MouseMove, p, canvas->mapToGlobal(p), Qt::NoButton, Qt::LeftButton,
                     Qt::NoModifier);
    QCoreApplication::sendEvent(canvas, &move);
  }
  QMouseEvent release(QEvent::MouseButtonRelease, b, canvas->mapToGlobal(b), Qt::LeftButton,
                      Qt::NoButton, Qt::NoModifier);
  QCoreApplication::sendEvent(canvas, &release);
}

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

std::string Bytes(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

class LabelsPanelTest : public QObject {
  Q_OBJECT

 private:
  decant::testing::TempDir tmp_;
  fs::path seq_;

 private Q_SLOTS:
  void initTestCase() {
    seq_ = tmp_ / "seq";
    sim::RecordOptions r;
    r.target = decant::testing::BuiltinContainer("small_bowl");
    r.source = decant::testing::BuiltinContainer("source_cup");
    r.seconds = 0.2;
    r.seed = 2;
    r.out = seq_;
    sim::RecordSequence(r);
    // Thermal labels to correct: a disc on every frame.
    fs::create_directories(seq_ / "labels");
    for (int i = 0; i < 6; ++i) {
      cv::Mat m = cv::Mat::zeros(480, 640, CV_8UC1);
      cv::circle(m, {320, 240}, 30 + i, cv::Scalar(255), cv::FILLED);
      cv::imwrite((seq_ / "labels" / dataset::FrameFileName(i)).string(), m);
    }
  }

  void strokeUndoRedoAndSaveRoundTrip() {
    ui::LabelsPanel panel;
    panel.resize(900, 700);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QVERIFY(panel.Open(QString::fromStdString(seq_.string())));
    QCOMPARE(panel.frameCount(), 6);
    const cv::Mat original =
        cv::imread((seq_ / "labels/000000.png").string(), cv::IMREAD_UNCHANGED);
    const std::string original_bytes = Bytes(seq_ / "labels/000000.png");
    QVERIFY(Same(panel.currentLabel(), original));

    Drag(panel.canvas(), {100, 100}, {160, 100});
    const cv::Mat stroked = panel.currentLabel();
    QCOMPARE(int(stroked.at<uchar>(100, 100)), 255);
    QCOMPARE(int(stroked.at<uchar>(100, 130)), 255);
    QVERIFY(cv::countNonZero(stroked) > cv::countNonZero(original));
    // Binary: nothing but 0 and 255.
    QCOMPARE(cv::countNonZero((stroked != 0) & (stroked != 255)), 0);
    QCOMPARE(panel.undoStack()->count(), 1);
    QVERIFY(panel.hasUnsavedChanges());

    panel.undoStack()->undo();
    QVERIFY(Same(panel.currentLabel(), original));
    panel.undoStack()->redo();
    QVERIFY(Same(panel.currentLabel(), stroked));

    // The eraser takes some of the original disc away.
    panel.canvas()->SetTool(ui::LabelCanvas::Tool::kEraser);
    Drag(panel.canvas(), {320, 240}, {330, 240});
    QCOMPARE(int(panel.currentLabel().at<uchar>(240, 320)), 0);
    const cv::Mat edited = panel.currentLabel();

    QVERIFY(panel.Save());
    QVERIFY(!panel.hasUnsavedChanges());
    const cv::Mat saved =
        cv::imread((seq_ / "labels_edited/000000.png").string(), cv::IMREAD_UNCHANGED);
    QVERIFY(Same(saved, edited));
    QCOMPARE(Bytes(seq_ / "labels/000000.png"), original_bytes);  // the original is untouched
    std::ifstream log(seq_ / "labels_edited/edits.jsonl");
    std::string line;
    QVERIFY(std::getline(log, line));
    QVERIFY(line.find("\"frame\":0") != std::string::npos);

    // The next frame starts as a copy of this one's correction.
    panel.ShowFrame(1);
    panel.CopyPrevious();
    QVERIFY(Same(panel.currentLabel(), edited));
    panel.undoStack()->undo();
    QVERIFY(Same(panel.currentLabel(),
                 cv::imread((seq_ / "labels/000001.png").string(), cv::IMREAD_UNCHANGED)));
  }

  void aSequenceDeletedWhileOpenRefusesTheSaveAndKeepsTheWork() {
    const fs::path copy = tmp_ / "doomed";
    fs::copy(seq_, copy, fs::copy_options::recursive);
    fs::remove_all(copy / "labels_edited");
    ui::LabelsPanel panel;
    panel.resize(900, 700);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QVERIFY(panel.Open(QString::fromStdString(copy.string())));
    Drag(panel.canvas(), {100, 100}, {160, 100});
    QVERIFY(panel.hasUnsavedChanges());
    fs::remove_all(copy);
    QVERIFY(!panel.Save());
    QVERIFY(panel.status()->text().contains(QStringLiteral("is gone (deleted or moved")));
    QVERIFY(panel.hasUnsavedChanges());  // the work is still in the window
    QVERIFY(!fs::exists(copy));          // and no half sequence of corrections was made
    // Once the folder is back, the same work saves.
    fs::copy(seq_, copy, fs::copy_options::recursive);
    QVERIFY(panel.Save());
    QVERIFY(fs::exists(copy / "labels_edited" / "000000.png"));
  }

  void unsavedWorkSurvivesACrash() {
    cv::Mat unsaved;
    {
      ui::LabelsPanel panel;
      panel.resize(900, 700);
      panel.show();
      QVERIFY(QTest::qWaitForWindowExposed(&panel));
      QVERIFY(panel.Open(QString::fromStdString(seq_.string())));
      panel.ShowFrame(3);
      panel.canvas()->SetTool(ui::LabelCanvas::Tool::kBrush);
      Drag(panel.canvas(), {50, 400}, {90, 420});
      unsaved = panel.currentLabel();
      panel.Autosave();
      // No save: the panel goes as a crash would leave it.
    }
    ui::LabelsPanel again;
    QVERIFY(again.Open(QString::fromStdString(seq_.string())));
    QVERIFY(again.hasUnsavedChanges());
    again.ShowFrame(3);
    QVERIFY(Same(again.currentLabel(), unsaved));
  }
};

QTEST_MAIN(LabelsPanelTest)
#include "labels_panel_test.moc"
