// sensor_msgs/Image <-> cv::Mat for the rig's three images (bgr8/rgb8, 16UC1, mono16).
#pragma once

#include <sensor_msgs/Image.h>
#include <opencv2/core/mat.hpp>

namespace decant::ros_backend {

// Throws InputError for an encoding other than bgr8, rgb8, 16UC1 or mono16, or a truncated buffer.
// RGB comes back as BGR (OpenCV's order).
cv::Mat ToMat(const sensor_msgs::Image& image);
// CV_8UC3 (BGR) -> bgr8; CV_16UC1 -> `encoding16` ("16UC1" or "mono16").
sensor_msgs::Image FromMat(const cv::Mat& image, const std::string& encoding16 = "16UC1");

}  // namespace decant::ros_backend
