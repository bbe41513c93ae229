// A ROS master of the test's own on a free local port, and child processes (a simulator node) that
// go with their children when the test ends: for the tests that run the ROS path for real.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <sys/types.h>

namespace decant::testing {

// A free TCP port on 127.0.0.1, as the kernel hands one out.
int FreePort();

// `sh -c command` in its own process group; SIGINT (then SIGKILL) to the group when this goes.
class Child {
 public:
  explicit Child(const std::string& command);
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

 private:
  pid_t pid_ = -1;
};

// Points ROS_MASTER_URI (and the log and home folders) at `dir` and a free port and starts a
// ROS master there; up() says whether it answered within 20 s. The test asks it over its own
// XML-RPC API, not through rosparam (a Python program, 0.3 s of CPU a call).
class LocalRosMaster {
 public:
  explicit LocalRosMaster(const std::filesystem::path& dir);
  bool up() const { return up_; }
  const std::string& uri() const { return uri_; }
  // The master dies, as a crashed roscore would; Start brings a new one up on the same port and
  // says whether it answered.
  void Kill();
  bool Start();
  // Whether a master answers on the port now.
  bool Answers() const;
  // Whether the parameter server holds `key` (false where no master answers); WaitForParam asks
  // until it does or `timeout_s` has passed.
  bool HasParam(const std::string& key) const;
  bool WaitForParam(const std::string& key, double timeout_s) const;

 private:
  std::filesystem::path dir_;
  int port_ = 0;
  std::string uri_;
  std::optional<Child> master_;
  bool up_ = false;
};

}  // namespace decant::testing
