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
#include "ui/panels/scene_panel.h"
#include "ui/panels/sequence_panel.h"

#include <QCloseEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QMessageBox>
#include <QSettings>

namespace decant::ui {

MainWindow::MainWindow(const Backends& backends, QWidget* parent)
    : QMainWindow(parent),
      tabs_(new QTabWidget(this)),
      pour_(new PourPanel(backends, this)),
      containers_(new ContainersPanel(this)),
      sequence_(new SequencePanel(this)),
      labels_(new LabelsPanel(this)),
      calibration_(new CalibrationPanel(backends, this)),
      dataset_(new DatasetPanel(this)),
      scene_(new ScenePanel(this)) {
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
  tabs_->addTab(scene_, tr("3D"));
  scene_->setObjectName(QStringLiteral("scene"));
  // The 3D view locates the container (about a second): only when it is looked at.
  connect(tabs_, &QTabWidget::currentChanged, this, [this] {
    if (tabs_->currentWidget() == scene_ && !scene_pending_.isEmpty()) {
      scene_->Open(scene_pending_);
      scene_pending_.clear();
    }
  });
  connect(dataset_, &DatasetPanel::datasetOpened, this, &MainWindow::AddRecent);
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
  QAction* open_dataset = file->addAction(tr("Open &dataset..."));
  open_dataset->setShortcut(QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_O));
  connect(open_dataset, &QAction::triggered, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Open a dataset folder"));
    if (!dir.isEmpty() && dataset_->OpenDataset(dir)) ShowPanel(QStringLiteral("dataset"));
  });
  recent_menu_ = file->addMenu(tr("Open &recent"));
  UpdateRecentMenu();
  file->addSeparator();
  QAction* quit = file->addAction(tr("&Quit"));
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  QAction* keys = help->addAction(tr("&Keyboard shortcuts"));
  keys->setShortcut(QKeySequence::HelpContents);
  connect(keys, &QAction::triggered, this, &MainWindow::ShowShortcuts);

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

QStringList MainWindow::recentFiles() const {
  return QSettings().value(QStringLiteral("recent/folders")).toStringList();
}

void MainWindow::AddRecent(const QString& directory) {
  QStringList recent = recentFiles();
  recent.removeAll(directory);
  recent.prepend(directory);
  while (recent.size() > 10)
    recent.removeLast();
  QSettings().setValue(QStringLiteral("recent/folders"), recent);
  UpdateRecentMenu();
}

void MainWindow::UpdateRecentMenu() {
  if (!recent_menu_) return;
  recent_menu_->clear();
  const QStringList recent = recentFiles();
  for (const QString& dir : recent) {
    QAction* a = recent_menu_->addAction(dir);
    connect(a, &QAction::triggered, this, [this, dir] {
      // A dataset folder holds sequences; a sequence has a meta.json.
      if (QFileInfo::exists(dir + QStringLiteral("/meta.json"))) {
        OpenSequence(dir);
      } else if (dataset_->OpenDataset(dir)) {
        ShowPanel(QStringLiteral("dataset"));
      }
    });
  }
  recent_menu_->setEnabled(!recent.isEmpty());
}

QString MainWindow::ShortcutsText() {
  const std::pair<const char*, const char*> keys[] = {
      {"Esc", "Emergency stop (software, not safety-rated), from any panel"},
      {"Ctrl+O", "Open a recorded sequence"},
      {"Ctrl+Shift+O", "Open a dataset folder"},
      {"F1", "This list"},
      {"Ctrl+Q", "Quit"},
      {"Labels: B / E / P / F", "Brush, eraser, polygon, flood fill"},
      {"Labels: [ and ], wheel", "Brush size"},
      {"Labels: Ctrl+wheel, middle or right drag", "Zoom, pan (every view together)"},
      {"Labels: double middle-click", "Fit the image again"},
      {"Labels: Enter, Backspace, right-click", "Close the polygon, take a corner back, drop it"},
      {"Labels: Shift-click (flood fill)", "Remove the region"},
      {"Labels: Ctrl+Z, Ctrl+Shift+Z", "Undo, redo"},
      {"Labels: Ctrl+S", "Save the corrections (a layer beside the originals)"},
      {"Labels: N, Shift+N", "Next, previous frame to review"},
      {"Labels and Sequence: Space, Left, Right", "Play or pause, previous frame, next frame"},
      {"Calibration: double-click a bar", "Exclude the view (or take it back) and solve again"},
  };
  QString html = QStringLiteral("<table cellspacing='6'>");
  for (const auto& [key, what] : keys) {
    html += QStringLiteral("<tr><td><b>%1</b></td><td>%2</td></tr>")
                .arg(QString::fromUtf8(key).toHtmlEscaped(), tr(what).toHtmlEscaped());
  }
  return html + QStringLiteral("</table>");
}

void MainWindow::ShowShortcuts() {
  auto* box = new QMessageBox(QMessageBox::NoIcon, tr("Keyboard shortcuts"), ShortcutsText(),
                              QMessageBox::Close, this);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->setTextFormat(Qt::RichText);
  box->open();
}

bool MainWindow::OpenSequence(const QString& directory) {
  ShowPanel(QStringLiteral("sequence"));
  const bool ok = sequence_->Open(directory);
  if (ok) {
    labels_->Open(directory);
    AddRecent(directory);
    scene_pending_ = directory;
  }
  statusBar()->showMessage(ok ? tr("Opened %1").arg(directory) : sequence_->status()->text());
  return ok;
}

void MainWindow::ReportError(const QString& message) {
  statusBar()->setStyleSheet(QStringLiteral("color: #b71c1c;"));
  statusBar()->showMessage(tr("Error: %1").arg(message));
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
