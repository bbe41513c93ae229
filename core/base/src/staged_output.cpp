#include "decant/base/staged_output.h"

#include <system_error>

#include "decant/base/error.h"

namespace decant {
namespace fs = std::filesystem;

StagedOutputs::~StagedOutputs() {
  if (committed_) return;
  for (const auto& [final, temp] : staged_) {
    std::error_code ec;
    fs::remove_all(temp, ec);
  }
}

fs::path StagedOutputs::Add(const fs::path& final) {
  if (final.empty()) throw InputError("an output path is empty");
  std::error_code ec;
  if (fs::exists(final, ec) && !overwrite_) {
    throw InputError("'" + final.string() + "' already exists (use --overwrite to replace it)");
  }
  const fs::path name =
      final.filename().empty() ? final.parent_path().filename() : final.filename();
  const fs::path dir =
      final.filename().empty() ? final.parent_path().parent_path() : final.parent_path();
  const fs::path temp = dir / (name.stem().string() + ".partial" + name.extension().string());
  fs::remove_all(temp, ec);
  if (!dir.empty()) fs::create_directories(dir, ec);
  staged_.emplace_back(dir / name, temp);
  return temp;
}

void StagedOutputs::Commit() {
  for (const auto& [final, temp] : staged_) {
    std::error_code ec;
    if (!fs::exists(temp, ec)) continue;  // an output the command chose not to make
    if (fs::is_directory(final, ec) && fs::is_directory(temp, ec)) fs::remove_all(final, ec);
    fs::rename(temp, final, ec);
    if (ec) throw InputError("cannot put '" + final.string() + "' in place: " + ec.message());
  }
  committed_ = true;
}

}  // namespace decant
