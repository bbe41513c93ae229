#include "ui/widgets/label_canvas.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "ui/conversions.h"

namespace decant::ui {

LabelCanvas::LabelCanvas(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setMinimumSize(320, 240);
  setCursor(Qt::CrossCursor);
}

void LabelCanvas::SetImage(const cv::Mat& bgr) {
  image_ = bgr.clone();
  if (label_.empty() || label_.size() != image_.size())
    label_ = cv::Mat::zeros(image_.size(), CV_8UC1);
  Compose();
}

void LabelCanvas::SetLabel(const cv::Mat& mask) {
  label_ = mask.empty() ? cv::Mat::zeros(image_.size(), CV_8UC1) : cv::Mat(mask != 0);
  Compose();
}

void LabelCanvas::SetBrushRadius(int px) {
  radius_ = std::clamp(px, 1, 100);
}

void LabelCanvas::SetOpacity(double opacity) {
  opacity_ = std::clamp(opacity, 0.0, 1.0);
  Compose();
}

void LabelCanvas::Compose() {
  if (image_.empty()) return;
  cv::Mat out = image_.clone();
  if (!label_.empty() && label_.size() == image_.size()) {
    cv::Mat tint(image_.size(), CV_8UC3, cv::Scalar(255, 220, 0));
    cv::Mat blended;
    cv::addWeighted(image_, 1.0 - opacity_, tint, opacity_, 0.0, blended);
    blended.copyTo(out, label_);
  }
  composed_ = ToQImage(out);
  update();
}

QRectF LabelCanvas::ImageRect() const {
  if (image_.empty()) return {};
  const double s = std::min(width() / double(image_.cols), height() / double(image_.rows));
  const double w = image_.cols * s, h = image_.rows * s;
  return {(width() - w) / 2.0, (height() - h) / 2.0, w, h};
}

QPoint LabelCanvas::ImageToWidget(const QPointF& p) const {
  const QRectF r = ImageRect();
  if (r.isEmpty()) return {};
  const double s = r.width() / image_.cols;
  return QPointF(r.left() + (p.x() + 0.5) * s, r.top() + (p.y() + 0.5) * s).toPoint();
}

QPointF LabelCanvas::WidgetToImage(const QPoint& p) const {
  const QRectF r = ImageRect();
  if (r.isEmpty()) return {};
  const double s = r.width() / image_.cols;
  return {(p.x() - r.left()) / s - 0.5, (p.y() - r.top()) / s - 0.5};
}

void LabelCanvas::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(30, 30, 30));
  if (!composed_.isNull()) p.drawImage(ImageRect(), composed_);
}

void LabelCanvas::Dab(const QPointF& at) {
  // A line from the last dab keeps fast strokes continuous; LINE_8, never anti-aliased.
  const cv::Point a(static_cast<int>(std::lround(last_.x())),
                    static_cast<int>(std::lround(last_.y())));
  const cv::Point b(static_cast<int>(std::lround(at.x())), static_cast<int>(std::lround(at.y())));
  const int value = tool_ == Tool::kBrush ? 255 : 0;
  cv::line(label_, a, b, cv::Scalar(value), 2 * radius_ + 1, cv::LINE_8);
  cv::circle(label_, b, radius_, cv::Scalar(value), cv::FILLED, cv::LINE_8);
  last_ = at;
  Compose();
}

void LabelCanvas::mousePressEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton || image_.empty()) return;
  painting_ = true;
  before_ = label_.clone();
  last_ = WidgetToImage(e->pos());
  Dab(last_);
}

void LabelCanvas::mouseMoveEvent(QMouseEvent* e) {
  const QPointF at = WidgetToImage(e->pos());
  Q_EMIT hovered(static_cast<int>(std::lround(at.x())), static_cast<int>(std::lround(at.y())));
  if (painting_) Dab(at);
}

void LabelCanvas::mouseReleaseEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton || !painting_) return;
  painting_ = false;
  if (cv::countNonZero(before_ != label_) > 0) Q_EMIT strokeFinished(before_, label_.clone());
}

void LabelCanvas::wheelEvent(QWheelEvent* e) {
  SetBrushRadius(radius_ + (e->angleDelta().y() > 0 ? 1 : -1));
}

}  // namespace decant::ui
