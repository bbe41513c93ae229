// Inside eval only: an image encoded as PNG and written whole (temporary name, then rename).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "decant/dataset/sequence.h"

namespace decant::eval {

inline void WritePng(const std::filesystem::path& path, const cv::Mat& image,
                     const std::vector<int>& params = {}) {
  std::vector<uchar> png;
  cv::imencode(".png", image, png, params);
  dataset::WriteFileAtomically(path, std::string(png.begin(), png.end()));
}

}  // namespace decant::eval
