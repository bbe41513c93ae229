// A Qt Charts view of a container's fill curve: volume (ml) against fill height (mm).
#pragma once

#include <QChartView>
#include <vector>

#include "ui/models/fill_curve.h"

class QLineSeries;
class QValueAxis;

namespace decant::ui {

class FillCurveChart : public QChartView {
  Q_OBJECT

 public:
  explicit FillCurveChart(QWidget* parent = nullptr);

  void SetCurve(const QString& title, const std::vector<FillCurvePoint>& points,
                const QColor& colour);
  int pointCount() const;

 private:
  QLineSeries* series_;
  QValueAxis* x_axis_;
  QValueAxis* y_axis_;
};

}  // namespace decant::ui
