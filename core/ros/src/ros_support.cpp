#include <chrono>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <thread>

#include <ros/ros.h>

#include "baxter_core_msgs/AssemblyState.h"
#include "baxter_core_msgs/JointCommand.h"
#include "decant/base/error.h"
#include "decant/ros/ros_backend.h"
#include "image_conversions.h"

namespace decant::ros_backend {
namespace {
std::mutex g_mutex;
std::unique_ptr<ros::AsyncSpinner> g_spinner;
}  // namespace

double RosClock::Now() const {
  return ros::Time::now().toSec();
}

void InitRos(const std::string& node_name, double timeout_s) {
  std::lock_guard lock(g_mutex);
  if (!ros::isInitialized()) {
    int argc = 0;
    ros::init(argc, nullptr, node_name, ros::init_options::NoSigintHandler);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!ros::master::check()) {
    if (std::chrono::steady_clock::now() > deadline) {
      throw InputError("ROS: no master at " + ros::master::getURI() +
                       " (is roscore running? "
                       "set ROS_MASTER_URI)");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!g_spinner) {
    ros::start();
    g_spinner = std::make_unique<ros::AsyncSpinner>(2);
    g_spinner->start();
  }
}

void ShutdownRos() {
  std::lock_guard lock(g_mutex);
  if (g_spinner) g_spinner->stop();
  g_spinner.reset();
  if (ros::isStarted()) ros::shutdown();
}

std::string JointCommandMd5() {
  return ros::message_traits::MD5Sum<baxter_core_msgs::JointCommand>::value();
}
std::string AssemblyStateMd5() {
  return ros::message_traits::MD5Sum<baxter_core_msgs::AssemblyState>::value();
}

cv::Mat ToMat(const sensor_msgs::Image& m) {
  int type = -1, bytes = 0;
  if (m.encoding == "bgr8" || m.encoding == "rgb8") {
    type = CV_8UC3;
    bytes = 3;
  } else if (m.encoding == "16UC1" || m.encoding == "mono16") {
    type = CV_16UC1;
    bytes = 2;
  } else {
    throw InputError("image: encoding '" + m.encoding + "'; expected bgr8, rgb8, 16UC1 or mono16");
  }
  // In 64 bits: a width near 2^32 must not wrap its row's size, nor a side past INT_MAX reach
  // cv::Mat as a negative number.
  constexpr std::uint64_t kMaxSide = std::numeric_limits<int>::max();
  if (m.width == 0 || m.height == 0 || m.width > kMaxSide || m.height > kMaxSide ||
      m.step < std::uint64_t{m.width} * bytes || m.data.size() < std::uint64_t{m.step} * m.height)
    throw InputError("image: " + std::to_string(m.data.size()) + " bytes for " +
                     std::to_string(m.width) + "x" + std::to_string(m.height) + " " + m.encoding);
  if (m.is_bigendian && bytes == 2) throw InputError("image: big-endian 16-bit data");
  cv::Mat wrapped(static_cast<int>(m.height), static_cast<int>(m.width), type,
                  const_cast<unsigned char*>(m.data.data()), m.step);
  cv::Mat out = wrapped.clone();
  if (m.encoding == "rgb8") {
    for (int y = 0; y < out.rows; ++y) {
      auto* p = out.ptr<cv::Vec3b>(y);
      for (int x = 0; x < out.cols; ++x)
        std::swap(p[x][0], p[x][2]);
    }
  }
  return out;
}

sensor_msgs::Image FromMat(const cv::Mat& image, const std::string& encoding16) {
  sensor_msgs::Image m;
  m.height = image.rows;
  m.width = image.cols;
  m.is_bigendian = 0;
  if (image.type() == CV_8UC3) {
    m.encoding = "bgr8";
  } else if (image.type() == CV_16UC1) {
    m.encoding = encoding16;
  } else {
    throw InputError("image: OpenCV type " + std::to_string(image.type()) +
                     "; expected CV_8UC3 or CV_16UC1");
  }
  m.step = static_cast<unsigned>(image.cols * image.elemSize());
  m.data.resize(static_cast<std::size_t>(m.step) * m.height);
  for (int y = 0; y < image.rows; ++y)
    std::memcpy(m.data.data() + static_cast<std::size_t>(y) * m.step, image.ptr(y), m.step);
  return m;
}

}  // namespace decant::ros_backend
