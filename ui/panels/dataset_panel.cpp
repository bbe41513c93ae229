#include "ui/panels/dataset_panel.h"

#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QDateTime>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QItemSelectionModel>
#include <QLabel>
#include <QLineEdit>
#include <QLineSeries>
#include <QPushButton>
#include <QRegularExpression>
#include <QSortFilterProxyModel>
#include <QSpinBox>
#include <QStandardItemModel>
#include <QTableView>
#include <QVBoxLayout>
#include <QValueAxis>
#include <limits>

#include "decant/base/error.h"
#include "decant/dataset/catalog.h"
#include "ui/conversions.h"
#include "ui/workers/train_worker.h"

namespace decant::ui {

namespace {

constexpr int kDirRole = Qt::UserRole + 1;

// Source and free-text filters together: a row shows when it matches both.
class DatasetFilter : public QSortFilterProxyModel {
 public:
  using QSortFilterProxyModel::QSortFilterProxyModel;
  void SetSource(const QString& source) {
    source_ = source;
    invalidateFilter();
  }

 protected:
  bool filterAcceptsRow(int row, const QModelIndex& parent) const override {
    if (!source_.isEmpty() &&
        sourceModel()->index(row, DatasetPanel::kSource, parent).data().toString() != source_)
      return false;
    return QSortFilterProxyModel::filterAcceptsRow(row, parent);
  }

