// An image fitted to the widget, with zoom (the wheel, about the cursor), pan (drag) and a reset
// (double-click), and the pixel under the cursor reported for read-outs. Views that show the same
// scene can be linked: one's zoom and pan are copied to the others (SetViewport).
#pragma once

#include <QImage>
#include <QPointF>
#include <QWidget>

namespace decant::ui {

class ImageView : public QWidget {
  Q_OBJECT

 public:
  explicit ImageView(QWidget* parent = nullptr);

  void SetImage(const QImage& image);
  const QImage& image() const { return image_; }
  // Shown in place of the image when there is none ("no board found: ...").
  void SetPlaceholder(const QString& text);
  // zoom 1 = the whole image fitted; centre as a fraction of the image (0.5, 0.5 = middle), so
  // that views of different resolutions (RGB and thermal) can share one viewport.
  void SetViewport(double zoom, const QPointF& centre_fraction);
  double zoom() const { return zoom_; }
  QPointF centreFraction() const { return centre_; }
  QPointF WidgetToImage(const QPointF& widget_px) const;
  QPointF ImageToWidget(const QPointF& image_px) const;

 Q_SIGNALS:
  // The image pixel under the cursor (inside the image only).
  void hovered(int x, int y);
  void viewportChanged(double zoom, const QPointF& centre_fraction);

 protected:
  void paintEvent(QPaintEvent*) override;
  void wheelEvent(QWheelEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void mouseDoubleClickEvent(QMouseEvent*) override;

 private:
  double Scale() const;  // widget px per image px
  QImage image_;
  QString placeholder_;
  double zoom_ = 1.0;
  QPointF centre_{0.5, 0.5};
  QPointF CentrePx() const;
  bool dragging_ = false;
  QPointF drag_from_;
};

}  // namespace decant::ui
