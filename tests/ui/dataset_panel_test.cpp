// The dataset browser over a folder of small sequences: every sequence is listed with its
// metadata, numbers sort as numbers, the filters narrow the rows, an unreadable sequence is shown
// with its reason, and a double-click opens the sequence in the labelling panel.
#include <QComboBox>
#include <QDir>
#include <QFileInfo>
#include <QLabel>
#include <QLineEdit>
#include <QTabWidget>
#include <QTableView>
#include <QtTest>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <QLineSeries>
#include <QSignalSpy>
#include <QSpinBox>
#include <QStandardPaths>
#include <QTimer>

#include "app/backends/backends.h"
#include "decant/dataset/label_layer.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/pipeline.h"
#include "support/fixtures.h"
#include "support/test_support.h"
#include "ui/main_window.h"
#include "ui/models/detector_models.h"
#include "ui/panels/dataset_panel.h"
#include "ui/panels/labels_panel.h"
#include "ui/workers/train_worker.h"

using namespace decant;
namespace fs = std::filesystem;
using Panel = ui::DatasetPanel;

namespace {

void MakeSequence(const fs::path& dir, const std::string& container, const std::string& source,
                  double initial_ml, double final_ml) {
  decant::testing::TinySequence s;
  s.container = container;
  s.source = source;
  s.initial_ml = initial_ml;
  s.target_ml = 100.0;
  s.frames = 2;
  s.last_scale_ml = final_ml;
  decant::testing::WriteTinySequence(dir, s);
}

}  // namespace

class DatasetPanelTest : public QObject {
  Q_OBJECT

 private:
  decant::testing::TempDir tmp_;
  QString root_;

 private Q_SLOTS:
  void initTestCase() {
    MakeSequence(tmp_ / "a_tan", "tan_mug", "sim", 50.0, 98.0);
    MakeSequence(tmp_ / "b_redgray", "redgray_mug", "robot", 1000.0, 120.0);
    MakeSequence(tmp_ / "c_bowl", "small_bowl", "sim", 300.0, 90.0);
    dataset::LabelLayer(tmp_ / "c_bowl").Save(0, cv::Mat::zeros(24, 32, CV_8UC1), "test");
    fs::create_directories(tmp_ / "d_broken");
    decant::testing::WriteText(tmp_ / "d_broken" / "meta.json", "{");
    // What a hostile probe made: meta.json a folder, frames.csv a folder. Listed, not fatal.
    MakeSequence(tmp_ / "e_meta_dir", "tan_mug", "sim", 50.0, 98.0);
    fs::remove(tmp_ / "e_meta_dir" / "meta.json");
    fs::create_directories(tmp_ / "e_meta_dir" / "meta.json");
    MakeSequence(tmp_ / "f_frames_dir", "tan_mug", "sim", 50.0, 98.0);
    fs::remove(tmp_ / "f_frames_dir" / "frames.csv");
    fs::create_directories(tmp_ / "f_frames_dir" / "frames.csv");
    root_ = QString::fromStdString(tmp_.path().string());
  }

  void listsSortsAndFilters() {
    Panel panel;
    QVERIFY(panel.OpenDataset(root_));
    QCOMPARE(panel.visibleRows(), 6);
    QCOMPARE(panel.textAt(0, Panel::kSequence), QStringLiteral("a_tan"));
    QCOMPARE(panel.textAt(0, Panel::kContainer), QStringLiteral("tan_mug"));
    QCOMPARE(panel.textAt(0, Panel::kFrames), QStringLiteral("2"));
    QCOMPARE(panel.textAt(0, Panel::kFinalMl), QStringLiteral("98.0"));
    QCOMPARE(panel.textAt(0, Panel::kErrorMl), QStringLiteral("-2.0"));
    QCOMPARE(panel.textAt(0, Panel::kLabels), QStringLiteral("thermal 2/2"));
    QCOMPARE(panel.textAt(2, Panel::kLabels), QStringLiteral("thermal 2/2, 1 corrected"));
    QVERIFY(panel.textAt(3, Panel::kLabels).startsWith("unreadable"));
    QVERIFY(panel.textAt(4, Panel::kLabels).startsWith("unreadable"));
    QVERIFY(panel.textAt(4, Panel::kLabels).contains("not a file"));
    QVERIFY(panel.textAt(5, Panel::kLabels).contains("frames.csv"));
    QVERIFY(panel.status()->text().contains("3 unreadable"));

    // Numbers sort as numbers (as text, "1000" would come before "300" and "50").
    panel.table()->sortByColumn(Panel::kInitialMl, Qt::DescendingOrder);
    QCOMPARE(panel.textAt(0, Panel::kInitialMl), QStringLiteral("1000"));
    QCOMPARE(panel.textAt(1, Panel::kInitialMl), QStringLiteral("300"));
    QCOMPARE(panel.textAt(2, Panel::kInitialMl), QStringLiteral("50"));

    panel.filter()->setText(QStringLiteral("MUG"));  // any column, any case
    QCOMPARE(panel.visibleRows(), 2);
    panel.sourceFilter()->setCurrentIndex(panel.sourceFilter()->findData(QStringLiteral("robot")));
    QCOMPARE(panel.visibleRows(), 1);
    QCOMPARE(panel.textAt(0, Panel::kSequence), QStringLiteral("b_redgray"));
    panel.filter()->clear();
    panel.sourceFilter()->setCurrentIndex(0);
    panel.filter()->setText(QStringLiteral("corrected"));
    QCOMPARE(panel.visibleRows(), 1);
    QCOMPARE(panel.textAt(0, Panel::kSequence), QStringLiteral("c_bowl"));

    QVERIFY(!panel.OpenDataset(QStringLiteral("/nonexistent")));
    QVERIFY(panel.status()->text().contains("not a directory"));
  }

