// Inside eval only: an image encoded as PNG and written whole (temporary name, then rename).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "decant/sensors/image_file.h"

namespace decant::eval {

// The file's extension picks the format (a plot may be asked for as .jpg); see WriteImage.
inline void WritePng(const std::filesystem::path& path, const cv::Mat& image,
                     const std::vector<int>& params = {}) {
  sensors::WriteImage(path, image, params);
}

}  // namespace decant::eval
