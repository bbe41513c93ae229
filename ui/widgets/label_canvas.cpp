#include "ui/widgets/label_canvas.h"

#include <QKeyEvent>
#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "ui/conversions.h"

namespace decant::ui {

namespace {

cv::Point Pixel(const QPointF& p) {
  return {static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))};
}

}  // namespace

LabelCanvas::LabelCanvas(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setMinimumSize(320, 240);
  setCursor(Qt::CrossCursor);
  setFocusPolicy(Qt::StrongFocus);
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

void LabelCanvas::SetTool(Tool tool) {
  tool_ = tool;
  polygon_.clear();
  update();
}

void LabelCanvas::SetBrushRadius(int px) {
  radius_ = std::clamp(px, 1, 100);
}

void LabelCanvas::SetFloodTolerance(int tolerance) {
  tolerance_ = std::clamp(tolerance, 0, 255);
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

void LabelCanvas::SetViewport(double zoom, const QPointF& centre) {
  zoom = std::clamp(zoom, 1.0, 32.0);
  const QPointF c(std::clamp(centre.x(), 0.0, 1.0), std::clamp(centre.y(), 0.0, 1.0));
  if (zoom == zoom_ && c == centre_) return;
  zoom_ = zoom;
  centre_ = zoom == 1.0 ? QPointF(0.5, 0.5) : c;
  update();
  Q_EMIT viewportChanged(zoom_, centre_);
}

double LabelCanvas::Scale() const {
  if (image_.empty()) return 1.0;
  return zoom_ * std::min(width() / double(image_.cols), height() / double(image_.rows));
}

// Image pixel centres are at integer coordinates: pixel (x, y) covers [x - 0.5, x + 0.5).
QPoint LabelCanvas::ImageToWidget(const QPointF& p) const {
  if (image_.empty()) return {};
  const double s = Scale();
  const QPointF c(centre_.x() * image_.cols, centre_.y() * image_.rows);
  return (QPointF(width() / 2.0, height() / 2.0) + (p + QPointF(0.5, 0.5) - c) * s).toPoint();
}

QPointF LabelCanvas::WidgetToImage(const QPoint& p) const {
  if (image_.empty()) return {};
  const double s = Scale();
  const QPointF c(centre_.x() * image_.cols, centre_.y() * image_.rows);
  return c + (QPointF(p) - QPointF(width() / 2.0, height() / 2.0)) / s - QPointF(0.5, 0.5);
}

void LabelCanvas::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(30, 30, 30));
  if (composed_.isNull()) return;
  const double s = Scale();
  const QPointF c(centre_.x() * image_.cols, centre_.y() * image_.rows);
  const QPointF top_left = QPointF(width() / 2.0, height() / 2.0) - c * s;
  p.setRenderHint(QPainter::SmoothPixmapTransform, zoom_ < 2.0);
  p.drawImage(QRectF(top_left, QSizeF(image_.cols * s, image_.rows * s)), composed_);
  // The brush outline, and the polygon under construction.
  p.setRenderHint(QPainter::Antialiasing);
  if (tool_ == Tool::kBrush || tool_ == Tool::kEraser) {
    p.setPen(QPen(tool_ == Tool::kBrush ? QColor(255, 220, 0) : QColor(255, 255, 255), 1));
    const QPointF centre = ImageToWidget(hover_);
    p.drawEllipse(centre, radius_ * s, radius_ * s);
  }
  if (!polygon_.empty()) {
    p.setPen(QPen(QColor(0, 255, 120), 1.5));
    QPolygonF shape;
    for (const auto& q : polygon_)
      shape << ImageToWidget(q);
    shape << ImageToWidget(hover_);
    p.drawPolyline(shape);
    for (const auto& q : polygon_)
      p.drawEllipse(QPointF(ImageToWidget(q)), 3.0, 3.0);
  }
}

void LabelCanvas::Dab(const QPointF& at) {
  // A line from the last dab keeps fast strokes continuous; LINE_8, never anti-aliased.
  const int value = tool_ == Tool::kBrush ? 255 : 0;
  cv::line(label_, Pixel(last_), Pixel(at), cv::Scalar(value), 2 * radius_ + 1, cv::LINE_8);
  cv::circle(label_, Pixel(at), radius_, cv::Scalar(value), cv::FILLED, cv::LINE_8);
  last_ = at;
  Compose();
}

void LabelCanvas::Finish(const cv::Mat& before) {
  if (cv::countNonZero(before != label_) > 0) Q_EMIT strokeFinished(before, label_.clone());
}

bool LabelCanvas::ClosePolygon() {
  if (polygon_.size() < 3 || label_.empty()) {
    polygon_.clear();
    update();
    return false;
  }
  const cv::Mat before = label_.clone();
  std::vector<cv::Point> corners;
  for (const auto& q : polygon_)
    corners.push_back(Pixel(q));
  cv::fillPoly(label_, std::vector<std::vector<cv::Point>>{corners}, cv::Scalar(255), cv::LINE_8);
  polygon_.clear();
  Compose();
  Finish(before);
  return true;
}

