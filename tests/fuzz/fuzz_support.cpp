#include "fuzz_support.h"

#include <unistd.h>
#include <fstream>

namespace decant::fuzz {

Scratch& Scratch::Get() {
  static Scratch scratch;
  return scratch;
}

Scratch::Scratch() {
  namespace fs = std::filesystem;
  dir_ = fs::temp_directory_path() / ("decant-fuzz-" + std::to_string(::getpid()));
  fs::remove_all(dir_);
  fs::create_directories(dir_);
  // Leave no folder behind when the process ends normally.
  std::atexit([] {
    std::error_code ec;
    fs::remove_all(Get().dir_, ec);
  });
}

void Scratch::Reset() const {
  namespace fs = std::filesystem;
  for (const auto& entry : fs::directory_iterator(dir_))
    fs::remove_all(entry.path());
}

std::filesystem::path Scratch::Write(const std::string& name, std::string_view bytes) const {
  const auto path = dir_ / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

}  // namespace decant::fuzz
