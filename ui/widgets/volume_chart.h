// The volume in the target over a recorded sequence: the simulator's truth, the ground-truth
// column, every estimator's output, the scale readings, a person's scale anchors, and a cursor
// at the current time. Clicking the plot asks to go to that time (as PlotJuggler's tracker does).
#pragma once

#include <QChartView>
#include <utility>
#include <vector>

#include "ui/models/volume_series.h"

class QLineSeries;
class QScatterSeries;
class QValueAxis;

namespace decant::ui {

class VolumeChart : public QChartView {
  Q_OBJECT

 public:
  explicit VolumeChart(QWidget* parent = nullptr);

  // `anchors`: (time s, ml) the person added or changed.
  void SetSeries(const VolumeSeries& series,
                 const std::vector<std::pair<double, double>>& anchors = {});
  void SetCursor(double time_s);
  int cursorPoints() const;
  int anchorPoints() const;
  int seriesCount() const;

 Q_SIGNALS:
  void timeClicked(double time_s);

 protected:
  void mousePressEvent(QMouseEvent* event) override;

 private:
  QLineSeries* cursor_ = nullptr;
  QScatterSeries* anchors_ = nullptr;
  QValueAxis* x_axis_ = nullptr;
  QValueAxis* y_axis_ = nullptr;
};

}  // namespace decant::ui
