// Decant's plugins (the networks' libtorch, OpenCV's imgcodecs): shared modules a program loads
// with dlopen only when it needs them, found where the build and the package put them.
#pragma once

#include <filesystem>
#include <string>

namespace decant {

// A plugin's entry point, or why there is none.
struct PluginEntry {
  std::filesystem::path path;  // where it was looked for
  void* entry = nullptr;       // the symbol; null on failure
  // On failure, what follows the plugin's path in a message: "is not there", "could not be
  // loaded: <dlerror>", "has no <symbol>", "cannot be found: this program's own path is unknown".
  std::string problem;
};

// Loads plugin `file` and finds `symbol` in it. The file is the one environment variable
// `env_var` names when set, otherwise `file` in Decant's plugin directory beside the running
// program (build/lib/<triplet>/decant as built, /usr/lib/<triplet>/decant as installed). Loaded
// RTLD_NOW | RTLD_LOCAL and never closed: its objects live as long as the program.
PluginEntry LoadPluginEntry(const std::string& file, const char* env_var, const char* symbol);

}  // namespace decant
