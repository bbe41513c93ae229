#include "support/test_support.h"

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <system_error>

#include "decant/base/allocator.h"

namespace decant::testing {
namespace {
// The code under test runs with the programs' allocator settings (their main calls the same).
[[maybe_unused]] const bool kAllocatorTuned = TuneAllocator();
}  // namespace

std::filesystem::path TestDataDir() {
  return DECANT_TEST_DATA_DIR;
}
std::filesystem::path ResourceDir() {
  return DECANT_TEST_RESOURCE_DIR;
}

TempDir::TempDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name =
      info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "decant";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  std::random_device rd;
  path_ =
      std::filesystem::temp_directory_path() / ("decant-test-" + name + "-" + std::to_string(rd()));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

ScopedCurrentPath::ScopedCurrentPath(const std::filesystem::path& dir)
    : previous_(std::filesystem::current_path()) {
  std::filesystem::current_path(dir);
}

ScopedCurrentPath::~ScopedCurrentPath() {
  std::error_code ec;
  std::filesystem::current_path(previous_, ec);
}

ScopedEnv::ScopedEnv(std::string name, const char* value) : name_(std::move(name)) {
  if (const char* old = std::getenv(name_.c_str()); old != nullptr) previous_ = old;
  if (value != nullptr)
    setenv(name_.c_str(), value, 1);
  else
    unsetenv(name_.c_str());
}

ScopedEnv::~ScopedEnv() {
  if (previous_)
    setenv(name_.c_str(), previous_->c_str(), 1);
  else
    unsetenv(name_.c_str());
}

}  // namespace decant::testing

#include <map>
#include <mutex>

namespace decant::testing {

const geometry::Container& BuiltinContainer(const std::string& id) {
  static std::mutex mutex;
  static std::map<std::string, geometry::Container> cache;
  std::lock_guard lock(mutex);
  auto it = cache.find(id);
  if (it == cache.end())
    it = cache.emplace(id, geometry::ReadCatalogContainer(ResourceDir() / "containers", id)).first;
  return it->second;
}

std::vector<geometry::Container> BuiltinContainers() {
  std::vector<geometry::Container> containers;
  for (auto& d : geometry::ReadContainerCatalog(ResourceDir() / "containers"))
    containers.emplace_back(std::move(d));
  return containers;
}

}  // namespace decant::testing
