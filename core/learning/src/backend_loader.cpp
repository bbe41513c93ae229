// A program's TheBackend(): libdecant_learning_torch.so, loaded on the first call.
#include <dlfcn.h>

#include <cstdlib>
#include <mutex>
#include <string>

#include "backend.h"
#include "decant/base/error.h"

namespace decant::learning {
namespace fs = std::filesystem;
namespace {

constexpr const char* kPluginFile = "libdecant_learning_torch.so";

// DECANT_LEARNING_PLUGIN when set; otherwise beside the program, as built (build/bin and
// build/lib/...) and as installed (/usr/bin and /usr/lib/...): the same relative directory,
// DECANT_PLUGIN_DIR_FROM_BIN, set by the build.
fs::path PluginPath() {
  if (const char* env = std::getenv("DECANT_LEARNING_PLUGIN"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path dir = ec ? fs::current_path() : exe.parent_path();
  return (dir / DECANT_PLUGIN_DIR_FROM_BIN / kPluginFile).lexically_normal();
}

const Backend* Load() {
  const fs::path path = PluginPath();
  auto fail = [&](const std::string& why) -> const Backend* {
    throw InputError("the networks' libtorch plugin '" + path.string() + "' " + why +
                     " (reinstall Decant, or point DECANT_LEARNING_PLUGIN at the file)");
  };
  if (!fs::exists(path)) return fail("is not there");
  // Local: its libtorch and its copies of Decant's modules stay its own.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) return fail(std::string("could not be loaded: ") + dlerror());
  auto entry = reinterpret_cast<BackendEntry>(dlsym(handle, kBackendSymbol));
  if (!entry) return fail(std::string("has no ") + kBackendSymbol);
  int version = 0;
  const Backend* backend = entry(&version);
  if (version != kBackendVersion || !backend)
    return fail("is of another build (interface version " + std::to_string(version) +
                ", this program's " + std::to_string(kBackendVersion) + ")");
  return backend;  // never closed: its objects live as long as the program
}

}  // namespace

const Backend& TheBackend() {
  static std::once_flag once;
  static const Backend* backend = nullptr;
  std::call_once(once, [] { backend = Load(); });
  return *backend;
}

}  // namespace decant::learning
