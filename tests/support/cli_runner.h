// Runs decant-cli (its path comes from the build as DECANT_CLI_PATH) and captures stdout.
// With DECANT_TEST_CLI_TIMES=FILE in the environment each call appends a line to FILE: its wall
// seconds and its arguments, to find where an integration test spends its time.
#pragma once

#include <sys/wait.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace decant::testing {

struct CliResult {
  int status = -1;
  std::string out;
};

inline CliResult RunCli(const std::string& args) {
  const std::string command = std::string(DECANT_CLI_PATH) + " " + args + " 2>/dev/null";
  const auto start = std::chrono::steady_clock::now();
  CliResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.out.append(buffer.data(), n);
  const int raw = pclose(pipe);
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  if (const char* times = std::getenv("DECANT_TEST_CLI_TIMES")) {
    if (FILE* log = std::fopen(times, "a")) {
      const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
      std::fprintf(log, "%8.2f  %s\n", took.count(), args.c_str());
      std::fclose(log);
    }
  }
  return result;
}

}  // namespace decant::testing
