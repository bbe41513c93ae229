// The labelling panel's long jobs run in the background: a re-threshold over a recorded pour's
// whole frame range returns at once and the event loop keeps turning while it runs (a 10 ms timer
// ticks many times, and sees the job running and its progress moving), it gives exactly the labels
// the thermal labeller gives frame by frame on this thread, as one undo step; and Cancel, clicked
// mid-way, leaves every frame's label byte for byte as it was, unsaved edits included, with no
// undo step added.
#include <QDoubleSpinBox>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTimer>
#include <QUndoStack>
#include <QtTest>
#include <cstring>
#include <filesystem>
#include <opencv2/core.hpp>
#include <set>
#include <vector>

#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/pipeline.h"
#include "support/fixtures.h"
#include "support/shared_pours.h"
#include "support/test_support.h"
#include "ui/panels/labels_panel.h"
#include "ui/widgets/label_canvas.h"
#include "ui/workers/job_runner.h"

using namespace decant;
namespace fs = std::filesystem;

namespace {

// Same size, type and bytes.
bool Identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int r = 0; r < a.rows; ++r) {
    if (std::memcmp(a.ptr(r), b.ptr(r), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

std::vector<cv::Mat> Labels(const ui::LabelsPanel& panel) {
  std::vector<cv::Mat> labels;
  for (int f = 0; f < panel.frameCount(); ++f)
    labels.push_back(panel.WorkingLabel(f).clone());
  return labels;
}

}  // namespace

class LabelsJobsTest : public QObject {
  Q_OBJECT

 private:
  decant::testing::TempDir tmp_;
  fs::path seq_;

  QString Seq() const { return QString::fromStdString(seq_.string()); }

 private Q_SLOTS:
  void initTestCase() {
    seq_ = tmp_ / "pour";
    QVERIFY(decant::testing::SharedPour(seq_, /*labelled=*/true) > 50.0);
  }

  void rethresholdRunsInTheBackgroundAndGivesTheSameLabels() {
    ui::LabelsPanel panel;
    panel.resize(1100, 800);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QVERIFY(panel.Open(Seq()));
    const int last = panel.frameCount() - 1;
    QVERIFY(last >= 100);
    panel.ShowFrame(0);
    panel.rangeEnd()->setValue(last);
    panel.thresholdOffset()->setValue(2.0);
    const int steps = panel.undoStack()->index();

    int ticks = 0, ticks_running = 0;
    std::set<int> midway;  // progress values seen strictly between the start and the end
    QTimer tick;
    tick.setInterval(10);
    connect(&tick, &QTimer::timeout, this, [&] {
      ++ticks;
      if (!panel.jobs()->running()) return;
      ++ticks_running;
      const QProgressBar* bar = panel.jobProgress();
      if (bar->maximum() > 0 && bar->value() > 0 && bar->value() < bar->maximum())
        midway.insert(bar->value());
    });
    tick.start();
    QSignalSpy finished(panel.jobs(), &ui::JobRunner::finished);
    QVERIFY(panel.StartRethreshold());
    // Returned at once: the job runs on, and what would conflict with it waits.
    QVERIFY(panel.jobs()->running());
    QVERIFY(panel.jobProgress()->isVisible());
    QVERIFY(!panel.canvas()->isEnabled());
    QVERIFY(!panel.StartRethreshold());  // one job at a time
    QVERIFY(panel.status()->text().contains("running"));
    QVERIFY(finished.wait(300000));
    tick.stop();
    QCOMPARE(finished.count(), 1);
    QCOMPARE(finished.at(0).at(0).toBool(), true);   // ok
    QCOMPARE(finished.at(0).at(1).toBool(), false);  // not cancelled
    QVERIFY2(ticks_running >= 5, qPrintable(QString::number(ticks_running)));
    QVERIFY2(midway.size() >= 2, qPrintable(QString::number(midway.size())));
    QVERIFY(panel.canvas()->isEnabled());
    QVERIFY(!panel.jobProgress()->isVisible());

    // The labels are the thermal labeller's, frame by frame on this thread, as one undo step.
    QCOMPARE(panel.undoStack()->index(), steps + 1);
    const eval::SequenceContext context(seq_, decant::testing::BuiltinContainer("tan_mug"));
    perception::ThermalLabelOptions options;
    options.offset_c = 2.0;
    const perception::ThermalLabeller labeller = context.Labeller({}, options);
    const dataset::LabelLayer layer(seq_);
    int changed = 0;
    for (int f = 0; f <= last; ++f) {
      const cv::Mat expected =
          labeller.Label(context.reader().ReadFrame(f, dataset::kThermal).thermal).mask;
      QVERIFY2(Identical(panel.WorkingLabel(f), expected), qPrintable(QString::number(f)));
      const cv::Mat original = layer.Original(f);
      if (!original.empty() && cv::countNonZero(original != expected) > 0) ++changed;
    }
    QVERIFY(changed > 0);  // the offset moved some labels
    panel.undoStack()->undo();
    for (int f = 0; f <= last; ++f) {
      const cv::Mat effective = layer.Effective(f);
      QVERIFY(Identical(panel.WorkingLabel(f),
                        effective.empty() ? cv::Mat::zeros(480, 640, CV_8UC1) : effective));
    }
  }

  void cancelMidwayLeavesTheLabelsAsTheyWere() {
    ui::LabelsPanel panel;
    panel.resize(1100, 800);
    panel.show();
    QVERIFY(QTest::qWaitForWindowExposed(&panel));
    QVERIFY(panel.Open(Seq()));
    const int last = panel.frameCount() - 1;
    // An unsaved edit inside the range, which the cancelled job must not touch either.
    panel.ShowFrame(40);
    QVERIFY(panel.canvas()->FloodFill({320, 470}));
    panel.ShowFrame(0);
    panel.rangeEnd()->setValue(last);
    panel.thresholdOffset()->setValue(-3.0);
    const std::vector<cv::Mat> before = Labels(panel);
    const int count = panel.undoStack()->count(), index = panel.undoStack()->index();
    QVERIFY(panel.hasUnsavedChanges());

    bool clicked = false;
    int at = -1, of = -1;
    QTimer tick;
    tick.setInterval(10);
    connect(&tick, &QTimer::timeout, this, [&] {
      const QProgressBar* bar = panel.jobProgress();
      if (clicked || !panel.jobs()->running() || bar->maximum() <= 0) return;
      if (bar->value() * 5 < bar->maximum()) return;  // a fifth of the way
      at = bar->value();
      of = bar->maximum();
      clicked = true;
      QTest::mouseClick(panel.cancelButton(), Qt::LeftButton);
    });
    tick.start();
    QSignalSpy finished(panel.jobs(), &ui::JobRunner::finished);
    QVERIFY(panel.StartRethreshold());
    QVERIFY(finished.wait(300000));
    tick.stop();
    QVERIFY(clicked);
    // Cancelled mid-way.
    QVERIFY2(at < of, qPrintable(QStringLiteral("%1 of %2").arg(at).arg(of)));
    QCOMPARE(finished.at(0).at(0).toBool(), false);  // not ok
    QCOMPARE(finished.at(0).at(1).toBool(), true);   // cancelled
    QVERIFY(panel.status()->text().contains("cancelled"));

    // Nothing applied: every label byte for byte, the undo history, the unsaved state.
    const std::vector<cv::Mat> after = Labels(panel);
    QCOMPARE(after.size(), before.size());
    for (std::size_t f = 0; f < before.size(); ++f)
      QVERIFY2(Identical(after[f], before[f]), qPrintable(QString::number(f)));
    QCOMPARE(panel.undoStack()->count(), count);
    QCOMPARE(panel.undoStack()->index(), index);
    QVERIFY(panel.hasUnsavedChanges());
    QVERIFY(panel.canvas()->isEnabled());

    // And the panel takes the next job: the same range, run to its end, is one undo step.
    panel.rangeEnd()->setValue(20);
    QVERIFY2(panel.Rethreshold(), qPrintable(panel.status()->text()));
    QCOMPARE(panel.undoStack()->index(), index + 1);
    QVERIFY(Identical(panel.WorkingLabel(40), before[40]));  // past the range: still the edit
  }
};

QTEST_MAIN(LabelsJobsTest)
#include "labels_jobs_test.moc"