 private:
  QString source_;
};

QStandardItem* Number(double value, int decimals) {
  auto* item = new QStandardItem;
  // Stored as a number so that the column sorts numerically; shown rounded.
  item->setData(decimals == 0 ? QVariant(static_cast<int>(value)) : QVariant(value), Qt::EditRole);
  item->setData(QString::number(value, 'f', decimals), Qt::DisplayRole);
  item->setData(value, Qt::UserRole);
  item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
  return item;
}

}  // namespace

DatasetPanel::DatasetPanel(QWidget* parent)
    : QWidget(parent),
      model_(new QStandardItemModel(0, kColumns, this)),
      proxy_(new DatasetFilter(this)),
      table_(new QTableView(this)),
      filter_(new QLineEdit(this)),
      source_(new QComboBox(this)),
      status_(new QLabel(tr("Open a folder of recorded sequences (a dataset from `decant-cli sim "
                            "dataset`, or pours recorded here)."),
                         this)),
      trainer_(new TrainWorker(this)),
      train_arch_(new QComboBox(this)),
      train_iterations_(new QSpinBox(this)),
      train_(new QPushButton(tr("Train detector..."), this)),
      cancel_(new QPushButton(tr("Cancel training"), this)),
      loss_(new QLineSeries),
      loss_view_(new QChartView(this)) {
  model_->setHorizontalHeaderLabels({tr("Sequence"), tr("Source"), tr("Container"), tr("Frames"),
                                     tr("Seconds"), tr("Initial ml"), tr("Target ml"),
                                     tr("Final ml"), tr("Error ml"), tr("Labels"),
                                     tr("Ground truth"), tr("Estimates")});
  proxy_->setSourceModel(model_);
  proxy_->setFilterCaseSensitivity(Qt::CaseInsensitive);
  proxy_->setFilterKeyColumn(-1);  // any column
  proxy_->setSortRole(Qt::UserRole);
  table_->setModel(proxy_);
  table_->setSortingEnabled(true);
  table_->sortByColumn(kSequence, Qt::AscendingOrder);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->verticalHeader()->hide();
  filter_->setPlaceholderText(tr("Filter: any column (container, status, name...)"));
  filter_->setClearButtonEnabled(true);
  source_->addItem(tr("All sources"), QString());
  source_->addItem(tr("Simulated"), QStringLiteral("sim"));
  source_->addItem(tr("Robot"), QStringLiteral("robot"));
  auto* open = new QPushButton(tr("Open dataset..."), this);
  auto* refresh = new QPushButton(tr("Refresh"), this);
  auto* label = new QPushButton(tr("Open in Labels"), this);

  auto* bar = new QHBoxLayout;
  bar->addWidget(open);
  bar->addWidget(refresh);
  bar->addWidget(filter_, 1);
  bar->addWidget(source_);
  bar->addWidget(label);
  train_arch_->addItem(tr("LSTM-CNN"), QStringLiteral("lstm"));
  train_arch_->addItem(tr("single-frame CNN"), QStringLiteral("cnn"));
  train_arch_->addItem(tr("multi-frame CNN"), QStringLiteral("mf"));
  train_iterations_->setRange(1, 1000000);
  train_iterations_->setValue(train_options_.iterations);
  train_iterations_->setSuffix(tr(" iterations"));
  train_->setToolTip(
      tr("Train a colour detector on the selected sequences' labels (all shown when none is "
         "selected), in the background"));
  cancel_->setEnabled(false);
  auto* chart = new QChart;
  chart->addSeries(loss_);
  chart->legend()->hide();
  chart->setTitle(tr("training loss"));
  auto* x = new QValueAxis;
  x->setTitleText(tr("iteration"));
  auto* y = new QValueAxis;
  y->setTitleText(tr("loss"));
  chart->addAxis(x, Qt::AlignBottom);
  chart->addAxis(y, Qt::AlignLeft);
  loss_->attachAxis(x);
  loss_->attachAxis(y);
  loss_view_->setChart(chart);
  loss_view_->setMinimumHeight(160);
  loss_view_->hide();
  auto* train_bar = new QHBoxLayout;
  train_bar->addWidget(train_arch_);
  train_bar->addWidget(train_iterations_);
  train_bar->addWidget(train_);
  train_bar->addWidget(cancel_);
  train_bar->addStretch(1);
  auto* layout = new QVBoxLayout(this);
  layout->addLayout(bar);
  layout->addWidget(table_, 1);
  layout->addLayout(train_bar);
  layout->addWidget(loss_view_);
  status_->setWordWrap(true);
  layout->addWidget(status_);

  connect(open, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Open a dataset folder"));
    if (!dir.isEmpty()) OpenDataset(dir);
  });
  connect(refresh, &QPushButton::clicked, this, &DatasetPanel::Refresh);
  connect(label, &QPushButton::clicked, this, [this] {
    const QModelIndex current = table_->currentIndex();
    if (current.isValid()) OpenRow(current.row());
  });
  connect(table_, &QTableView::doubleClicked, this,
          [this](const QModelIndex& index) { OpenRow(index.row()); });
  connect(filter_, &QLineEdit::textChanged, this, [this] { ApplyFilter(); });
  connect(source_, &QComboBox::currentIndexChanged, this, [this] { ApplyFilter(); });
  connect(train_, &QPushButton::clicked, this, [this] { TrainDetector(); });
  connect(cancel_, &QPushButton::clicked, this, &DatasetPanel::CancelTraining);
  connect(trainer_, &TrainWorker::loading, this, [this](int done, int total) {
    status_->setText(tr("Training: loading sequence %1 of %2...").arg(done).arg(total));
  });
  connect(trainer_, &TrainWorker::progress, this,
          [this, x, y](int it, int total, double loss, double rate) {
            loss_->append(it, loss);
            x->setRange(0, total);
            y->setRange(0, std::max(y->max(), loss * 1.1));
            const double eta = rate > 0 ? (total - it) / rate : 0.0;
            status_->setText(tr("Training: iteration %1 of %2, loss %3, %4 it/s, %5 s left")
                                 .arg(it)
                                 .arg(total)
                                 .arg(loss, 0, 'f', 4)
                                 .arg(rate, 0, 'f', 2)
                                 .arg(eta, 0, 'f', 0));
          });
  connect(trainer_, &TrainWorker::finished, this,
          [this](const QString& dir, const QString& error, bool cancelled) {
            train_->setEnabled(true);
            cancel_->setEnabled(false);
            if (!error.isEmpty())
              status_->setText(tr("Training failed: %1").arg(error));
            else if (cancelled)
              status_->setText(
                  tr("Training cancelled; its checkpoint is in %1 (decant-cli train detector "
                     "... --resume continues it)")
                      .arg(dir));
            else
              status_->setText(tr("Trained %1: it is in the detector choosers now").arg(dir));
            Q_EMIT trainingFinished(dir, error, cancelled);
          });
}

bool DatasetPanel::training() const {
  return trainer_->running();
}

void DatasetPanel::CancelTraining() {
  trainer_->Cancel();
}

bool DatasetPanel::TrainDetector(const QString& name) {
  if (trainer_->running()) {
    status_->setText(tr("A detector is training already"));
    return false;
  }
  QStringList sequences;
  const auto selected = table_->selectionModel()->selectedRows();
  if (!selected.isEmpty()) {
    for (const QModelIndex& index : selected)
      sequences << sequenceAt(index.row());
  } else {
    for (int row = 0; row < visibleRows(); ++row)
      sequences << sequenceAt(row);
  }
  sequences.removeAll(QString());
  if (sequences.isEmpty()) {
    status_->setText(tr("Train detector: no sequences (open a dataset)"));
    return false;
  }
  learning::DetectorTrainOptions options = train_options_;
  try {
    options.net.arch =
        learning::DetectorArchFromString(train_arch_->currentData().toString().toStdString());
    options.iterations = train_iterations_->value();
    options.Validate();
  } catch (const std::exception& e) {
    status_->setText(tr("Train detector: %1").arg(ToQString(e.what())));
    return false;
  }
  const QString model_name =
      !name.isEmpty()
          ? name
          : QStringLiteral("%1-%2").arg(
                train_arch_->currentData().toString(),
                QDateTime::currentDateTime().toString(QStringLiteral("yyyyMMdd-hhmmss")));
  loss_->clear();
  loss_view_->show();
  train_->setEnabled(false);
  cancel_->setEnabled(true);
  status_->setText(tr("Training %1 on %2 sequence(s)...").arg(model_name).arg(sequences.size()));
  return trainer_->Start(sequences, UserModelsDir() + QStringLiteral("/") + model_name, options);
}

