#include "cli/progress.h"

#include <unistd.h>

#include <cstdio>

namespace decant::cli {

ProgressBar::ProgressBar(std::string label, bool quiet)
    : label_(std::move(label)),
      quiet_(quiet),
      tty_(isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {}

void ProgressBar::Update(int done, int total, const std::string& extra) {
  if (quiet_ || total <= 0) return;
  const double fraction = static_cast<double>(done) / total;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = done > 0 ? elapsed * (total - done) / done : 0.0;
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    // With extra text the bar is redrawn at most twice a second, so the loss stays readable.
    const auto now = std::chrono::steady_clock::now();
    if (extra.empty() ? (filled == last_width_ && done != total)
                      : (now - last_draw_ < std::chrono::milliseconds(500) && done != total))
      return;
    last_width_ = filled;
    last_draw_ = now;
    std::fprintf(stderr, "\r%s [%.*s%*s] %d/%d  %.0f s left  %s ", label_.c_str(), filled,
                 "##############################", kWidth - filled, "", done, total, eta,
                 extra.c_str());
  } else {
    const int decile = static_cast<int>(fraction * 10.0);
    if (decile == last_decile_) return;
    last_decile_ = decile;
    std::fprintf(stderr, "%s: %d/%d (%d%%), %.0f s elapsed, %.0f s left  %s\n", label_.c_str(),
                 done, total, decile * 10, elapsed, eta, extra.c_str());
  }
  std::fflush(stderr);
}

void ProgressBar::Finish() {
  if (!quiet_ && tty_) std::fprintf(stderr, "\n");
}

}  // namespace decant::cli
