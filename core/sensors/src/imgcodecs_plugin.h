// The border between a program and libdecant_imgcodecs.so, the plugin that holds OpenCV's
// imgcodecs (and with it GDAL, GDCM and ~110 other libraries) for the images Decant's own PNG
// codec leaves to it: JPEG, BMP, TIFF, PNM, and the rarer kinds of PNG (png_codec.h). A program
// loads it with dlopen the first time such an image comes (image_file.cpp); most never do.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace decant::sensors {

struct ImgcodecsPlugin {
  // cv::imread. False with `error` set where OpenCV threw; true with an empty image where it
  // could not decode the file.
  bool (*read)(const std::string& path, int flags, cv::Mat& image, std::string& error);
  // cv::imencode. False with `error` set where OpenCV threw or could not encode.
  bool (*encode)(const std::string& ext, const cv::Mat& image, const std::vector<int>& params,
                 std::vector<unsigned char>& out, std::string& error);
  // cv::haveImageWriter.
  bool (*have_writer)(const std::string& path);
};

// The plugin's one exported symbol, a `const ImgcodecsPlugin* (*)(const char** build)`: its
// functions, and in `build` the build it was compiled in (DECANT_IMGCODECS_ID), which the program
// checks against its own (decant/base/plugin.h, LoadBuiltPlugin).
inline constexpr const char* kImgcodecsSymbol = "decant_imgcodecs_plugin";

}  // namespace decant::sensors
