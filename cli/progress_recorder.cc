#include "cli/progress_recorder.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace hcc::cli {

ProgressRecorder::ProgressRecorder(runtime::Recorder& inner, double t_end)
    : inner_(inner), t_end_(t_end), tty_(isatty(STDERR_FILENO) == 1) {
  start_ = last_ = std::chrono::steady_clock::now();
}

void ProgressRecorder::row(double t, const runtime::Model& m, bool left) {
  inner_.row(t, m, left);
  if (!tty_) return;
  auto now = std::chrono::steady_clock::now();
  if (now - start_ < std::chrono::seconds(1) || now - last_ < std::chrono::milliseconds(200)) {
    return;
  }
  last_ = now;
  double frac = t_end_ > 0 ? std::min(1.0, std::max(0.0, t / t_end_)) : 1.0;
  constexpr int kWidth = 40;
  int full = static_cast<int>(frac * kWidth);
  std::string bar(static_cast<size_t>(full), '#');
  bar.resize(kWidth, '.');
  std::fputs(
      fmt::format("\r[{}] {:5.1f}%  t = {:.6g} / {:.6g}", bar, 100 * frac, t, t_end_).c_str(),
      stderr);
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressRecorder::end() {
  inner_.end();
  clear_bar();
}

void ProgressRecorder::clear_bar() {
  if (drawn_) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    drawn_ = false;
  }
}

}  // namespace hcc::cli
