#include "ui/widgets/image_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

namespace decant::ui {

ImageView::ImageView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setMinimumSize(160, 120);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
}

void ImageView::SetImage(const QImage& image) {
  image_ = image;
  update();
}

void ImageView::SetPlaceholder(const QString& text) {
  placeholder_ = text;
  image_ = QImage();
  update();
}

void ImageView::SetViewport(double zoom, const QPointF& centre) {
  zoom = std::clamp(zoom, 1.0, 32.0);
  const QPointF c =
      zoom == 1.0 ? QPointF(0.5, 0.5)
                  : QPointF(std::clamp(centre.x(), 0.0, 1.0), std::clamp(centre.y(), 0.0, 1.0));
  if (zoom == zoom_ && c == centre_) return;
  zoom_ = zoom;
  centre_ = c;
  update();
  Q_EMIT viewportChanged(zoom_, centre_);
}

double ImageView::Scale() const {
  if (image_.isNull()) return 1.0;
  return zoom_ * std::min(width() / double(image_.width()), height() / double(image_.height()));
}

QPointF ImageView::CentrePx() const {
  return {centre_.x() * image_.width(), centre_.y() * image_.height()};
}

QPointF ImageView::WidgetToImage(const QPointF& p) const {
  return CentrePx() + (p - QPointF(width() / 2.0, height() / 2.0)) / Scale();
}

QPointF ImageView::ImageToWidget(const QPointF& p) const {
  return QPointF(width() / 2.0, height() / 2.0) + (p - CentrePx()) * Scale();
}

void ImageView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), palette().window());
  if (image_.isNull()) {
    painter.drawText(rect().adjusted(8, 8, -8, -8), Qt::AlignCenter | Qt::TextWordWrap,
                     placeholder_);
    return;
  }
  const QPointF top_left = ImageToWidget(QPointF(0, 0));
  const QRectF target(top_left, QSizeF(image_.width(), image_.height()) * Scale());
  // Zoomed in, pixels stay square blocks: what an annotator needs to see.
  painter.setRenderHint(QPainter::SmoothPixmapTransform, zoom_ < 2.0);
  painter.drawImage(target, image_);
}

void ImageView::wheelEvent(QWheelEvent* e) {
  if (image_.isNull()) return;
  const QPointF anchor = WidgetToImage(e->position());
  const double factor = std::pow(1.0015, e->angleDelta().y());
  const double zoom = std::clamp(zoom_ * factor, 1.0, 32.0);
  // Keep the pixel under the cursor where it is.
  const double scale_after = Scale() / zoom_ * zoom;
  const QPointF centre =
      anchor - (e->position() - QPointF(width() / 2.0, height() / 2.0)) / scale_after;
  SetViewport(zoom, QPointF(centre.x() / image_.width(), centre.y() / image_.height()));
  e->accept();
}

void ImageView::mousePressEvent(QMouseEvent* e) {
  dragging_ = true;
  drag_from_ = e->position();
}

void ImageView::mouseMoveEvent(QMouseEvent* e) {
  if (dragging_ && zoom_ > 1.0) {
    const QPointF delta = (e->position() - drag_from_) / Scale();
    drag_from_ = e->position();
    SetViewport(zoom_, centre_ - QPointF(delta.x() / image_.width(), delta.y() / image_.height()));
  }
  if (image_.isNull()) return;
  const QPointF p = WidgetToImage(e->position());
  const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
  if (x >= 0 && y >= 0 && x < image_.width() && y < image_.height()) Q_EMIT hovered(x, y);
}

void ImageView::mouseReleaseEvent(QMouseEvent*) {
  dragging_ = false;
}

void ImageView::mouseDoubleClickEvent(QMouseEvent*) {
  SetViewport(1.0, QPointF(0.5, 0.5));
}

}  // namespace decant::ui
