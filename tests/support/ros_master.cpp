#include "support/ros_master.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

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
  roscore_.reset();
  up_ = false;
}

bool LocalRosMaster::Start() {
  roscore_.emplace("exec roscore -p " + std::to_string(port_) + " >> " +
                   (dir_ / "roscore.log").string() + " 2>&1");
  for (int i = 0; i < 100 && !up_; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    up_ = std::system("rosparam list > /dev/null 2>&1") == 0;
  }
  return up_;
}

}  // namespace decant::testing
