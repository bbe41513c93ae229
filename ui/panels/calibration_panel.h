// Checkerboard calibration, as the ROS calibrator and MATLAB's calibrator are used: open a folder
// of views (or capture them from the simulator), see each view's corners on RGB and on thermal,
// or why none were found; solve; read the RMS and each view's residual as bars; exclude views
// (the checkbox, or a click on a bar) and solve again; check the fit as an overlay with a blend
// slider; save and load the YAML.
//
// A folder with rgb/ and thermal/ is a set of pairs for the thermal-to-RGB registration; any other
// folder of images is one camera's views, solved for its intrinsics and saved as ROS camera_info.
// Boards are found once, when the folder is opened; solving again after an exclusion reuses them.
// Finding the boards, capturing and solving run in the background (JobRunner) with a progress bar
// and Cancel; the controls that would change what they read wait until they end, and a cancelled
// job leaves the panel as it was.
#pragma once

#include <QImage>
#include <QWidget>
#include <functional>
#include <memory>
#include <vector>

#include "ui/backends.h"
#include "ui/workers/job_runner.h"

class QBarSet;
class QCheckBox;
class QChartView;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSlider;
class QTableWidget;

namespace decant::ui {

class ImageView;

class CalibrationPanel : public QWidget {
  Q_OBJECT

 public:
  enum class Mode { kNone, kThermalToRgb, kIntrinsics };
  enum Column { kUse, kName, kRgb, kThermal, kResidual, kReason, kColumns };

  // `backends` render the simulated views ("Capture from simulator"; app/ injects them).
  explicit CalibrationPanel(Backends backends, QWidget* parent = nullptr);
  ~CalibrationPanel() override;

  // Finds the boards in every view of `directory`; false with the reason in the status line.
  bool OpenFolder(const QString& directory);
  // Renders `views` heated-board pairs with the simulator into `directory` and opens them (false,
  // with the reason, when the backends have no simulator).
  bool CaptureSimulated(const QString& directory, int views, int seed);
  // Fits with the views not excluded; false (reason in the status line) if too few are usable.
  bool Solve();
  // The three above start their job and wait for it (the event loop turning: for scripts and
  // tests); these, the buttons' way, start it and return at once: false (reason in the status
  // line) if it cannot start.
  bool StartOpenFolder(const QString& directory);
  bool StartCaptureSimulated(const QString& directory, int views, int seed);
  bool StartSolve();
  // Marks the view and, after a first solve, starts solving again without it (jobs()->Wait()
  // waits for that). Refused while a job runs.
  void SetExcluded(int view, bool excluded);
  bool isExcluded(int view) const;
  bool SaveYaml(const QString& file);
  // A thermal-to-RGB YAML: its mapping becomes the current one (shown over the open pairs).
  bool LoadYaml(const QString& file);

  Mode mode() const { return mode_; }
  int viewCount() const;
  bool solved() const;
  double rmsPx() const;  // of the last solve; -1 before one
  // The last solve's residual per view, px; -1 for a view not fitted.
  double residualPx(int view) const;
  bool usedInFit(int view) const;
  int selectedView() const { return selected_; }
  void SelectView(int view);

  QLineEdit* boardEdit() const { return board_; }
  QDoubleSpinBox* squareEdit() const { return square_; }
  QComboBox* modelChooser() const { return model_; }
  QCheckBox* fixAspect() const { return fix_aspect_; }
  QTableWidget* viewTable() const { return table_; }
  QSlider* overlayBlend() const { return blend_; }
  QLabel* status() const { return status_; }
  QLabel* viewCaption() const { return caption_; }
  QProgressBar* coverageBar(int measure) const { return coverage_[measure]; }
  QBarSet* usedBars() const { return used_bars_; }
  QBarSet* unusedBars() const { return unused_bars_; }
  QImage overlayImage() const { return overlay_image_; }
  QImage rgbImage() const { return rgb_image_; }
  QImage thermalImage() const { return thermal_image_; }
  // The background jobs, one at a time.
  JobRunner* jobs() const { return jobs_; }
  QProgressBar* jobProgress() const { return job_bar_; }
  QPushButton* cancelButton() const { return job_cancel_; }

 Q_SIGNALS:
  // A thermal-to-RGB calibration was solved or loaded (the YAML path once saved or loaded).
  void calibrationChanged(const QString& yaml);

 private:
  struct State;
  void Reset();
  void FillTable();
  void UpdateRows();
  void UpdateChart();
  void UpdateCoverage();
  void ShowView(int view);
  void UpdateOverlay();
  bool Fail(const QString& why);
  // Finds the boards in `directory`, then runs `then` (on the GUI thread, after the result).
  bool StartFinding(const QString& directory, std::function<void()> then);
  void Opened(const QString& directory);
  void Solved();
  void SolveFailed(const QString& why);
  // True, with what is running in the status line, while a job runs.
  bool RefuseWhileBusy();
  // Enables what the mode and the fit allow, and nothing that would conflict with a job.
  void UpdateControls();

  Backends backends_;
  std::unique_ptr<State> state_;
  Mode mode_ = Mode::kNone;
  int selected_ = -1;
  bool filling_ = false;
  QLineEdit* board_;
  QDoubleSpinBox* square_;
  QComboBox* model_;
  QCheckBox* fix_aspect_;
  QPushButton* solve_;
  QPushButton* save_;
  QTableWidget* table_;
  ImageView* rgb_view_;
  ImageView* thermal_view_;
  ImageView* overlay_view_;
  QSlider* blend_;
  QChartView* chart_view_;
  QBarSet* used_bars_ = nullptr;
  QBarSet* unused_bars_ = nullptr;
  QProgressBar* coverage_[4];
  QLabel* status_;
  QLabel* caption_;  // what was found in the selected view, or why not
  // Disabled while a job runs.
  std::vector<QWidget*> job_conflicts_;
  JobRunner* jobs_;
  QWidget* job_row_;
  QLabel* job_text_;
  QProgressBar* job_bar_;
  QPushButton* job_cancel_;
  QImage rgb_image_, thermal_image_, overlay_image_;
};

}  // namespace decant::ui
