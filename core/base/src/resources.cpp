#include "decant/base/resources.h"

#include <cstdlib>
#include <system_error>

#include "decant/base/error.h"

namespace decant {

std::filesystem::path FindResourceDir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("DECANT_RESOURCES"); env != nullptr && *env != '\0') {
    if (!fs::is_directory(env)) {
      throw InputError(std::string("DECANT_RESOURCES='") + env + "' is not a directory");
    }
    return env;
  }
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "decant" / "resources";
    if (fs::is_directory(installed)) return installed;
  }
  const fs::path source = DECANT_SOURCE_RESOURCE_DIR;
  if (fs::is_directory(source)) return source;
  throw InputError(
      "cannot find Decant's resources: set DECANT_RESOURCES to the 'resources' folder");
}

}  // namespace decant
