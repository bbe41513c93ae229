#include "ui/conversions.h"

#include <algorithm>
#include <cmath>

namespace decant::ui {

QColor ToQColor(const geometry::Rgb& rgb) {
  auto channel = [](double v) {
    return static_cast<int>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
  };
  return QColor(channel(rgb[0]), channel(rgb[1]), channel(rgb[2]));
}

QString ToQString(const std::string& text) {
  return QString::fromStdString(text);
}

QImage ToQImage(const cv::Mat& image) {
  if (image.empty()) return {};
  if (image.type() == CV_8UC3) {
    QImage out(image.data, image.cols, image.rows, static_cast<int>(image.step),
               QImage::Format_BGR888);
    return out.copy();
  }
  if (image.type() == CV_8UC1) {
    QImage out(image.data, image.cols, image.rows, static_cast<int>(image.step),
               QImage::Format_Grayscale8);
    return out.copy();
  }
  return {};
}

QString FormatMl(double volume_ml, int decimals) {
  return QStringLiteral("%1 ml").arg(volume_ml, 0, 'f', decimals);
}

}  // namespace decant::ui
