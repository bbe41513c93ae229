#include "ui/widgets/volume_chart.h"

#include <QChart>
#include <QLineSeries>
#include <QMouseEvent>
#include <QScatterSeries>
#include <QValueAxis>
#include <cmath>

namespace decant::ui {

namespace {

QLineSeries* Line(const QString& name, const std::vector<double>& t, const std::vector<double>& v,
                  const QColor& colour) {
  auto* s = new QLineSeries;
  s->setName(name);
  QList<QPointF> points;
  for (std::size_t i = 0; i < std::min(t.size(), v.size()); ++i) {
    if (std::isfinite(v[i])) points.append(QPointF(t[i], v[i]));
  }
  s->replace(points);
  QPen pen(colour);
  pen.setWidthF(2.0);
  s->setPen(pen);
  return s;
}

}  // namespace

VolumeChart::VolumeChart(QWidget* parent) : QChartView(parent) {
  setMinimumHeight(180);
  setRenderHint(QPainter::Antialiasing);
  SetSeries({});
}

void VolumeChart::SetSeries(const VolumeSeries& series,
                            const std::vector<std::pair<double, double>>& anchors) {
  auto* chart = new QChart;
  chart->legend()->setAlignment(Qt::AlignRight);
  chart->addAxis(x_axis_ = new QValueAxis, Qt::AlignBottom);
  chart->addAxis(y_axis_ = new QValueAxis, Qt::AlignLeft);
  x_axis_->setTitleText(tr("time (s)"));
  y_axis_->setTitleText(tr("ml in the target"));
  x_axis_->setRange(0.0, series.time_s.empty() ? 1.0 : std::max(0.1, series.time_s.back()));
  double top = series.max_ml();
  for (const auto& [t, v] : anchors)
    top = std::max(top, v);
  y_axis_->setRange(0.0, top * 1.1);
  auto add = [&](QAbstractSeries* s) {
    chart->addSeries(s);
    s->attachAxis(x_axis_);
    s->attachAxis(y_axis_);
  };
  if (!series.truth_ml.empty())
    add(Line(tr("truth (simulated)"), series.time_s, series.truth_ml, QColor(0, 150, 0)));
  if (!series.groundtruth_ml.empty())
    add(Line(tr("ground truth"), series.time_s, series.groundtruth_ml, Qt::black));
  const QColor palette[] = {QColor(0, 90, 200), QColor(200, 90, 0), QColor(150, 0, 150)};
  int k = 0;
  for (const auto& [name, v] : series.estimates_ml)
    add(Line(QString::fromStdString(name), series.time_s, v, palette[k++ % 3]));
  if (!series.scale_ml.empty()) {
    auto* scale = new QScatterSeries;
    scale->setName(tr("scale readings"));
    scale->setMarkerSize(5.0);
    scale->setBorderColor(Qt::transparent);  // dense readings must not hide the lines
    for (const auto& [t, v] : series.scale_ml)
      scale->append(t, v);
    add(scale);
  }
  anchors_ = new QScatterSeries;
  anchors_->setName(tr("scale anchors (yours)"));
  anchors_->setMarkerShape(QScatterSeries::MarkerShapeRectangle);
  anchors_->setMarkerSize(9.0);
  anchors_->setColor(QColor(230, 120, 0));
  anchors_->setBorderColor(QColor(120, 50, 0));
  for (const auto& [t, v] : anchors)
    anchors_->append(t, v);
  add(anchors_);
  cursor_ = new QLineSeries;
  cursor_->setName(tr("now"));
  cursor_->setPen(QPen(QColor(220, 0, 0), 1.5, Qt::DashLine));
  add(cursor_);
  QChart* old = this->chart();
  setChart(chart);
  delete old;
}

void VolumeChart::SetCursor(double t) {
  cursor_->replace({QPointF(t, 0.0), QPointF(t, y_axis_->max())});
}

int VolumeChart::cursorPoints() const {
  return static_cast<int>(cursor_->count());
}
int VolumeChart::anchorPoints() const {
  return static_cast<int>(anchors_->count());
}
int VolumeChart::seriesCount() const {
  return static_cast<int>(chart()->series().size());
}

void VolumeChart::mousePressEvent(QMouseEvent* event) {
  const QPointF value = chart()->mapToValue(event->position(), cursor_);
  if (chart()->plotArea().contains(event->position()) && event->button() == Qt::LeftButton) {
    Q_EMIT timeClicked(value.x());
    return;
  }
  QChartView::mousePressEvent(event);
}

}  // namespace decant::ui
