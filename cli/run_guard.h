// What stops a run from outside the model: a signal (SIGINT, SIGTERM, SIGHUP) or an output
// that can no longer be written.
//
// Design: the signal handler only records the signal in a lock-free atomic; the
// `GuardRecorder`, a Recorder decorator between the engine and the CSV recorder, looks at
// it after every row and event and throws `Interrupted` once that row is complete, so the
// CSV never ends in half a row. Between rows, the engine polls the same flag inside long
// work (EngineOptions::interrupt_signal; an instant's fixed point and defaults' search, the
// structure rounds and components of its reals, every IDA residual evaluation, every mode
// compiled) and throws `Interrupted` there; no row is being written then, so the CSV ends
// in the last whole row (for an instant cut short, its left-limit row). It also throws
// `OutputFailed` as soon as an output reports a write error. Neither type derives from
// std::exception: the engine turns std::exceptions into run errors (exit 70), and these must reach
// the driver as they are (exit 128 + signal, 74). A second signal while the first is pending ends
// the process at once (the default action), for a run stuck in work that does not poll (one long
// Newton solve of a block, a symbolic step of a mode's compilation).
#pragma once

#include <vector>

#include "cli/output_file.h"
#include "runtime/engine.h"

namespace hcc::cli {

/// The engine's own (runtime/engine.h): the engine throws it too, from inside a long instant
/// or interval, when `SignalGuard::pending` (its EngineOptions::interrupt_signal) reports
/// a signal.
using Interrupted = runtime::Interrupted;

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
