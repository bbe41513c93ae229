// A recorded sequence, frame by frame: RGB with the liquid labels (or the true mask) over it at
// an adjustable opacity, the thermal image in a colour map with its range in Celsius, and the
// volume over time (truth, ground truth, estimates, scale readings) with the time cursor. One
// slider drives every view; play, pause and single steps as in a video player.
#pragma once

#include <QWidget>
#include <memory>
#include <optional>

#include "ui/models/volume_series.h"

class QLabel;
class QSlider;
class QTimer;
class QPushButton;
class QChartView;
class QLineSeries;
class QValueAxis;

namespace decant::dataset {
class SequenceReader;
}

namespace decant::ui {

class VolumeChart;

class SequencePanel : public QWidget {
  Q_OBJECT

 public:
  explicit SequencePanel(QWidget* parent = nullptr);
  ~SequencePanel() override;

  // Opens a sequence; false (and the reason shown in the panel) if it cannot be read.
  bool Open(const QString& directory);
  int frameCount() const;
  int currentFrame() const;
  QSlider* slider() const { return slider_; }
  QSlider* opacity() const { return opacity_; }
  QLabel* rgbView() const { return rgb_; }
  QLabel* status() const { return status_; }
  int cursorPoints() const;

 public Q_SLOTS:
  void ShowFrame(int index);
  void StepForward();
  void StepBack();
  void TogglePlay();

 private:
  std::unique_ptr<dataset::SequenceReader> reader_;
  VolumeSeries series_;
  QLabel* rgb_;
  QLabel* thermal_;
  QLabel* status_;
  QSlider* slider_;
  QSlider* opacity_;
  QPushButton* play_;
  QTimer* timer_;
  VolumeChart* chart_;
};

}  // namespace decant::ui
