// The independent reference: an exact simulator of the oracle's model class
// (model.h), written from docs/semantics.md and docs/language.md, sharing no code with
// the engine.
//
// It interprets the syntax tree directly. An instant runs the due agents, then fires
// asks, watchers and (one at a time) defaults to a fixed point; an interval takes the
// persistent agents' branches judged on the right limit, moves every state linearly, and
// ends at the first root of a linear guard (found in closed form), the next wait, or the
// end. A model outside the well-posed part of the class (two equations for one variable
// at an instant, a guard exactly on its boundary by coincidence, events closer than
// kNearEvents without being simultaneous, an instant whose result depends on the order
// in which its asks and watchers fire, ...) is *rejected* with a reason: the
// generator then draws another model. Rejection never depends on the engine.
#pragma once

#include <string>
#include <vector>

#include "tests/oracle/model.h"

namespace hcc::oracle {

struct RefOptions {
  /// A watcher (when, every, watching) whose guard becomes true right after an instant
  /// (false at the instant, true on the right limit) fires at a second instant at the
  /// same time. Off: such models are rejected.
  bool edge_after = false;
  /// A wait and a root at the same time form one instant. Off: such models are rejected.
  bool simultaneous = false;
  /// A guard over states exactly on its boundary at an instant without being the root
  /// that caused it (a reset onto it, a held state sitting on it) is judged exactly
  /// (`x >= 1` true at x = 1). Off: such models are rejected.
  bool exact_boundary = false;
  /// At an instant caused by the root of a guard, an equation changes a variable the
  /// guard reads (a sawtooth, a watcher resetting its own guard's variable): the guard is
  /// then judged on the new value. Off: such models are rejected.
  bool reset_at_root = false;
  /// Defaults fired in one order end in a paradox, in the other not: the instant is the
  /// paradox-free one (HCC's backtracking; the reference tries first-to-last and
  /// last-to-first only). Off: a paradox in either order rejects the model.
  bool default_search = false;
};

struct Row {
  double t = 0.0;
  std::vector<double> values;  // in `columns` order
};

struct Trajectory {
  std::vector<std::string> columns;  // dotted paths, objects in declaration order
  std::vector<Row> rows;             // CSV rows: grid steps and two per point phase
  std::vector<std::string> prints;   // print output, one line each
};

struct RefResult {
  bool accepted = false;
  std::string reject_reason;
  Trajectory traj;
};

/// Events closer than this (s) but not at the same time make a model ambiguous
/// numerically (the engine finds roots to ~1e-12 s): rejected.
constexpr double kNearEvents = 1e-6;

RefResult simulate(const Model& m, const RefOptions& opt);

}  // namespace hcc::oracle