bool DatasetPanel::OpenDataset(const QString& directory) {
  std::vector<dataset::SequenceSummary> sequences;
  try {
    sequences = dataset::ScanDataset(directory.toStdString());
  } catch (const InputError& e) {
    status_->setText(ToQString(e.what()));
    return false;
  }
  directory_ = directory;
  model_->removeRows(0, model_->rowCount());
  int unreadable = 0, corrected = 0;
  for (const auto& s : sequences) {
    QList<QStandardItem*> row;
    for (int c = 0; c < kColumns; ++c) {
      row << new QStandardItem;
      // A number that is not there sorts below every number.
      if (c >= kFrames && c <= kErrorMl)
        row.back()->setData(std::numeric_limits<double>::lowest(), Qt::UserRole);
    }
    row[kSequence]->setText(ToQString(s.name));
    row[kSequence]->setData(ToQString(s.name), Qt::UserRole);
    row[kSequence]->setData(QString::fromStdString(s.dir.string()), kDirRole);
    if (!s.error.empty()) {
      ++unreadable;
      row[kLabels]->setText(tr("unreadable: %1").arg(ToQString(s.error)));
      row[kLabels]->setToolTip(ToQString(s.error));
      for (auto* item : row)
        item->setForeground(QColor(0xc0, 0x20, 0x20));
      model_->appendRow(row);
      continue;
    }
    auto text = [](QStandardItem* item, const QString& t) {
      item->setText(t);
      item->setData(t, Qt::UserRole);
    };
    text(row[kSource], ToQString(s.source));
    text(row[kContainer], ToQString(s.container_id));
    delete row[kFrames];
    row[kFrames] = Number(s.frames, 0);
    delete row[kSeconds];
    row[kSeconds] = Number(s.duration_s, 1);
    delete row[kInitialMl];
    row[kInitialMl] = Number(s.initial_ml, 0);
    delete row[kTargetMl];
    row[kTargetMl] = Number(s.target_ml, 0);
    if (s.final_ml) {
      delete row[kFinalMl];
      row[kFinalMl] = Number(*s.final_ml, 1);
      if (s.target_ml > 0.0) {
        delete row[kErrorMl];
        row[kErrorMl] = Number(*s.final_ml - s.target_ml, 1);
      }
    }
    text(row[kLabels], ToQString(s.LabelStatus()));
    text(row[kGroundTruth], s.ground_truth ? tr("yes") : tr("no"));
    QStringList estimates;
    for (const auto& e : s.estimates)
      estimates << ToQString(e);
    text(row[kEstimates], estimates.join(QStringLiteral(", ")));
    corrected += s.edited_labels > 0 ? 1 : 0;
    model_->appendRow(row);
  }
  table_->resizeColumnsToContents();
  Q_EMIT datasetOpened(directory);
  status_->setText(tr("%1: %2 sequence(s), %3 with corrected labels%4. Double-click one to open "
                      "it in Labels.")
                       .arg(directory)
                       .arg(sequences.size())
                       .arg(corrected)
                       .arg(unreadable ? tr(", %1 unreadable").arg(unreadable) : QString()));
  return true;
}

void DatasetPanel::Refresh() {
  if (!directory_.isEmpty()) OpenDataset(directory_);
}

void DatasetPanel::ApplyFilter() {
  static_cast<DatasetFilter*>(proxy_)->SetSource(source_->currentData().toString());
  proxy_->setFilterRegularExpression(QRegularExpression(QRegularExpression::escape(filter_->text()),
                                                        QRegularExpression::CaseInsensitiveOption));
}

int DatasetPanel::visibleRows() const {
  return proxy_->rowCount();
}

QString DatasetPanel::sequenceAt(int row) const {
  return proxy_->index(row, kSequence).data(kDirRole).toString();
}

QString DatasetPanel::textAt(int row, Column column) const {
  return proxy_->index(row, column).data(Qt::DisplayRole).toString();
}

void DatasetPanel::OpenRow(int row) {
  const QString dir = sequenceAt(row);
  if (dir.isEmpty()) return;
  if (textAt(row, kLabels).startsWith(tr("unreadable"))) {
    status_->setText(tr("Cannot open %1: %2").arg(textAt(row, kSequence), textAt(row, kLabels)));
    return;
  }
  Q_EMIT openRequested(dir);
}

}  // namespace decant::ui
