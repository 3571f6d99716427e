// The scheduler: alternating point phases and interval phases (docs/semantics.md).
//
// A point phase runs the agents due at an instant (initial ones, expired waits, fired
// watchers, the bodies of always/hence), solves the told equations (BLT order, Newton on
// coupled blocks; continuous and discrete variables keep their left limit unless the
// instant's equations need them), and fires asks and defaults until a fixed point. An
// interval phase takes the equations under always/hence whose guards hold on the right
// limit, integrates them with IDA, and stops at the first root of a guard, at a wait's
// exact time (a stop time), or at the end. Each mode's DAE is compiled once and cached by
// the text of its equations. Everything computed is passed to the Recorder as it comes,
// so a failed run keeps its output up to the failure.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "runtime/model.h"
#include "runtime/native_registry.h"

namespace hcc::runtime {

/// Receives the run's output (CSV rows, events) as it is computed.
class Recorder {
 public:
  virtual ~Recorder() = default;
  /// Called once before the first row, with every recordable variable.
  virtual void begin(const Model& model) = 0;
  /// A row at time t. `left_limit` marks the first of the two rows at a point phase.
  virtual void row(double t, const Model& model, bool left_limit) = 0;
  /// A point phase: what caused it and which variables changed.
  virtual void event(double t, const std::string& cause, const std::vector<int>& changed,
                     const Model& model) = 0;
  virtual void end() {}
};

/// A run stopped from outside (EngineOptions::interrupt_signal reported a signal). Not a
/// std::exception on purpose: the engine turns those into run errors, and this one must
/// reach the driver as it is (exit 128 + signal).
struct Interrupted {
  int signal;
};

struct EngineOptions {
  double t_end = 10.0;
  double dt = 0.1;  // output step (dense output)
  double rtol = 1e-6;
  double atol = 1e-8;
  /// Zeno guard: this many point phases in a row, each within `zeno_window` seconds of the
  /// previous one, stop the run.
  int zeno_points = 50;
  double zeno_window = 1e-8;
  /// Zeno guard for accumulating events: a guard whose firings come at geometrically
  /// shrinking gaps stops the run once a gap is below this (s, relative to max(1, t)) and
  /// the accumulation point comes before the end.
  double zeno_gap = 1e-6;
  /// A testing aid: 0 runs agents in the order of the text; any other value runs the
  /// initial agents of the objects, and the items of every block, in a permutation drawn
  /// from this seed (the same every run). A model's result must not depend on it.
  std::uint64_t agent_order_seed = 0;
  /// Polled at bounded intervals inside long work (every pass of an instant's fixed point,
  /// every replay of the defaults' search, every structure round of the instant's reals,
  /// every Newton iteration of a point solver, every IDA residual evaluation, every mode
  /// compiled, every forall item expanded): returns a signal number to stop the run with
  /// `Interrupted`, or 0. Null: never interrupted. It must be cheap (an atomic load).
  int (*interrupt_signal)() = nullptr;
};

struct EngineStats {
  long point_phases = 0;
  long intervals = 0;
  long modes_compiled = 0;
  // The mode cache (kMaxCachedModes): the most modes held at once, and the modes evicted.
  long modes_live_peak = 0;
  long modes_evicted = 0;
  // The point-system cache (kMaxCachedPointSolvers): point solvers (solver::PointSolver)
  // built, one per independent component of an instant's equations not met before, the
  // most held at once, and the evicted ones.
  long point_solvers_built = 0;
  long point_solvers_live_peak = 0;
  long point_solvers_evicted = 0;
  long ida_steps = 0;
  long residual_evals = 0;
  // IDA (re)initialisations (IDAInit, IDAReInit) at the start of an interval, and the
  // intervals that went on from where IDA stood instead (an event that left the mode, its
  // parameters and the continuous state as they were).
  long ida_inits = 0;
  long ida_resumed = 0;
  // Interval starts tried again with the algebraic rates of the mode's equations after
  // IDA's first step failed on the rates the algebraic unknowns had (interval_phase).
  long ida_start_retries = 0;
  long instant_attempts = 0;  // replays of instants while searching the defaults' choices
  // The model's variables at the end (slots, with those of `new` locals), the `new` locals
  // made, and how many of them took over the slot of a dead one (docs/semantics.md).
  long variables = 0;
  long locals_made = 0;
  long locals_reused = 0;
  // Persistent agents (always, hence) at an instant, and the most of them asleep at once
  // (docs/semantics.md, "Dormant agents").
  long persistent_peak = 0;
  long asleep_peak = 0;
  // Index reduction: one line per reduced mode compiled (the equations differentiated and
  // the states chosen), and how often the states were chosen afresh during the run.
  std::vector<std::string> reductions;
  long reselections = 0;
  // The initial point (docs/semantics.md, "Initial values"): what became of each guess, and
  // for an index-reduced first mode the fixed values, degrees of freedom and guesses used.
  std::vector<std::string> initial_values;
};

/// A `wait` still pending when the run reached its end time: what it would have run, and
/// when. `where` is the script line behind it: the outermost method call that led to the
/// wait (a command whose library method waits, e.g. for a BaseDelay), else the wait's body.
struct PendingWait {
  double time = 0.0;
  lang::SourceRange where;
};

class Engine {
 public:
  Engine(Model& model, const NativeRegistry& natives, EngineOptions options, Recorder& recorder,
         std::ostream& print_out);
  ~Engine();
  /// Runs from t = 0 to options.t_end. Throws RunError (with a location when it has one).
  void run();
  const EngineStats& stats() const;
  /// After a run that reached its end time: the waits still pending (their scopes alive),
  /// in time order, each script line once (its earliest time).
  std::vector<PendingWait> pending_waits() const;
  /// The simulation time reached (the failure time after a RunError).
  double time() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  // The unit tests of the engine's parts (tests/unit/runtime/impl_util.h) reach Impl
  // through this; nothing else does.
  friend struct EngineTestAccess;
};

}  // namespace hcc::runtime
