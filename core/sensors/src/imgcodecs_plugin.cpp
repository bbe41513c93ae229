// libdecant_imgcodecs.so: OpenCV's imgcodecs behind the border of imgcodecs_plugin.h.
#include "imgcodecs_plugin.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace decant::sensors {
namespace {

bool Read(const std::string& path, int flags, cv::Mat& image, std::string& error) {
  try {
    image = cv::imread(path, flags);
    return true;
  } catch (const cv::Exception& e) {
    error = e.what();
    return false;
  }
}

bool Encode(const std::string& ext, const cv::Mat& image, const std::vector<int>& params,
            std::vector<unsigned char>& out, std::string& error) {
  try {
    if (cv::imencode(ext, image, out, params)) return true;
    error = "OpenCV could not encode it";
  } catch (const cv::Exception& e) {
    error = e.what();
  }
  return false;
}

bool HaveWriter(const std::string& path) {
  try {
    return cv::haveImageWriter(path);
  } catch (const cv::Exception&) {
    return false;
  }
}

constexpr ImgcodecsPlugin kPlugin{Read, Encode, HaveWriter};

}  // namespace
}  // namespace decant::sensors

extern "C" __attribute__((visibility("default"))) const decant::sensors::ImgcodecsPlugin*
decant_imgcodecs_plugin(const char** build) {
  *build = DECANT_IMGCODECS_ID;
  return &decant::sensors::kPlugin;
}
