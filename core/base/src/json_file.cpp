#include "decant/base/json_file.h"

#include <fstream>
#include <system_error>

#include "decant/base/error.h"

namespace decant {
namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError("cannot write '" + tmp.string() + "'");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw InputError("cannot write '" + tmp.string() + "'");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw InputError("cannot write '" + path.string() + "': " + ec.message());
  }
}

void WriteJsonFile(const fs::path& path, const nlohmann::json& json) {
  WriteFileAtomically(path, json.dump(1) + "\n");
}

nlohmann::json ReadJsonFile(const fs::path& path, const std::string& what) {
  const std::string where = what + " '" + path.string() + "'";
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(where + ": cannot open (no such file)");
  if (!fs::is_regular_file(path, ec)) throw InputError(where + ": cannot open (not a file)");
  std::ifstream in(path);
  if (!in) throw InputError(where + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number past a double's range (1e999).
    throw InputError(where + ": not valid JSON: " + e.what());
  }
}

}  // namespace decant