  void doubleClickOpensTheSequenceInLabels() {
    ui::MainWindow window(app::MakeBackends("decant_ui_test"));
    auto* panel = window.datasetPanel();
    QVERIFY(panel->OpenDataset(root_));
    panel->table()->sortByColumn(Panel::kSequence, Qt::AscendingOrder);
    QSignalSpy requested(panel, &Panel::openRequested);
    const QModelIndex bowl = panel->table()->model()->index(2, Panel::kSequence);
    Q_EMIT panel->table()->doubleClicked(bowl);
    QCOMPARE(requested.count(), 1);
    QCOMPARE(fs::path(requested.at(0).at(0).toString().toStdString()), tmp_ / "c_bowl");
    auto* tabs = window.findChild<QTabWidget*>();
    QCOMPARE(tabs->currentWidget()->objectName(), QStringLiteral("labels"));
    QCOMPARE(window.labelsPanel()->frameCount(), 2);
    // The unreadable one says why instead of opening.
    panel->OpenRow(3);
    QCOMPARE(requested.count(), 1);
    QVERIFY(panel->status()->text().startsWith("Cannot open"));
  }

  void trainsADetectorInTheBackgroundAndCancels() {
    QStandardPaths::setTestModeEnabled(true);  // models go under ~/.qttest, not the user's
    const fs::path data = tmp_ / "train";
    QVERIFY(decant::testing::RecordPour(data / "pour", "tan_mug", 400.0, 7.0, 3) > 10.0);
    eval::SequenceContext(data / "pour", decant::testing::BuiltinContainer("tan_mug"))
        .WriteThermalLabels();
    Panel panel;
    QVERIFY(panel.OpenDataset(QString::fromStdString(data.string())));
    panel.trainingOptions().net.input_size_px = 32;
    panel.trainingOptions().batch = 1;
    panel.trainingOptions().unroll = 2;
    panel.trainIterations()->setValue(4);
    panel.trainArch()->setCurrentIndex(panel.trainArch()->findData(QStringLiteral("cnn")));
    const QString name = QStringLiteral("test-cnn-%1").arg(QCoreApplication::applicationPid());
    QSignalSpy finished(&panel, &Panel::trainingFinished);
    int ticks = 0;
    QTimer timer;
    QObject::connect(&timer, &QTimer::timeout, [&ticks] { ++ticks; });
    timer.start(10);
    QVERIFY2(panel.TrainDetector(name), qPrintable(panel.status()->text()));
    QVERIFY(!panel.TrainDetector(name));  // one job at a time
    QVERIFY(finished.wait(120000));
    QVERIFY2(finished.at(0).at(1).toString().isEmpty(),
             qPrintable(finished.at(0).at(1).toString()));
    QCOMPARE(finished.at(0).at(2).toBool(), false);
    QCOMPARE(panel.lossSeries()->count(), 4);
    QVERIFY2(ticks > 5, "the event loop kept turning while the detector trained");
    const QString dir = finished.at(0).at(0).toString();
    QVERIFY(QFileInfo::exists(dir + QStringLiteral("/model.json")));
    bool listed = false;
    for (const auto& m : ui::ShippedDetectors())
      listed = listed || m.dir == dir;
    QVERIFY(listed);

    // Cancel stops a long job at its next iteration, with a checkpoint to resume from.
    panel.trainIterations()->setValue(100000);
    QVERIFY(panel.TrainDetector(name + QStringLiteral("-long")));
    QSignalSpy progressed(panel.lossSeries(), &QLineSeries::pointAdded);
    QVERIFY(progressed.wait(120000));
    panel.CancelTraining();
    QVERIFY(finished.wait(120000));
    QCOMPARE(finished.at(1).at(2).toBool(), true);
    QVERIFY(panel.lossSeries()->count() < 100000);
    QVERIFY(
        QFileInfo::exists(finished.at(1).at(0).toString() + QStringLiteral("/checkpoint.json")));
    QDir(dir).removeRecursively();
    QDir(finished.at(1).at(0).toString()).removeRecursively();
  }
};

QTEST_MAIN(DatasetPanelTest)
#include "dataset_panel_test.moc"
