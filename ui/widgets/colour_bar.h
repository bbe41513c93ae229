// A vertical colour bar for a colour-mapped view: the map's colours from low (bottom) to high
// (top), the range's ends and a title, as matplotlib's colorbar shows them.
#pragma once

#include <QImage>
#include <QString>
#include <QWidget>

namespace decant::ui {

class ColourBar : public QWidget {
  Q_OBJECT

 public:
  // `colormap`: an OpenCV colour map (cv::COLORMAP_INFERNO, ...).
  ColourBar(int colormap, const QString& title, QWidget* parent = nullptr);
  void SetRange(double lo, double hi, const QString& unit = QString(), int decimals = 1);
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  QString title() const { return title_; }
  QSize sizeHint() const override { return {64, 200}; }

 protected:
  void paintEvent(QPaintEvent*) override;

 private:
  QImage ramp_;
  QString title_, unit_;
  double lo_ = 0.0, hi_ = 1.0;
  int decimals_ = 1;
};

}  // namespace decant::ui
