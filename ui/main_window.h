// The main window only assembles panels; panels do the work.
#pragma once

#include <QMainWindow>

#include "ui/backends.h"

class QAction;
class QMenu;
class QTabWidget;

namespace decant::ui {

class CalibrationPanel;
class ContainersPanel;
class DatasetPanel;
class ScenePanel;
class LabelsPanel;
class PourPanel;
class SequencePanel;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  // `backends` (built in app/) go to the panels that reach a robot or the simulator.
  explicit MainWindow(const Backends& backends, QWidget* parent = nullptr);

  // Shows the panel with this name ("containers"); false if there is none.
  bool ShowPanel(const QString& name);
  QStringList panelNames() const;
  ContainersPanel* containersPanel() const { return containers_; }
  SequencePanel* sequencePanel() const { return sequence_; }
  PourPanel* pourPanel() const { return pour_; }
  LabelsPanel* labelsPanel() const { return labels_; }
  CalibrationPanel* calibrationPanel() const { return calibration_; }
  DatasetPanel* datasetPanel() const { return dataset_; }
  QAction* emergencyStop() const { return estop_; }
  ScenePanel* scenePanel() const { return scene_; }
  // Opens a recorded sequence in the sequence panel and shows it.
  bool OpenSequence(const QString& directory);
  // Folders opened lately (sequences and datasets), newest first; kept in QSettings.
  QStringList recentFiles() const;
  QMenu* recentMenu() const { return recent_menu_; }
  // The keyboard shortcuts, as the help dialog lists them (rich text).
  static QString ShortcutsText();

 public Q_SLOTS:
  void ShowShortcuts();
  // An error no panel caught (Application::errorEscaped): shown in the status bar, in red.
  void ReportError(const QString& message);

 private:
  void LoadContainers();
  void AddRecent(const QString& directory);
  void UpdateRecentMenu();

  QTabWidget* tabs_;
  PourPanel* pour_;
  ContainersPanel* containers_;
  SequencePanel* sequence_;
  LabelsPanel* labels_;
  CalibrationPanel* calibration_;
  QAction* estop_;
  QMenu* recent_menu_ = nullptr;
  DatasetPanel* dataset_;
  ScenePanel* scene_;
  QString scene_pending_;  // a sequence the 3D view opens when it is first shown

 protected:
  // Unsaved label corrections prompt before the window closes.
  void closeEvent(QCloseEvent* event) override;
};

}  // namespace decant::ui
