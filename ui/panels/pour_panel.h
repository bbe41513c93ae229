// The live pour view: choose a container, what is in the source and the target, and pour in
// closed loop in the simulator. Shows what the engine sees and thinks, as it happens: RGB with the
// liquid detections over it and the located container's outline, the detection heatmap, the
// posterior over volume bins (a histogram), and estimate against target over time. The target
// slider may be moved during a pour; Stop turns the cup upright; Emergency stop halts the arm.
#pragma once

#include <QWidget>
#include <memory>
#include <optional>
#include <vector>

#include "decant/geometry/container.h"
#include "ui/backends.h"

namespace decant::engine {
struct Snapshot;
}

class QChartView;
class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineSeries;
class QPushButton;
class QSlider;
class QSpinBox;
class QValueAxis;
class QLineEdit;

namespace decant::ui {

class ColourBar;
class ImageView;
class PourWorker;
struct PourSettings;

class PourPanel : public QWidget {
  Q_OBJECT

 public:
  // `backends` build the rig each pour runs on (app/ injects them).
  explicit PourPanel(Backends backends, QWidget* parent = nullptr);
  ~PourPanel() override;

  void SetContainers(std::vector<geometry::Container> containers);
  // Starts a pour with the panel's settings; false with the reason in the status line.
  bool StartPour();
  bool SelectContainer(const QString& id);
  void SetTargetMl(double ml);
  void SetInitialMl(double ml);
  bool pouring() const;
  QLabel* status() const { return status_; }
  QSlider* targetSlider() const { return target_; }
  int histogramBins() const;
  double histogramMass() const;  // sum of the shown posterior, 1 while pouring
  int framesShown() const { return frames_shown_; }
  QString lastStopReason() const { return last_reason_; }
  QPushButton* emergencyStopButton() const { return estop_; }
  QLabel* targetLabel() const { return target_label_; }
  QSlider* thermalBlend() const { return blend_; }
  QLabel* thermalRange() const { return thermal_range_; }
  QPushButton* pourButton() const { return start_; }
  QComboBox* presets() const { return presets_; }
  QComboBox* backendChooser() const { return backend_; }
  // The thermal threshold first, then every shipped colour network (resources/models).
  QComboBox* detectorChooser() const { return detector_; }
  QComboBox* estimatorChooser() const { return estimator_; }
  // sim: whether the simulated rig has a thermal camera (unchecked: a colour-only rig).
  QCheckBox* thermalCamera() const { return thermal_camera_; }
  // The controller reads the volume between the filter's bin steps.
  QCheckBox* betweenSteps() const { return between_steps_; }
  // What the pour still needs ("robot: ...; container: ..."), or empty when it may start.
  QString missing() const;
  bool ready() const;
  QLabel* readinessLabel() const { return readiness_; }
  QLabel* readout() const { return readout_; }
  ImageView* rgbView() const { return rgb_; }
  ImageView* heatmapView() const { return heatmap_; }
  ColourBar* heatmapBar() const { return heatmap_bar_; }
  ColourBar* thermalBar() const { return thermal_bar_; }
  int truthPoints() const;
  // A thermal-to-RGB YAML for the rig (empty: the simulated cameras' geometry).
  void SetCalibration(const QString& yaml);
  QString calibration() const { return calibration_; }
  // Prepares the rig for the panel's settings and waits until it is (tests, --pour).
  bool WaitUntilPrepared();
  // The simulated wrist's velocity as its backend reports it; nullopt before any pour.
  std::optional<double> wristVelocity() const;

 public Q_SLOTS:
  void Stop();
  void EmergencyStop();

 Q_SIGNALS:
  void pourFinished(const QString& reason);

 private:
  // Why the chosen estimator cannot run with the chosen detector; empty when it can.
  QString EstimatorNeeds() const;
  void Refresh();
  void Readout(int x, int y);
  void Prepare();
  void UpdateReadiness();
  PourSettings Request() const;
  void UpdateTargetRange();
  void UpdateTargetLabel();

  std::vector<geometry::Container> containers_;
  PourWorker* worker_;
  QComboBox* container_;
  QDoubleSpinBox* initial_;
  QSlider* target_;
  QLabel* target_label_;
  QSpinBox* seed_;
  QComboBox* controller_;
  QCheckBox* between_steps_;
  QComboBox* detector_;
  QComboBox* estimator_;
  QCheckBox* thermal_camera_;
  QPushButton* start_;
  QPushButton* stop_;
  QPushButton* estop_;
  ImageView* rgb_;
  ImageView* heatmap_;
  ColourBar* heatmap_bar_;
  ColourBar* thermal_bar_;
  QComboBox* presets_;
  QComboBox* backend_;
  QLineEdit* rig_file_;
  QLabel* readiness_;
  QLabel* readout_;
  QLabel* calibration_label_;
  QString calibration_;
  QLineSeries* truth_line_;
  std::shared_ptr<const engine::Snapshot> shown_;  // what the views show, for read-outs
  qint64 fps_since_ms_ = 0;
  int fps_frames_ = 0;
  double fps_ = 0.0;
  QLabel* status_;
  QSlider* blend_;
  QLabel* thermal_range_;
  QLineSeries* posterior_;  // the histogram's outline
  QLineSeries* target_mark_;
  QLineSeries* median_mark_;
  QLineSeries* spread_mark_;
  QValueAxis* posterior_axis_;
  QValueAxis* bins_axis_;
  int bins_shown_ = 0;
  double mass_shown_ = 0.0;
  QLineSeries* estimate_line_;
  QLineSeries* target_line_;
  QLineSeries* tilt_line_;
  QValueAxis* tilt_axis_;
  QValueAxis* time_axis_;
  QValueAxis* volume_axis_;
  int frames_shown_ = 0;
  int last_frame_ = -1;
  QString last_reason_;
};

}  // namespace decant::ui
