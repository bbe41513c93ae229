#include "decant/base/json_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fstream>
#include <system_error>

#include "decant/base/error.h"

namespace decant {
namespace fs = std::filesystem;

std::string WriteErrorText(int error) {
  // A full disk (or a quota, or a file-size limit) is the one a lab meets: say it plainly.
  if (error == ENOSPC || error == EDQUOT || error == EFBIG)
    return std::string("disk full (") + std::strerror(error) + ")";
  return std::strerror(error);
}

std::optional<std::string> ReadWholeFile(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  struct stat st {};
  const bool sized = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size >= 0;
  // One byte more than its size, so that the read that finds the end needs no more room; to the
  // end however the size changes meanwhile (a file still being written, or one in /proc).
  std::string bytes(sized ? static_cast<std::size_t>(st.st_size) + 1 : 65536, '\0');
  std::size_t done = 0;
  for (;;) {
    if (done == bytes.size()) bytes.resize(2 * bytes.size());
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      ::close(fd);
      return std::nullopt;
    }
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  bytes.resize(done);
  return bytes;
}

void WriteFileAtomically(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + ".partial";
  // POSIX calls, not a stream: a stream reports a failed flush at close, when it is too late to
  // know why, and would leave a short file to be renamed into place.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError("cannot write '" + tmp.string() + "': " + WriteErrorText(errno));
  auto fail = [&](int error) {
    ::close(fd);
    std::error_code ec;
    fs::remove(tmp, ec);
    throw InputError("cannot write '" + path.string() + "': " + WriteErrorText(error));
  };
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : ENOSPC);
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int error = errno;
    std::error_code ec;
    fs::remove(tmp, ec);
    throw InputError("cannot write '" + path.string() + "': " + WriteErrorText(error));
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
