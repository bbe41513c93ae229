// A program's side of the plugin (backend.h): libdecant_learning_torch.so, loaded on the first
// call of TheBackend().
#include <cstring>
#include <mutex>
#include <optional>
#include <string>

#include "backend.h"
#include "decant/base/error.h"
#include "decant/base/plugin.h"

namespace decant::learning {
namespace fs = std::filesystem;
namespace {

constexpr const char* kPluginFile = "libdecant_learning_torch.so";

[[noreturn]] void Refuse(const fs::path& plugin, const std::string& why) {
  throw InputError("the networks' libtorch plugin '" + plugin.string() + "' " + why +
                   " (reinstall Decant, or point DECANT_LEARNING_PLUGIN at the file)");
}

std::mutex mutex;
const Backend* loaded = nullptr;         // guarded by mutex until set, then never changed
std::optional<int> threads_before_load;  // SetThreads before the plugin was there

const Backend* Load() {
  const PluginEntry found = LoadPluginEntry(kPluginFile, "DECANT_LEARNING_PLUGIN", kBackendSymbol);
  if (found.entry == nullptr) Refuse(found.path, found.problem);
  const char* build = "";
  const Backend* backend = reinterpret_cast<BackendEntry>(found.entry)(&build);
  if (!backend || std::strcmp(build, DECANT_BACKEND_ID) != 0)
    Refuse(found.path, std::string("is of another build (") + build + "; this program's " +
                           DECANT_BACKEND_ID + ")");
  if (threads_before_load) backend->SetThreads(*threads_before_load);
  return backend;
}

}  // namespace

const Backend& TheBackend() {
  std::lock_guard lock(mutex);
  if (!loaded) loaded = Load();  // a failed load is tried again by the next call
  return *loaded;
}

const Backend* LoadedBackend() {
  std::lock_guard lock(mutex);
  return loaded;
}

void SetThreads(int threads) {
  {
    std::lock_guard lock(mutex);
    if (!loaded) {
      threads_before_load = threads;  // applied when a network first needs the plugin
      return;
    }
  }
  loaded->SetThreads(threads);
}

}  // namespace decant::learning
