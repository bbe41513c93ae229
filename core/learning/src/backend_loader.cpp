// A program's side of the plugin (backend.h): libdecant_learning_torch.so, loaded on the first
// call of TheBackend().
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>
#include <string>

#include "backend.h"
#include "decant/base/error.h"

namespace decant::learning {
namespace fs = std::filesystem;
namespace {

constexpr const char* kPluginFile = "libdecant_learning_torch.so";

[[noreturn]] void Refuse(const fs::path& plugin, const std::string& why) {
  throw InputError("the networks' libtorch plugin '" + plugin.string() + "' " + why +
                   " (reinstall Decant, or point DECANT_LEARNING_PLUGIN at the file)");
}

// DECANT_LEARNING_PLUGIN when set; otherwise beside the program, as built (build/bin and
// build/lib/<triplet>/decant) and as installed (/usr/bin and /usr/lib/<triplet>/decant): the
// same relative directory, DECANT_PLUGIN_DIR_FROM_BIN, set by the build.
fs::path PluginPath() {
  if (const char* env = std::getenv("DECANT_LEARNING_PLUGIN"); env && *env)
    return fs::absolute(env);  // dlopen would search the library path for a bare name
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec)
    Refuse(kPluginFile,
           "cannot be found: this program's own path is unknown (" + ec.message() + ")");
  return (exe.parent_path() / DECANT_PLUGIN_DIR_FROM_BIN / kPluginFile).lexically_normal();
}

std::mutex mutex;
const Backend* loaded = nullptr;         // guarded by mutex until set, then never changed
std::optional<int> threads_before_load;  // SetThreads before the plugin was there

const Backend* Load() {
  const fs::path path = PluginPath();
  if (!fs::exists(path)) Refuse(path, "is not there");
  // Local: its libtorch and its copies of Decant's modules stay its own. Never closed: its
  // objects live as long as the program.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) Refuse(path, std::string("could not be loaded: ") + dlerror());
  auto entry = reinterpret_cast<BackendEntry>(dlsym(handle, kBackendSymbol));
  if (!entry) Refuse(path, std::string("has no ") + kBackendSymbol);
  const char* build = "";
  const Backend* backend = entry(&build);
  if (!backend || std::strcmp(build, DECANT_BACKEND_ID) != 0)
    Refuse(path, std::string("is of another build (") + build + "; this program's " +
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
