#include "ui/main_window.h"

#include <QAction>
#include <QApplication>
#include <QKeySequence>
#include <QLabel>
#include <QMenuBar>
#include <QPushButton>
#include <QStatusBar>
#include <QTabWidget>
#include <QToolBar>

#include "decant/base/error.h"
#include "decant/base/resources.h"
#include "ui/panels/calibration_panel.h"
#include "ui/panels/containers_panel.h"
#include "ui/panels/dataset_panel.h"
#include "ui/panels/labels_panel.h"
#include "ui/panels/pour_panel.h"
#include "ui/panels/sequence_panel.h"

#include <QCloseEvent>
#include <QFileDialog>
#include <QMessageBox>
#include <QSettings>

namespace decant::ui {

MainWindow::MainWindow(QWidget* parent)
    : QMainWindow(parent),
      tabs_(new QTabWidget(this)),
      pour_(new PourPanel(this)),
      containers_(new ContainersPanel(this)),
      sequence_(new SequencePanel(this)),
      labels_(new LabelsPanel(this)),
      calibration_(new CalibrationPanel(this)),
      dataset_(new DatasetPanel(this)) {
  setWindowTitle(tr("Decant"));
  setObjectName(QStringLiteral("DecantMainWindow"));
  tabs_->addTab(pour_, tr("Pour"));
  pour_->setObjectName(QStringLiteral("pour"));
  tabs_->addTab(containers_, tr("Containers"));
  containers_->setObjectName(QStringLiteral("containers"));
  tabs_->addTab(sequence_, tr("Sequence"));
  sequence_->setObjectName(QStringLiteral("sequence"));
  tabs_->addTab(labels_, tr("Labels"));
  labels_->setObjectName(QStringLiteral("labels"));
  tabs_->addTab(calibration_, tr("Calibration"));
  calibration_->setObjectName(QStringLiteral("calibration"));
  tabs_->addTab(dataset_, tr("Dataset"));
  dataset_->setObjectName(QStringLiteral("dataset"));
  connect(dataset_, &DatasetPanel::openRequested, this, [this](const QString& dir) {
    if (OpenSequence(dir)) ShowPanel(QStringLiteral("labels"));
  });
  setCentralWidget(tabs_);

  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* open = file->addAction(tr("&Open sequence..."));
  open->setShortcut(QKeySequence::Open);
  connect(open, &QAction::triggered, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Open a recorded sequence"));
    if (!dir.isEmpty()) OpenSequence(dir);
  });
  QAction* quit = file->addAction(tr("&Quit"));
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);

  // The emergency stop: in every panel, on Esc from anywhere in the window.
  QToolBar* safety = addToolBar(tr("Safety"));
  safety->setObjectName(QStringLiteral("safety"));
  safety->setMovable(false);
  estop_ = safety->addAction(tr("EMERGENCY STOP (Esc)"));
  estop_->setShortcut(QKeySequence(Qt::Key_Escape));
  estop_->setShortcutContext(Qt::WindowShortcut);
  estop_->setToolTip(
      tr("Halts the arm where it is. A software stop, not a safety-rated one: keep "
         "the robot's own e-stop within reach."));
  if (QWidget* button = safety->widgetForAction(estop_)) {
    button->setStyleSheet(
        QStringLiteral("QToolButton { background: #c62828; color: white; font-weight: bold; "
                       "padding: 4px 12px; }"));
  }
  auto* note = new QLabel(tr("  software stop, not safety-rated"), this);
  note->setStyleSheet(QStringLiteral("color: #777;"));
  safety->addWidget(note);
  connect(estop_, &QAction::triggered, pour_, &PourPanel::EmergencyStop);
  pour_->emergencyStopButton()->setShortcut(QKeySequence());  // Esc is the window's now
  // A calibration solved or loaded in its panel is the rig's for the next pour.
  connect(calibration_, &CalibrationPanel::calibrationChanged, this, [this](const QString& yaml) {
    if (!yaml.isEmpty()) pour_->SetCalibration(yaml);
  });

  LoadContainers();
  connect(pour_, &PourPanel::pourFinished, this, [this](const QString& reason) {
    statusBar()->showMessage(tr("Pour finished: %1").arg(reason));
  });
  resize(1280, 760);
  // Where the window was and which panel was showing, as the person left them.
  QSettings settings;
  if (settings.contains(QStringLiteral("window/geometry")))
    restoreGeometry(settings.value(QStringLiteral("window/geometry")).toByteArray());
  const QString last = settings.value(QStringLiteral("window/panel")).toString();
  if (!last.isEmpty()) ShowPanel(last);
}

void MainWindow::LoadContainers() {
  std::vector<geometry::Container> containers;
  QString error;
  try {
    for (auto& definition : geometry::ReadContainerCatalog(FindResourceDir() / "containers")) {
      try {
        containers.emplace_back(std::move(definition));
      } catch (const InputError& e) {
        error += QString::fromStdString(e.what()) + QLatin1Char('\n');
      }
    }
  } catch (const InputError& e) {
    error = QString::fromStdString(e.what());
  }
  const int count = static_cast<int>(containers.size());
  pour_->SetContainers(containers);
  containers_->SetContainers(std::move(containers), error.trimmed());
  statusBar()->showMessage(tr("%n container(s) loaded", nullptr, count));
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (labels_->hasUnsavedChanges()) {
    const auto answer = QMessageBox::question(
        this, tr("Unsaved label corrections"),
        tr("Some label corrections are not saved. Save them before closing?"),
        QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, QMessageBox::Save);
    if (answer == QMessageBox::Cancel || (answer == QMessageBox::Save && !labels_->Save())) {
      event->ignore();
      return;
    }
  }
  QSettings settings;
  settings.setValue(QStringLiteral("window/geometry"), saveGeometry());
  settings.setValue(QStringLiteral("window/panel"), tabs_->currentWidget()->objectName());
  event->accept();
}

bool MainWindow::OpenSequence(const QString& directory) {
  ShowPanel(QStringLiteral("sequence"));
  const bool ok = sequence_->Open(directory);
  if (ok) labels_->Open(directory);
  statusBar()->showMessage(ok ? tr("Opened %1").arg(directory)
                              : tr("Could not open %1").arg(directory));
  return ok;
}

bool MainWindow::ShowPanel(const QString& name) {
  for (int i = 0; i < tabs_->count(); ++i) {
    if (tabs_->widget(i)->objectName() == name) {
      tabs_->setCurrentIndex(i);
      return true;
    }
  }
  return false;
}

QStringList MainWindow::panelNames() const {
  QStringList names;
  for (int i = 0; i < tabs_->count(); ++i)
    names << tabs_->widget(i)->objectName();
  return names;
}

}  // namespace decant::ui
