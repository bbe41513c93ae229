#include "support/ros_master.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <thread>
#include <vector>

#include <xmlrpcpp/XmlRpcClient.h>
#include <xmlrpcpp/XmlRpcValue.h>

namespace decant::testing {

int FreePort() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  const int port = ntohs(a.sin_port);
  close(s);
  return port;
}

Child::Child(const std::string& command) {
  pid_ = fork();
  if (pid_ == 0) {
    setpgid(0, 0);
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
}

Child::~Child() {
  if (pid_ <= 0) return;
  kill(-pid_, SIGINT);
  for (int i = 0; i < 50; ++i) {
    if (waitpid(pid_, nullptr, WNOHANG) == pid_) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  kill(-pid_, SIGKILL);
  waitpid(pid_, nullptr, 0);
}

LocalRosMaster::LocalRosMaster(const std::filesystem::path& dir) : dir_(dir) {
  port_ = FreePort();
  uri_ = "http://127.0.0.1:" + std::to_string(port_);
  setenv("ROS_MASTER_URI", uri_.c_str(), 1);
  setenv("ROS_HOSTNAME", "127.0.0.1", 1);
  setenv("ROS_LOG_DIR", (dir / "roslog").c_str(), 1);
  setenv("ROS_HOME", (dir / "roshome").c_str(), 1);
  Start();
}

void LocalRosMaster::Kill() {
  master_.reset();
  up_ = false;
}

namespace {

// The master's answer to `method` with `args` after the caller id, or nullopt where no master
// answers or it reports a failure (ROS's master API: [code, status message, value], code 1 for
// success). xmlrpcpp's call has no timeout: a process that took the port and never answered
// would hold the test until ctest's timeout, as rosparam would have.
std::optional<XmlRpc::XmlRpcValue> AskMaster(int port, const char* method,
                                             const std::vector<std::string>& args) {
  XmlRpc::XmlRpcClient client("127.0.0.1", port, "/");
  XmlRpc::XmlRpcValue params, result;
  params[0] = std::string("/decant_test");
  for (std::size_t i = 0; i < args.size(); ++i)
    params[static_cast<int>(i) + 1] = args[i];
  const bool answered = client.execute(method, params, result);
  client.close();
  if (!answered || result.getType() != XmlRpc::XmlRpcValue::TypeArray || result.size() != 3 ||
      result[0].getType() != XmlRpc::XmlRpcValue::TypeInt || static_cast<int>(result[0]) != 1)
    return std::nullopt;
  return result[2];
}

// Asks `ready` every `every` until it says yes (true) or `timeout_s` has passed (false).
template <typename Ready>
bool PollUntil(Ready&& ready, double timeout_s, std::chrono::milliseconds every) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!ready()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(every);
  }
  return true;
}

}  // namespace

bool LocalRosMaster::Start() {
  // The master alone, as roscore runs it (roscore is roslaunch starting it and a rosout node; a
  // Python program each, which no test needs).
  master_.emplace("exec rosmaster --core -p " + std::to_string(port_) + " >> " +
                  (dir_ / "rosmaster.log").string() + " 2>&1");
  up_ = PollUntil([this] { return Answers(); }, 20.0, std::chrono::milliseconds(100));
  return up_;
}

bool LocalRosMaster::Answers() const {
  return AskMaster(port_, "getPid", {}).has_value();
}

bool LocalRosMaster::HasParam(const std::string& key) const {
  const auto has = AskMaster(port_, "hasParam", {key});
  return has && has->getType() == XmlRpc::XmlRpcValue::TypeBoolean && static_cast<bool>(*has);
}

bool LocalRosMaster::WaitForParam(const std::string& key, double timeout_s) const {
  return PollUntil([&] { return HasParam(key); }, timeout_s, std::chrono::milliseconds(50));
}

}  // namespace decant::testing
