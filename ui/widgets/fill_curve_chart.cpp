#include "ui/widgets/fill_curve_chart.h"

#include <QChart>
#include <QLineSeries>
#include <QPen>
#include <QValueAxis>

namespace decant::ui {

FillCurveChart::FillCurveChart(QWidget* parent)
    : QChartView(parent),
      series_(new QLineSeries),
      x_axis_(new QValueAxis),
      y_axis_(new QValueAxis) {
  auto* chart = new QChart;
  chart->legend()->hide();
  chart->addSeries(series_);
  x_axis_->setTitleText(tr("fill height (mm)"));
  y_axis_->setTitleText(tr("volume (ml)"));
  chart->addAxis(x_axis_, Qt::AlignBottom);
  chart->addAxis(y_axis_, Qt::AlignLeft);
  series_->attachAxis(x_axis_);
  series_->attachAxis(y_axis_);
  setChart(chart);
  setRenderHint(QPainter::Antialiasing);
  setMinimumSize(320, 240);
}

void FillCurveChart::SetCurve(const QString& title, const std::vector<FillCurvePoint>& points,
                              const QColor& colour) {
  QList<QPointF> data;
  data.reserve(static_cast<qsizetype>(points.size()));
  double max_h = 1.0, max_v = 1.0;
  for (const auto& p : points) {
    data.append(QPointF(p.height_mm, p.volume_ml));
    max_h = std::max(max_h, p.height_mm);
    max_v = std::max(max_v, p.volume_ml);
  }
  series_->replace(data);
  QPen pen(colour.darker(130));
  pen.setWidthF(2.5);
  series_->setPen(pen);
  x_axis_->setRange(0.0, max_h * 1.05);
  y_axis_->setRange(0.0, max_v * 1.05);
  x_axis_->applyNiceNumbers();
  y_axis_->applyNiceNumbers();
  chart()->setTitle(title);
}

int FillCurveChart::pointCount() const {
  return static_cast<int>(series_->count());
}

}  // namespace decant::ui
