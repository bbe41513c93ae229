// Decant's plugins (the networks' libtorch, OpenCV's imgcodecs, the locator's PCL): shared modules
// a program loads with dlopen only when it needs them, found where the build and the package put
// them.
#pragma once

#include <cstring>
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

// One of Decant's plugins, as its program knows it. Its entry point is a
// `const Plugin* (*)(const char** build)`: the plugin's functions, and in `build` the build it
// was compiled in (the border's ID, CMake's decant_build_id), which must be the program's own.
struct PluginSpec {
  const char* what;      // in messages: "the container locator's plugin"
  const char* file;      // "libdecant_locator_pcl.so"
  const char* env_var;   // "DECANT_LOCATOR_PLUGIN"
  const char* symbol;    // the entry point
  const char* build_id;  // this program's
};

// Throws InputError: "<what> '<path>' <why> (reinstall Decant, or point <env_var> at the file)".
[[noreturn]] void RefusePlugin(const PluginSpec& spec, const std::filesystem::path& path,
                               const std::string& why);

// The plugin `spec` names, loaded (LoadPluginEntry) and its build checked; refused by name
// (RefusePlugin) when it is missing, not a library, without its entry point, or of another build.
// Not cached: a caller keeps what it returns.
template <typename Plugin>
const Plugin& LoadBuiltPlugin(const PluginSpec& spec) {
  const PluginEntry found = LoadPluginEntry(spec.file, spec.env_var, spec.symbol);
  if (found.entry == nullptr) RefusePlugin(spec, found.path, found.problem);
  using Entry = const Plugin* (*)(const char** build);
  const char* build = "";
  const Plugin* plugin = reinterpret_cast<Entry>(found.entry)(&build);
  if (plugin == nullptr || std::strcmp(build, spec.build_id) != 0) {
    RefusePlugin(
        spec, found.path,
        std::string("is of another build (") + build + "; this program's " + spec.build_id + ")");
  }
  return *plugin;
}

}  // namespace decant