bool LabelCanvas::FloodFill(const QPoint& seed, bool remove) {
  if (image_.empty() || seed.x() < 0 || seed.y() < 0 || seed.x() >= image_.cols ||
      seed.y() >= image_.rows)
    return false;
  // The region of similar colour around the seed, as a mask (the image is not touched).
  cv::Mat region = cv::Mat::zeros(image_.rows + 2, image_.cols + 2, CV_8UC1);
  const cv::Scalar tol(tolerance_, tolerance_, tolerance_);
  cv::Mat image = image_.clone();
  cv::floodFill(image, region, cv::Point(seed.x(), seed.y()), cv::Scalar(), nullptr, tol, tol,
                4 | cv::FLOODFILL_MASK_ONLY | cv::FLOODFILL_FIXED_RANGE | (255 << 8));
  const cv::Mat inside = region(cv::Rect(1, 1, image_.cols, image_.rows));
  const cv::Mat before = label_.clone();
  label_.setTo(cv::Scalar(remove ? 0 : 255), inside);
  Compose();
  Finish(before);
  return true;
}

void LabelCanvas::mousePressEvent(QMouseEvent* e) {
  if (image_.empty()) return;
  if (e->button() == Qt::MiddleButton || (e->button() == Qt::RightButton && polygon_.empty())) {
    panning_ = true;
    pan_from_ = e->pos();
    setCursor(Qt::ClosedHandCursor);
    return;
  }
  if (e->button() == Qt::RightButton) {  // drops the polygon being drawn
    polygon_.clear();
    update();
    return;
  }
  if (e->button() != Qt::LeftButton) return;
  const QPointF at = WidgetToImage(e->pos());
  switch (tool_) {
    case Tool::kBrush:
    case Tool::kEraser:
      painting_ = true;
      before_ = label_.clone();
      last_ = at;
      Dab(last_);
      break;
    case Tool::kPolygon: {
      // Clicking near the first corner closes the shape.
      if (polygon_.size() >= 3 &&
          (QPointF(ImageToWidget(polygon_.front())) - QPointF(e->pos())).manhattanLength() < 8) {
        ClosePolygon();
      } else {
        polygon_.push_back(at);
        update();
      }
      break;
    }
    case Tool::kFlood:
      FloodFill(QPoint(Pixel(at).x, Pixel(at).y), e->modifiers() & Qt::ShiftModifier);
      break;
  }
}

void LabelCanvas::mouseMoveEvent(QMouseEvent* e) {
  if (panning_) {
    const QPointF delta = QPointF(e->pos() - pan_from_) / Scale();
    pan_from_ = e->pos();
    SetViewport(zoom_, centre_ - QPointF(delta.x() / image_.cols, delta.y() / image_.rows));
    return;
  }
  const QPointF at = WidgetToImage(e->pos());
  hover_ = at;
  Q_EMIT hovered(Pixel(at).x, Pixel(at).y);
  if (painting_) {
    Dab(at);
  } else {
    update();
  }
}

void LabelCanvas::mouseReleaseEvent(QMouseEvent* e) {
  if (panning_ && (e->button() == Qt::MiddleButton || e->button() == Qt::RightButton)) {
    panning_ = false;
    setCursor(Qt::CrossCursor);
    return;
  }
  if (e->button() != Qt::LeftButton || !painting_) return;
  painting_ = false;
  Finish(before_);
}

void LabelCanvas::mouseDoubleClickEvent(QMouseEvent* e) {
  if (e->button() == Qt::MiddleButton) {
    SetViewport(1.0, {0.5, 0.5});
  } else if (e->button() == Qt::LeftButton && tool_ == Tool::kPolygon) {
    // The press before the double-click added this corner already.
    ClosePolygon();
  } else {
    mousePressEvent(e);
  }
}

void LabelCanvas::wheelEvent(QWheelEvent* e) {
  if (!(e->modifiers() & Qt::ControlModifier)) {
    SetBrushRadius(radius_ + (e->angleDelta().y() > 0 ? 1 : -1));
    update();
    return;
  }
  if (image_.empty()) return;
  // Zoom about the cursor: the pixel under it stays where it is.
  const QPointF anchor = WidgetToImage(e->position().toPoint()) + QPointF(0.5, 0.5);
  const double zoom = std::clamp(zoom_ * std::pow(1.0015, e->angleDelta().y()), 1.0, 32.0);
  const double s = Scale() / zoom_ * zoom;
  const QPointF c = anchor - (e->position() - QPointF(width() / 2.0, height() / 2.0)) / s;
  SetViewport(zoom, QPointF(c.x() / image_.cols, c.y() / image_.rows));
}

void LabelCanvas::keyPressEvent(QKeyEvent* e) {
  if (tool_ == Tool::kPolygon && (e->key() == Qt::Key_Return || e->key() == Qt::Key_Enter)) {
    ClosePolygon();
  } else if (tool_ == Tool::kPolygon && e->key() == Qt::Key_Backspace && !polygon_.empty()) {
    polygon_.pop_back();
    update();
  } else {
    QWidget::keyPressEvent(e);
  }
}

}  // namespace decant::ui
