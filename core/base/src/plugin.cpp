#include "decant/base/plugin.h"

#include "decant/base/error.h"

#include <dlfcn.h>

#include <cstdlib>
#include <system_error>

namespace decant {
namespace fs = std::filesystem;

PluginEntry LoadPluginEntry(const std::string& file, const char* env_var, const char* symbol) {
  PluginEntry out;
  if (const char* env = std::getenv(env_var); env && *env) {
    out.path = fs::absolute(env);  // dlopen would search the library path for a bare name
  } else {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) {
      out.path = file;
      out.problem = "cannot be found: this program's own path is unknown (" + ec.message() + ")";
      return out;
    }
    out.path = (exe.parent_path() / DECANT_PLUGIN_DIR_FROM_BIN / file).lexically_normal();
  }
  std::error_code ec;
  if (!fs::exists(out.path, ec)) {
    out.problem = "is not there";
    return out;
  }
  void* handle = dlopen(out.path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    out.problem = std::string("could not be loaded: ") + dlerror();
    return out;
  }
  out.entry = dlsym(handle, symbol);
  if (out.entry == nullptr) out.problem = std::string("has no ") + symbol;
  return out;
}

void RefusePlugin(const PluginSpec& spec, const fs::path& path, const std::string& why) {
  throw InputError(std::string(spec.what) + " '" + path.string() + "' " + why +
                   " (reinstall Decant, or point " + spec.env_var + " at the file)");
}

}  // namespace decant
