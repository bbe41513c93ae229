// A program's side of the plugin (backend.h): libdecant_learning_torch.so, loaded on the first
// call of TheBackend().
#include <mutex>
#include <optional>
#include <string>

#include "backend.h"
#include "decant/base/plugin.h"

namespace decant::learning {
namespace {

constexpr PluginSpec kPlugin{"the networks' libtorch plugin", "libdecant_learning_torch.so",
                             "DECANT_LEARNING_PLUGIN", kBackendSymbol, DECANT_BACKEND_ID};

std::mutex mutex;
const Backend* loaded = nullptr;         // guarded by mutex until set, then never changed
std::optional<int> threads_before_load;  // SetThreads before the plugin was there

const Backend* Load() {
  const Backend* backend = &LoadBuiltPlugin<Backend>(kPlugin);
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
