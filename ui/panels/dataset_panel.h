// A dataset's sequences in a table, one row each: source, container, volumes (in the source,
// target, at the end and its error), frames and seconds, label status (thermal, corrected), and
// what has been computed (ground truth, estimates). Click a header to sort; type to filter (any
// column; "redgray", "robot", "corrected"); double-click a row, or "Open in Labels", to open the
// sequence for correction. Unreadable sequences are listed with the reason, in red.
#pragma once

#include <QWidget>

#include "decant/learning/detector_training.h"

class QChartView;
class QComboBox;
class QLabel;
class QLineSeries;
class QPushButton;
class QSpinBox;
class QLineEdit;
class QSortFilterProxyModel;
class QStandardItemModel;
class QTableView;

namespace decant::ui {

class TrainWorker;

class DatasetPanel : public QWidget {
  Q_OBJECT

 public:
  enum Column {
    kSequence,
    kSource,
    kContainer,
    kFrames,
    kSeconds,
    kInitialMl,
    kTargetMl,
    kFinalMl,
    kErrorMl,
    kLabels,
    kGroundTruth,
    kEstimates,
    kColumns
  };

  explicit DatasetPanel(QWidget* parent = nullptr);

  // Lists the sequences under `directory`; false (reason in the status line) if it cannot.
  bool OpenDataset(const QString& directory);
  // Scans the same folder again (after a relabelling, say).
  void Refresh();
  int visibleRows() const;
  // The sequence directory of a row as shown (after sorting and filtering).
  QString sequenceAt(int visible_row) const;
  QString textAt(int visible_row, Column column) const;
  QTableView* table() const { return table_; }
  QLineEdit* filter() const { return filter_; }
  QComboBox* sourceFilter() const { return source_; }
  QLabel* status() const { return status_; }
  QString directory() const { return directory_; }

  // "Train detector...": a colour detector trained on the selected sequences (every visible one
  // when none is selected) in the background, its loss plotted as it falls; Cancel stops it. The
  // model goes to UserModelsDir()/<name> and joins the detector choosers. False (reason in the
  // status) when it cannot start.
  bool TrainDetector(const QString& name = QString());
  void CancelTraining();
  bool training() const;
  // What "Train detector..." trains with (the architecture and iterations from the panel's
  // choosers; the rest as set here; defaults as decant-cli's).
  learning::DetectorTrainOptions& trainingOptions() { return train_options_; }
  QComboBox* trainArch() const { return train_arch_; }
  QSpinBox* trainIterations() const { return train_iterations_; }
  QLineSeries* lossSeries() const { return loss_; }

 public Q_SLOTS:
  void OpenRow(int visible_row);

 Q_SIGNALS:
  void openRequested(const QString& sequence_dir);
  void datasetOpened(const QString& directory);
  void trainingFinished(const QString& model_dir, const QString& error, bool cancelled);

 private:
  void ApplyFilter();
  QString directory_;
  QStandardItemModel* model_;
  QSortFilterProxyModel* proxy_;
  QTableView* table_;
  QLineEdit* filter_;
  QComboBox* source_;
  QLabel* status_;
  TrainWorker* trainer_;
  learning::DetectorTrainOptions train_options_;
  QComboBox* train_arch_;
  QSpinBox* train_iterations_;
  QPushButton* train_;
  QPushButton* cancel_;
  QLineSeries* loss_;
  QChartView* loss_view_;
};

}  // namespace decant::ui
