// The one place where core types become Qt types.
#pragma once

#include <QColor>
#include <QString>

#include "decant/geometry/container.h"

namespace decant::ui {

QColor ToQColor(const geometry::Rgb& rgb);
QString ToQString(const std::string& text);
// "412.3 ml"
QString FormatMl(double volume_ml, int decimals = 1);

}  // namespace decant::ui
