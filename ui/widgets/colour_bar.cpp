#include "ui/widgets/colour_bar.h"

#include <QPainter>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "ui/conversions.h"

namespace decant::ui {

ColourBar::ColourBar(int colormap, const QString& title, QWidget* parent)
    : QWidget(parent), title_(title) {
  cv::Mat values(256, 1, CV_8UC1);
  for (int i = 0; i < 256; ++i)
    values.at<uchar>(i) = static_cast<uchar>(255 - i);  // high at the top
  cv::Mat colours;
  cv::applyColorMap(values, colours, colormap);
  ramp_ = ToQImage(colours);
  setMinimumWidth(84);
}

void ColourBar::SetRange(double lo, double hi, const QString& unit, int decimals) {
  lo_ = lo;
  hi_ = hi;
  unit_ = unit;
  decimals_ = decimals;
  update();
}

void ColourBar::paintEvent(QPaintEvent*) {
  QPainter p(this);
  const QFontMetrics fm = fontMetrics();
  const int text_h = fm.height();
  const QRect bar(4, 2 * text_h + 4, 14, height() - 3 * text_h - 10);
  p.drawText(QRect(0, 0, width(), text_h), Qt::AlignLeft, title_);
  p.drawImage(bar, ramp_);
  p.setPen(palette().color(QPalette::WindowText));
  p.drawRect(bar.adjusted(0, 0, -1, -1));
  const QString hi = QString::number(hi_, 'f', decimals_) + unit_;
  const QString lo = QString::number(lo_, 'f', decimals_) + unit_;
  p.drawText(QPoint(bar.right() + 4, bar.top() + fm.ascent()), hi);
  p.drawText(QPoint(bar.right() + 4, bar.bottom()), lo);
}

}  // namespace decant::ui
