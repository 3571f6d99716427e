// A Recorder decorator that draws a progress bar on stderr while a run goes on: only when
// stderr is a terminal and the run has taken more than a second, redrawn at most five
// times a second, erased at the end. Everything is forwarded unchanged.
#pragma once

#include <chrono>

#include "runtime/engine.h"

namespace hcc::cli {

class ProgressRecorder : public runtime::Recorder {
 public:
  ProgressRecorder(runtime::Recorder& inner, double t_end);
  void begin(const runtime::Model& m) override { inner_.begin(m); }
  void row(double t, const runtime::Model& m, bool left) override;
  void event(double t, const std::string& cause, const std::vector<int>& changed,
             const runtime::Model& m) override {
    inner_.event(t, cause, changed, m);
  }
  void end() override;
  /// Erases the bar if it is drawn (also when the run stopped by an exception).
  void clear_bar();

 private:
  runtime::Recorder& inner_;
  double t_end_;
  bool tty_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace hcc::cli
