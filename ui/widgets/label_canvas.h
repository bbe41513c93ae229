// An image with a binary label over it, and the tools to change the label: a round brush and
// eraser (drag), a polygon (click the corners; double-click, Enter or clicking the first corner
// fills it; Backspace takes the last corner back; a right-click drops it), and a flood fill from
// a clicked pixel over the image's colours within a tolerance (Shift-click removes the region
// instead). The label stays 0/255: everything is drawn without anti-aliasing (LINE_8). A finished
// edit is reported with the label before and after it, for undo.
//
// Ctrl + wheel zooms about the cursor, a middle- or right-button drag pans, and a double
// middle-click fits the image again; the wheel alone sizes the brush. The viewport can be linked
// to other views (SetViewport / viewportChanged, in fractions of the image).
#pragma once

#include <QImage>
#include <QPointF>
#include <QWidget>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace decant::ui {

class LabelCanvas : public QWidget {
  Q_OBJECT

 public:
  enum class Tool { kBrush, kEraser, kPolygon, kFlood };
  explicit LabelCanvas(QWidget* parent = nullptr);

  void SetImage(const cv::Mat& bgr);
  void SetLabel(const cv::Mat& mask);  // CV_8UC1; copied
  const cv::Mat& label() const { return label_; }
  void SetTool(Tool tool);
  Tool tool() const { return tool_; }
  void SetBrushRadius(int px);
  int brushRadius() const { return radius_; }
  void SetOpacity(double opacity);
  // Flood fill: how far (per channel, 0-255) a pixel may be from the clicked one.
  void SetFloodTolerance(int tolerance);
  int floodTolerance() const { return tolerance_; }
  // The polygon being drawn, in image pixels (empty when none).
  const std::vector<QPointF>& polygon() const { return polygon_; }
  // Fills the polygon drawn so far (at least 3 corners); false when there is none.
  bool ClosePolygon();
  // Flood-fills from `seed` (image pixels); `remove` clears the region instead.
  bool FloodFill(const QPoint& seed, bool remove = false);

  // zoom 1 = the whole image fitted; centre as a fraction of the image (0.5, 0.5 = middle).
  void SetViewport(double zoom, const QPointF& centre_fraction);
  double zoom() const { return zoom_; }
  QPointF centreFraction() const { return centre_; }
  // Where an image pixel is on the widget (for tests and hover read-outs).
  QPoint ImageToWidget(const QPointF& image_px) const;
  QPointF WidgetToImage(const QPoint& widget_px) const;

 Q_SIGNALS:
  void strokeFinished(const cv::Mat& before, const cv::Mat& after);
  void hovered(int x, int y);
  void viewportChanged(double zoom, const QPointF& centre_fraction);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void mouseDoubleClickEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;
  void keyPressEvent(QKeyEvent*) override;

 private:
  double Scale() const;  // widget px per image px
  void Dab(const QPointF& image_px);
  void Compose();
  void Finish(const cv::Mat& before);

  cv::Mat image_;
  cv::Mat label_;
  cv::Mat before_;
  QImage composed_;
  Tool tool_ = Tool::kBrush;
  int radius_ = 6;
  int tolerance_ = 12;
  double opacity_ = 0.5;
  bool painting_ = false;
  QPointF last_;
  std::vector<QPointF> polygon_;
  QPointF hover_;
  double zoom_ = 1.0;
  QPointF centre_{0.5, 0.5};
  bool panning_ = false;
  QPoint pan_from_;
};

}  // namespace decant::ui
