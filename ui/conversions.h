// The one place where core types become Qt types.
#pragma once

#include <QColor>
#include <QImage>
#include <QString>
#include <opencv2/core/mat.hpp>

#include "decant/geometry/container.h"

namespace decant::ui {

QColor ToQColor(const geometry::Rgb& rgb);
QString ToQString(const std::string& text);
// "412.3 ml"
QString FormatMl(double volume_ml, int decimals = 1);
// A deep copy of an 8-bit BGR (3 channels) or grey (1 channel) image.
QImage ToQImage(const cv::Mat& image);

}  // namespace decant::ui
