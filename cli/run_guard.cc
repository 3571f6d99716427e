#include "cli/run_guard.h"

#include <signal.h>

#include <atomic>

namespace hcc::cli {

namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal flag must be lock-free");

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};
struct sigaction g_old[3];
struct sigaction g_old_pipe;

extern "C" void on_signal(int sig) {
  int expected = 0;
  if (!g_signal.compare_exchange_strong(expected, sig)) {
    // The second one: the run did not reach a row since the first; end now.
    ::signal(sig, SIG_DFL);
    ::raise(sig);
  }
}

}  // namespace

SignalGuard::SignalGuard() {
  g_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &sa, &g_old[i]);
  struct sigaction ign {};
  ign.sa_handler = SIG_IGN;
  sigemptyset(&ign.sa_mask);
  sigaction(SIGPIPE, &ign, &g_old_pipe);
}

SignalGuard::~SignalGuard() {
  for (int i = 0; i < 3; ++i) sigaction(kSignals[i], &g_old[i], nullptr);
  sigaction(SIGPIPE, &g_old_pipe, nullptr);
}

int SignalGuard::pending() { return g_signal.load(); }

void GuardRecorder::check(bool at_row_end) const {
  for (const auto* o : outputs_) {
    if (o->failed()) throw OutputFailed{o};
  }
  // Not between the two rows of a point phase: the CSV ends in a complete state.
  if (!at_row_end) return;
  if (int sig = SignalGuard::pending()) throw Interrupted{sig};
}

void GuardRecorder::begin(const runtime::Model& m) {
  inner_.begin(m);
  check(true);
}

void GuardRecorder::row(double t, const runtime::Model& m, bool left) {
  inner_.row(t, m, left);
  check(!left);
}

void GuardRecorder::event(double t, const std::string& cause, const std::vector<int>& changed,
                          const runtime::Model& m) {
  inner_.event(t, cause, changed, m);
  check(false);
}

void GuardRecorder::end() {
  inner_.end();
  check(false);
}

}  // namespace hcc::cli
