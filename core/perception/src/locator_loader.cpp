// The container locator through its plugin (locator_plugin.h), loaded the first time a program
// locates: a program that never does (most of decant-cli's commands, most tests) does not load
// PCL's libraries.
#include <cstring>
#include <filesystem>
#include <mutex>
#include <string>

#include "decant/base/error.h"
#include "decant/base/plugin.h"
#include "decant/perception/container_locator.h"
#include "locator_plugin.h"

namespace decant::perception {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPluginFile = "libdecant_locator_pcl.so";

[[noreturn]] void Refuse(const fs::path& plugin, const std::string& why) {
  throw InputError("the container locator's plugin '" + plugin.string() + "' " + why +
                   " (reinstall Decant, or point DECANT_LOCATOR_PLUGIN at the file)");
}

std::mutex plugin_mutex;
const LocatorPlugin* plugin = nullptr;  // guarded by plugin_mutex until set, then never changed

// The plugin, loaded on first use (a failed load is tried again by the next call).
const LocatorPlugin& Locator() {
  std::lock_guard lock(plugin_mutex);
  if (plugin != nullptr) return *plugin;
  const PluginEntry found = LoadPluginEntry(kPluginFile, "DECANT_LOCATOR_PLUGIN", kLocatorSymbol);
  if (found.entry == nullptr) Refuse(found.path, found.problem);
  const char* build = "";
  const LocatorPlugin* loaded = reinterpret_cast<LocatorEntry>(found.entry)(&build);
  if (loaded == nullptr || std::strcmp(build, DECANT_LOCATOR_ID) != 0)
    Refuse(found.path, std::string("is of another build (") + build + "; this program's " +
                           DECANT_LOCATOR_ID + ")");
  plugin = loaded;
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
