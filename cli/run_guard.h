// What stops a run from outside the model: a signal (SIGINT, SIGTERM, SIGHUP) or an output
// that can no longer be written.
//
// Design: the signal handler only records the signal in a lock-free atomic; the
// `GuardRecorder`, a Recorder decorator between the engine and the CSV recorder, looks at
// it after every row and event and throws `Interrupted` once that row is complete, so the
// CSV never ends in half a row. It also throws `OutputFailed` as soon as an output reports a
// write error. Neither type derives from std::exception: the engine turns std::exceptions
// into run errors (exit 70), and these must reach the driver as they are (exit 128 + signal,
// 74). A second signal while the first is pending ends the process at once (the default
// action), for a run that is stuck in the solver and reaches no row.
#pragma once

#include <vector>

#include "cli/output_file.h"
#include "runtime/engine.h"

namespace hcc::cli {

struct Interrupted {
  int signal;
};

struct OutputFailed {
  const OutputFile* output;
};

/// Installs the handlers for SIGINT, SIGTERM and SIGHUP (and ignores SIGPIPE, so a closed
/// pipe is a write error with a message, not a silent death); restores them when destroyed.
class SignalGuard {
 public:
  SignalGuard();
  ~SignalGuard();
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;
  /// The signal received, or 0.
  static int pending();
};

class GuardRecorder : public runtime::Recorder {
 public:
  GuardRecorder(runtime::Recorder& inner, std::vector<const OutputFile*> outputs)
      : inner_(inner), outputs_(std::move(outputs)) {}
  void begin(const runtime::Model& m) override;
  void row(double t, const runtime::Model& m, bool left) override;
  void event(double t, const std::string& cause, const std::vector<int>& changed,
             const runtime::Model& m) override;
  void end() override;

 private:
  void check(bool at_row_end) const;
  runtime::Recorder& inner_;
  std::vector<const OutputFile*> outputs_;
};

}  // namespace hcc::cli
