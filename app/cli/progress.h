// A progress bar on stderr: redrawn in place on a terminal, a line every 10 % otherwise, so that
// stdout stays the single JSON object.
#pragma once

#include <chrono>
#include <string>

namespace decant::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label, bool quiet = false);
  // `extra` (optional) follows the counts: a loss, a rate.
  void Update(int done, int total, const std::string& extra = {});
  void Finish();

 private:
  std::string label_;
  bool quiet_;
  bool tty_;
  int last_decile_ = -1;
  int last_width_ = -1;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace decant::cli
