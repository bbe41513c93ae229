// The container locator through its plugin (locator_plugin.h), loaded the first time a program
// locates: a program that never does (most of decant-cli's commands, most tests) does not load
// PCL's libraries.
#include <mutex>
#include <string>

#include "decant/base/error.h"
#include "decant/base/plugin.h"
#include "decant/perception/container_locator.h"
#include "locator_plugin.h"

namespace decant::perception {
namespace {

constexpr PluginSpec kPlugin{"the container locator's plugin", "libdecant_locator_pcl.so",
                             "DECANT_LOCATOR_PLUGIN", kLocatorSymbol, DECANT_LOCATOR_ID};

std::mutex plugin_mutex;
const LocatorPlugin* plugin = nullptr;  // guarded by plugin_mutex until set, then never changed

// The plugin, loaded on first use (a failed load is tried again by the next call).
const LocatorPlugin& Locator() {
  std::lock_guard lock(plugin_mutex);
  if (plugin == nullptr) plugin = &LoadBuiltPlugin<LocatorPlugin>(kPlugin);
  return *plugin;
}

LocateResult Locate(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                    const geometry::Container* mesh, const sensors::Camera& rgb_camera,
                    const LocatorOptions& options) {
  LocateResult result;
  std::string error;
  if (!Locator().locate(depth_mm, depth_camera, mesh, rgb_camera, options, result, error))
    throw InputError(error);
  return result;
}

}  // namespace

LocateResult LocateContainer(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                             const geometry::Container& container,
                             const sensors::Camera& rgb_camera, const LocatorOptions& options) {
  return Locate(depth_mm, depth_camera, &container, rgb_camera, options);
}

LocateResult LocateWithoutMesh(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                               const sensors::Camera& rgb_camera, const LocatorOptions& options) {
  return Locate(depth_mm, depth_camera, nullptr, rgb_camera, options);
}

}  // namespace decant::perception
