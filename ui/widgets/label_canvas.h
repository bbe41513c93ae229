// An image with a binary label over it, painted with a round brush or eraser. Strokes are in
// image pixels; the label stays 0/255 (drawn without anti-aliasing). A finished stroke is reported
// with the label before and after it, for undo.
#pragma once

#include <QImage>
#include <QWidget>
#include <opencv2/core/mat.hpp>

namespace decant::ui {

class LabelCanvas : public QWidget {
  Q_OBJECT

 public:
  enum class Tool { kBrush, kEraser };
  explicit LabelCanvas(QWidget* parent = nullptr);

  void SetImage(const cv::Mat& bgr);
  void SetLabel(const cv::Mat& mask);  // CV_8UC1; copied
  const cv::Mat& label() const { return label_; }
  void SetTool(Tool tool) { tool_ = tool; }
  Tool tool() const { return tool_; }
  void SetBrushRadius(int px);
  int brushRadius() const { return radius_; }
  void SetOpacity(double opacity);
  // Where an image pixel is on the widget (for tests and hover read-outs).
  QPoint ImageToWidget(const QPointF& image_px) const;
  QPointF WidgetToImage(const QPoint& widget_px) const;

 Q_SIGNALS:
  void strokeFinished(const cv::Mat& before, const cv::Mat& after);
  void hovered(int x, int y);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent*) override;
  void mouseMoveEvent(QMouseEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void wheelEvent(QWheelEvent*) override;

 private:
  QRectF ImageRect() const;
  void Dab(const QPointF& image_px);

  cv::Mat image_;
  cv::Mat label_;
  cv::Mat before_;
  QImage composed_;
  Tool tool_ = Tool::kBrush;
  int radius_ = 6;
  double opacity_ = 0.5;
  bool painting_ = false;
  QPointF last_;
  void Compose();
};

}  // namespace decant::ui
