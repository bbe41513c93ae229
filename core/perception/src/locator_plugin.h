// The border between a program and libdecant_locator_pcl.so, the plugin that holds the container
// locator's PCL code (locator_pcl.cpp). PCL's libraries cost every process that links them some
// 80 ms of start-up (the dynamic loader binds 160 000 of their symbols, Debian building them
// -z now), and most of Decant's commands never locate a container: a program loads the plugin
// with dlopen the first time it does (locator_loader.cpp).
#pragma once

#include <string>

#include <opencv2/core/mat.hpp>

#include "decant/geometry/container.h"
#include "decant/perception/container_locator.h"
#include "decant/sensors/camera.h"

namespace decant::perception {

struct LocatorPlugin {
  // The locator (container_locator.h): by the container's mesh, or without one (`mesh` null).
  // False with `error` set where it refused its input (an InputError's message).
  bool (*locate)(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                 const geometry::Container* mesh, const sensors::Camera& rgb_camera,
                 const LocatorOptions& options, LocateResult& result, std::string& error);
};

// The plugin's one exported symbol, a `const LocatorPlugin* (*)(const char** build)`: its
// functions, and in `build` the build it was compiled in (DECANT_LOCATOR_ID), which the program
// checks against its own (decant/base/plugin.h, LoadBuiltPlugin).
inline constexpr const char* kLocatorSymbol = "decant_locator_plugin";

}  // namespace decant::perception
