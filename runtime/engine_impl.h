// The engine's internals, shared by the files that implement it (not used outside
// runtime/): the agents' bookkeeping (scopes, jobs, watchers, asks, tells, calls), the
// engine's named limits, and `struct Engine::Impl` with its state and its member
// functions, defined in engine.cc (the run), agents.cc, instant_solver.cc,
// point_phase.cc, events.cc and interval_runner.cc.
#pragma once

#include "runtime/engine.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <random>
#include <set>
#include <span>
#include <tuple>
#include <unordered_map>

#include "runtime/evaluator.h"
#include "solver/ida_solver.h"
#include "solver/index_check.h"
#include "solver/index_reduction.h"
#include "solver/point_solver.h"
#include "solver/structure.h"

namespace hcc::runtime {

using lang::BinaryOp;
using lang::Expr;
using lang::ExprKind;
using lang::Node;
using lang::NodeKind;

// A `do ... watching` scope: once aborted, everything started inside it stops.
struct Scope {
  bool aborted = false;
  std::shared_ptr<Scope> parent;
  bool alive() const {
    for (const Scope* s = this; s != nullptr; s = s->parent.get()) {
      if (s->aborted) return false;
    }
    return true;
  }
};
using ScopePtr = std::shared_ptr<Scope>;

inline bool alive(const ScopePtr& s) { return !s || s->alive(); }

struct Job {
  const Node* node = nullptr;
  EnvPtr env;
  ScopePtr scope;
};

// A conjunct of a guard that can keep a persistent agent asleep (dormant.cc): it reads
// only discrete variables and constants, so it changes only when a discrete variable it
// reads changes value, which happens only at an instant's solve.
struct Witness {
  enum Kind {
    kFalse,   // a constant bool (`drive`, a bool parameter): never changes
    kBool,    // a discrete bool variable, or its negation
    kCompare  // a discrete int or bool variable compared with a constant (`probe == CmdID`)
  } kind = kFalse;
  int var = -1;
  bool negated = false;  // kBool: `!b`
  lang::BinaryOp op{};   // kCompare: var op k
  double k = 0.0;        // kCompare: an integer
};

// Whether a persistent agent can sleep (dormant.cc): it is one ask without a default, or
// a block of them, and each ask's guard has witness candidates among its top-level
// conjuncts (`&&`).
struct Dormancy {
  bool possible = false;
  std::vector<std::vector<Witness>> asks;  // per ask, its candidates
  // Every variable its guards read and its bodies may tell (Reach joins them while it
  // sleeps); reach_known false when that cannot be known.
  std::vector<int> reach;
  bool reach_known = true;
  // Each ask's body and what it may tell (pending_tells counts them while the agent
  // sleeps and a pending body could change a witness).
  std::vector<std::pair<const Node*, std::vector<int>>> tells;
  bool tells_known = true;
  // Its guards' atoms that read something not discrete: an interval still watches them
  // while the agent sleeps (the others are constant through the interval).
  std::vector<const Expr*> live_atoms;
};

// What wakes a dormant agent: `var` taking the value k (equal), or any change of `var`.
struct WakeKey {
  int var = -1;
  bool equal = false;
  double k = 0.0;
};

struct Persistent {
  Job job;
  // The instant (EngineStats::point_phases) that started it: it runs at every later instant,
  // including later instants at the same time, and in every interval after it.
  long since = 0;
  long id = 0;  // increasing in the order made: `persistent` is sorted by it
  std::shared_ptr<const Dormancy> dormancy;  // made on its first check
  // Asleep (docs/semantics.md, "Dormant agents"): each of its asks has a witness that is
  // false, so none can fire at this instant or in the interval after it; the agent is not
  // run until one of `wake` says a witness may have changed.
  bool dormant = false;
  std::vector<WakeKey> wake;
};

struct Watcher {
  enum Kind { kWhen, kEvery, kWatching } kind;
  const Expr* cond;
  EnvPtr env;
  ScopePtr scope;    // the watcher itself dies with this scope
  const Node* body;  // kWhen, kEvery
  ScopePtr target;   // kWatching: the scope to abort
  bool done = false;
  bool last = false;  // kEvery: the condition's value on the right limit of the last instant
  bool fired_now = false;
  // The condition is false at the instant but true on its right limit (an edge right after
  // the instant): the watcher fires at an instant of its own at the same time.
  bool pending = false;
  bool at_instant = false;  // the condition's value at the end of the last instant
  // At the interval's start, an atom of the condition sits on its boundary and does not
  // move at first order: the probe of the interval decides it (probe_higher_order_edges).
  bool flat_at_start = false;
};

struct Ask {
  const Node* node;  // kIf (then, else?) or kUnless (else only)
  EnvPtr env;
  ScopePtr scope;
  bool fired = false;
  bool default_fired = false;
  bool skipped = false;  // the search assumed its guard holds at quiescence
};

struct Equation {
  const Expr* expr;  // a kEq binary, or an initial value (then `init_var` >= 0)
  EnvPtr env;
  lang::SourceRange range;
  int init_var = -1;
};

struct BoolTell {
  int var;
  const Expr* value;  // null: true
  bool negate = false;
  EnvPtr env;
  lang::SourceRange range;
  bool initial = false;  // a declared initial value: the weakest tell, any other one wins
  // Whether the value reads no real (a constant, other bools, prev): known before the
  // instant's reals are solved. -1 until told_bool_values first asks.
  signed char before_reals = -1;
};

struct Call {
  const Expr* expr;
  EnvPtr env;
  ScopePtr scope;
  const Node* node;  // the tell that made it (what it may tell: body_tells)
  bool done = false;
  // Fired since the instant's last solve: what its body told is not in the values yet.
  bool unsolved = false;
};

inline std::string where(const lang::SourceRange& r) {
  return r.valid() ? fmt::format("line {}:{}", r.begin.line, r.begin.column) : "?";
}

// Notes after a run error: enough to locate it, not a listing of the whole model.
constexpr size_t kMaxNotes = 8;
// Method calls at one instant: a fleet of a hundred rovers takes a few hundred; past this a
// method calls itself without letting time pass (`method go() { go() }`).
constexpr long kMaxCallsPerInstant = 100000;
// Restarts at a discontinuity without time advancing before the run stops (a sliding mode).
constexpr int kMaxSwitchRestarts = 50;
// Restarts of one interval's start for values its consistent start moved (interval_phase):
// one per link of a chain of switches through algebraic variables; past this many the
// values do not settle.
constexpr int kMaxConsistencyRestarts = 1000;
// Rounds to settle the plain bools, and the watchers, at the start of an interval.
constexpr int kMaxSettleRounds = 20;
// Rounds of the real equations and the bool tells at one instant (solve_instant): each
// round changes at least one bool, so a model with fewer bools settles well before.
constexpr int kMaxBoolRounds = 50;
// Rebuilds of an instant's real system while freeing held variables or setting equations
// aside (solve_reals): each round frees a variable or drops an equation, so the number of
// variables plus equations bounds it; this is a guard against a policy that cycles.
constexpr int kMaxStructureRounds = 10000;
// Passes of an instant's fixed point (point_phase): each makes progress (a call, an ask,
// a watcher); the call limit above stops runaway methods first.
constexpr long kMaxFixedPointPasses = 100000;
// The search over the defaults of one instant (point_phase) stops after this many attempts:
// each is a full replay of the instant, and independent defaults need one attempt in all.
constexpr int kMaxDefaultAttempts = 64;
// Two times closer than this (relative to max(1, |t|)) are one: an output time that close to
// an instant is that instant's row (IDA cannot step a distance of a few ulps anyway).
constexpr double kSameTime = 1e-12;
// A constraint on the states at an instant (x^2 + y^2 = L^2 with x, y given) holds when its
// residual is within kConstraintTolerance relative to the states' values (initial values a
// model states satisfy it to a few ulps), or within kConstraintRtolFactor * rtol when the
// last interval kept it (the reduced system keeps it to about IDA's relative tolerance).
constexpr double kConstraintTolerance = 1e-9;
// A root's atom taken again on the instant's exact values (solve_instant) differs from the
// integrator's interpolated value at the root by its integration error, about
// rtol * |g's terms| + atol (measured: 5e-9 for sin(t) = 0.5 at rtol 1e-6): within this
// many times that, it is still at its root; beyond, it was changed (a reset due then).
constexpr double kRootRefreshFactor = 1.0;
// An atom that reads a rate given by an equation (x' = sin(t), x' no state) takes it from
// IDA's interpolated derivative, whose error is that of the values divided by the step
// (BDF: h^q against h^(q+1)): 4.3e-6 at a step of 0.05 where the values' is 1e-6. Its
// tolerance counts the rated variables (x) in the terms and is divided by IDA's step at
// the root, when below 1 (rated_magnitude, instant_solver.cc): taken for a change, the
// root's guard was judged on its value, lost, and fired at the crossing back.
constexpr double kConstraintRtolFactor = 10.0;
// A reduced mode checks whether its states should be chosen afresh every this many of
// IDA's current steps (docs/index_reduction.md): the conditioning of a choice changes with
// the solution, which moves little in a few steps, and a check costs a small QR. With the
// error test over the states only the steps are longer, and 8 let the pendulum at rtol
// 1e-6 swing onto a singular choice between two checks.
constexpr double kReselectCheckSteps = 4.0;
// Before IDA's first step its step size is unknown; IDA's first step is at most this part
// of the way to the time it is asked for (its initial-step rule, h0 <= 0.001 |tout - t0|),
// so the first check comes after kReselectCheckSteps such steps. A quarter of the way to
// the output row (as before) let the pendulum over --until 1000 (rows 10 s apart) swing
// from y as its state through the bottom before the first check (IDA_TOO_MUCH_WORK).
constexpr double kIdaFirstStepFraction = 0.001;
// The runtime re-selects when the current choice's growth factor exceeds this multiple of
// a fresh choice's (solver::kReselectGrowth is 4): a pendulum with growth near 4 (|x| =
// |y| / 4 with x'' the dummy) lost energy visibly (1e-5 J/kg in 5 ms at rtol 1e-9) before
// the switch; 2 switches at |x| = |y| / 2, which costs no more restarts.
constexpr double kRuntimeReselectGrowth = 2.0;
// An interval goes on without IDAReInit (interval_phase) only when the point phase left
// the algebraic unknowns within this fraction of IDA's error weight (rtol |v| + atol) of
// IDA's own: far above the rounding differences of an instant that changed nothing (1e-8
// of the weight on Robertson's y3), well below what IDA's error test accepts, so a value
// the instant really changed restarts IDA.
constexpr double kResumeTolerance = 0.1;
// A mode's residuals at the interval's start within this are consistent: no IDACalcIC
// (interval_phase). Rounding of the point phase's solve leaves
// 1e-12 or less on the models of the tests; a mode that differs from the point's (a bool
// no longer told, a switch on another branch) leaves far more.
constexpr double kConsistentResidual = 1e-9;
// A reduced mode keeps the compiled systems of at most this many selections besides the
// current one (the oldest goes first): a mechanism meets a few choices of states again and
// again, and each costs its tapes' memory.
constexpr size_t kMaxCompiledSelections = 8;
// Compiled modes kept for reuse (mode_for), the least recently used evicted beyond: a mode
// holds its expression pool, tapes and IDA memory (about 0.3 MB for a Marsokhod), and a run
// that meets new modes without end (a command's fresh locals, a terrain's grid cells) must
// not grow with its length. A model that cycles through more modes than this recompiles
// the one it meets again: the same system for an index-1 mode; a reduced mode chooses its
// states afresh (docs/index_reduction.md).
constexpr size_t kMaxCachedModes = 64;

// The one eviction of the engine's bounded caches (modes, point solvers, point plans):
// erases the least recently used entries (`last_used(entry)`, a use counter) until at most
// bound - 1 - bound / 8 remain, calling `before_erase(entry)` first; returns how many it erased.
template <class Map, class LastUsed, class BeforeErase>
long evict_least_recent(Map& cache, size_t bound, LastUsed last_used, BeforeErase before_erase) {
  if (cache.empty() || cache.size() < bound) return 0;
  // The uses are distinct counters: the smallest go, found in one selection (an instant of
  // a 10,000-mass chain has 20,000 components, and erasing them one scan each took a
  // minute). Down to 7/8 of the bound, not to one below it: a full cache that takes one
  // new entry per call (a rover's commands, each with new variables) then pays this scan
  // once per bound/8 entries, not once per entry.
  const size_t keep = bound == 0 ? 0 : bound - 1 - bound / 8;
  const size_t excess = cache.size() - keep;
  std::vector<long> uses;
  uses.reserve(cache.size());
  for (const auto& e : cache) uses.push_back(last_used(e));
  std::nth_element(uses.begin(), uses.begin() + static_cast<std::ptrdiff_t>(excess - 1),
                   uses.end());
  const long cutoff = uses[excess - 1];
  long erased = 0;
  for (auto it = cache.begin(); it != cache.end();) {
    if (last_used(*it) <= cutoff) {
      before_erase(*it);
      it = cache.erase(it);
      ++erased;
    } else {
      ++it;
    }
  }
  return erased;
}
// Compiled point systems kept for reuse (solve_reals), the least recently used evicted
// beyond, for the same reason: the whole instant's plans and the independent components'
// solvers (solver::PointSolver) each count against it. Components are cached modulo
// renaming, so a fleet shares them: ten Marsokhods on long routes hold about 100.
constexpr size_t kMaxCachedPointSolvers = 512;
// Components analysed (component_cache), the least recently used dropped beyond: an entry
// is a component's slots and renamed residual ids (a rover's part of an instant: a few
// hundred ints); a hundred rovers on long routes meet a few thousand distinct ones.
constexpr size_t kMaxCachedComponents = 4096;
// Point-pool expressions whose slots are cached (point_vars), all dropped beyond: an instant
// of a hundred rovers has about 10,000 equations; an entry is a few slots (under 100
// bytes), so this is about 3 MB at most.
constexpr size_t kMaxCachedIncidences = size_t{1} << 15;
// The least base of the point pool's derivative slots (Engine::Impl::deriv_base): a small
// model's slots stay below 2 * 1024; a larger one doubles it as it grows.
constexpr size_t kMinDerivativeBase = 1024;
// The root filter (interval_phase, with root_filter.h) uses on_boundary and kCatchUpTime
// (evaluator.h): a root of an atom that started on its boundary, within kCatchUpTime of the
// start, is its value catching up with its right limit, not an event.

// Disjoint sets of 0 .. n-1 (union-find with path halving), growing as larger elements are
// asked for: the independent components of an instant (point_plan, over its equations)
// and what a firing reaches (point_phase's Reach, over the variables).
struct DisjointSets {
  std::vector<int> parent;
  int find(int v) {
    if (static_cast<size_t>(v) >= parent.size()) {
      size_t old = parent.size();
      parent.resize(static_cast<size_t>(v) + 1);
      for (size_t k = old; k < parent.size(); ++k) parent[k] = static_cast<int>(k);
    }
    while (parent[static_cast<size_t>(v)] != v) {
      parent[static_cast<size_t>(v)] = parent[static_cast<size_t>(parent[static_cast<size_t>(v)])];
      v = parent[static_cast<size_t>(v)];
    }
    return v;
  }
  // Joins the sets of a and b; the smaller root becomes the root of both.
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
  }
};

// Hash of a cache key made of ints (point_key and the like): FNV-1a over the values. The
// caches used std::map before, whose comparisons walk the long common prefixes that the
// keys of successive instants share (the same first equations), many times per look-up.
struct VectorHash {
  size_t operator()(const std::vector<int>& v) const noexcept {
    size_t h = 0xcbf29ce484222325ULL ^ v.size();
    for (int x : v) h = (h ^ static_cast<size_t>(static_cast<unsigned>(x))) * 0x100000001b3ULL;
    return h;
  }
};

struct Engine::Impl {
  Model& model;
  const NativeRegistry& natives;
  EngineOptions opt;
  Recorder& rec;
  std::ostream& out;
  EngineStats stats;
  double t = 0.0;

  std::vector<Persistent> persistent;
  std::vector<Watcher> watchers;
  std::multimap<double, Job> timers;
  std::map<Atom, RootAtom> zero_atoms;  // the roots that caused the current point
  double root_step = 0.0;               // IDA's step size at the last root (kRootRefreshFactor)
  // How far a root's atom on the instant's exact values may be from its value at the root
  // and still be at its root (kRootRefreshFactor).
  double root_refresh_tolerance(const Atom& a, double lhs, double rhs);
  bool root_values_to_refresh = false;  // their g is taken again after the first solve
  // The roots of the last instant, for its right limit (guard_right; cleared when the
  // interval is integrated).
  std::map<Atom, RootAtom> right_roots;
  std::vector<lang::SourceRange> recent_guards;
  long local_counter = 0;

  // The point-phase expression pool: Var(i) is variable i, Var(deriv_base() + i) its
  // derivative. The base is a power of two at least nvars() (and kMinDerivativeBase),
  // raised only when the model outgrows it: with Var(n + i), used before, each command's
  // fresh variables moved every derivative's slot, so every instant interned its whole
  // system again (the pool grew by about 75 KB a command of a rover on patrol).
  solver::ExprPool point_pool;
  size_t derivative_base = 0;
  size_t deriv_base() {
    while (derivative_base < nvars())
      derivative_base = std::max(kMinDerivativeBase, 2 * derivative_base);
    return derivative_base;
  }
  // An instant's equations split into independent components (no unknown in common: ten
  // rovers are ten components, or more), each solved by its own PointSolver, cached by its
  // own equations and unknowns (point_key), so that an instant that changes one rover's
  // equations builds a solver for that part only. Blocks are solved in BLT order within
  // each component, as the whole system's solver would (its blocks are the components').
  struct PointPlan {
    struct Part {
      std::shared_ptr<solver::PointSolver> solver;
      std::vector<int> equations;  // positions in the residuals the plan was made for
      // The point-pool slot of each of the solver's own slots: the component's unknowns
      // first (solved), then the other slots it reads. The solver works on the component
      // renamed into these slots, so components equal up to their variables (another
      // rover's, or after fresh variables moved the derivatives' slots) share one.
      std::vector<int> slots;
      size_t unknowns = 0;
    };
    std::vector<Part> parts;
    long last_used = 0;
  };
  struct CachedPointSolver {
    std::shared_ptr<solver::PointSolver> solver;
    long last_used = 0;
  };
  // By point_key of the whole system, and of a component.
  std::unordered_map<std::vector<int>, PointPlan, VectorHash> point_plans;
  std::unordered_map<std::vector<int>, CachedPointSolver, VectorHash> point_cache;
  long point_uses = 0;
  /// The plan for `res` in the unknowns `unk` (slots of the point pool), from the cache or
  /// made; null when the system is not well-determined, with its Dulmage-Mendelsohn parts
  /// (positions in res and unk, ascending, as solver::analyze_structure of the whole
  /// system gives them) in `*parts`.
  PointPlan* point_plan(const std::vector<solver::ExprId>& res, const std::vector<int>& unk,
                        solver::StructureResult* parts);
  /// One independent component as an instant's rounds meet it again and again (the same
  /// residuals and unknowns each time another part of the instant changes): its parts when
  /// not well-determined; when it is, its slots, renamed residuals and solver key, filled
  /// when a plan is first made with it (rename_component).
  struct ComponentEntry {
    bool well_determined = true;
    std::vector<int> slots;  // as PointPlan::Part::slots
    std::vector<solver::ExprId> renamed;
    std::vector<int> solver_key;    // point_cache's key of the renamed component
    solver::StructureResult parts;  // the Dulmage-Mendelsohn parts, local positions
    long last_used = 0;
  };
  /// By the component's residual ids, -1, its unknowns' slots (global, not renamed).
  std::unordered_map<std::vector<int>, ComponentEntry, VectorHash> component_cache;
  ComponentEntry analyse_component(const std::vector<solver::ExprId>& res,
                                   const std::vector<int>& members, const std::vector<int>& unk);
  // Fills a well-determined entry's slots, renamed residuals and solver key.
  void rename_component(ComponentEntry& entry, const std::vector<solver::ExprId>& res,
                        const std::vector<int>& members, const std::vector<int>& unk);
  std::vector<int> slot_position;  // point_plan's scratch: slot -> position in unk, or -1
  /// Solves with a plan, component by component; on failure the result's equations are
  /// positions in the plan's residuals.
  static solver::PointSolveResult solve_plan(const PointPlan& plan, double* y, const double* yp,
                                             const double* params, double t);
  /// The Var slots a point-pool expression reads (solver::incidence), cached by node: an
  /// instant's equations are analysed again each time the instant grows.
  const std::vector<int>& point_vars(solver::ExprId r);
  std::unordered_map<int, std::vector<int>> point_vars_cache;
  /// point_cache's key: the residuals' node ids, -1, the unknowns' slots.
  static std::vector<int> point_key(const std::vector<solver::ExprId>& res,
                                    const std::vector<int>& unk) {
    std::vector<int> key;
    key.reserve(res.size() + 1 + unk.size());
    for (auto r : res) key.push_back(r.index);
    key.push_back(-1);
    key.insert(key.end(), unk.begin(), unk.end());
    return key;
  }
  struct Decision {
    std::vector<int> kept;  // positions of the equations kept
    std::set<int> unknown;
  };
  std::unordered_map<std::vector<int>, Decision, VectorHash> decisions;

  struct Mode {
    std::unique_ptr<solver::ExprPool> pool;
    std::unique_ptr<solver::IntervalSolver> ida;
    std::vector<int> unknowns;  // model variable of each DAE unknown
    std::vector<int> params;    // model variable of each parameter slot
    std::vector<Atom> atoms;    // root function k is atom k
    std::vector<EnvPtr> envs;   // the environments of the atoms, kept alive
    std::vector<solver::ExprId> residuals;
    size_t switches = 0;  // root functions atoms.size() .. + switches: discontinuities
    std::vector<solver::ExprId> switch_roots;
    std::vector<int> switch_sides;  // the side of each switching function its branch holds on
    // The variables holding derivatives whose links Der(x) = x' follow the model's
    // equations in `residuals` (mode_for).
    std::vector<int> links;
    // A mode of index 2 or more (docs/index_reduction.md): `reduction` of the model's
    // equations and links over the input slots 0 .. inputs-1, the dummy derivatives
    // `selection` chose at the last (re-)selection and the index-1 system `reduced` that
    // `ida` integrates. Input slot k is still unknowns[k]; the slots from `inputs` on are
    // the reduction's (higher derivatives, dummies), kReducedSlot in `unknowns`. Null for
    // an index-1 mode.
    std::unique_ptr<solver::IndexReduction> reduction;
    solver::DummySelection selection;
    solver::ReducedDae reduced;
    // The selection `reduced` and `ida` were built for, and the systems of the selections
    // used before (a pendulum alternates between two): a re-selection back to one of them
    // takes its compiled solver instead of compiling the tapes again (build_reduced).
    struct CompiledSelection {
      solver::DummySelection selection;
      solver::ReducedDae reduced;
      std::vector<solver::ExprId> residuals;
      std::vector<solver::ExprId> switch_roots;
      std::unique_ptr<solver::IntervalSolver> ida;
    };
    solver::DummySelection built;
    std::vector<CompiledSelection> compiled;
    size_t inputs = 0;
    std::vector<solver::ExprId> input_roots;  // every root function, over the input slots
    solver::IdaOptions io;
    // The working values at the last step (time values_t), for what the model's values do
    // not hold (derivatives above the first) when the mode restarts at that time.
    std::vector<double> values;
    double values_t = std::numeric_limits<double>::quiet_NaN();
    // Going on without IDAReInit (interval_phase): `resumable` when the last interval on
    // this mode ended normally, at IDA's own (t, y, y'), with these parameter values; and
    // IDA's counters already added to EngineStats since its last (re)initialisation.
    bool resumable = false;
    std::vector<double> resume_params;
    long steps_counted = 0, residual_evals_counted = 0;
    long last_used = 0;  // mode_uses when mode_for last returned it (the cache's LRU order)
  };
  // In Mode::unknowns: a slot the index reduction added (no model variable).
  static constexpr int kReducedSlot = -2;
  std::map<std::vector<int>, std::unique_ptr<Mode>> modes;
  solver::ExprPool mode_keys;  // the modes' keys (mode_for), in the modes' own slots
  long mode_uses = 0;
  // Makes room for one more mode (kMaxCachedModes): evicts the least recently used.
  void evict_modes();
  // The last interval ended at a discontinuity (a switch root), not at an event: the next
  // one starts at once, with no instant. Counted to stop a switch that flips back and forth
  // without time advancing (a sliding mode).
  bool switched = false;
  int switch_restarts_here = 0;
  // The interval started again at once because its start's consistent values moved an
  // algebraic value (interval_phase): not a switch, counted on their own (a chain of
  // switches through algebraic variables takes a restart per link).
  bool consistency_restart = false;
  int consistency_restarts_here = 0;
  // The interval is a restart at a switch after time advanced (no instant since the last
  // one integrated): a watcher guard that turns true on its right limit is an event.
  bool after_switch_restart = false;
  // The mode of the last interval that ended normally (only compared, never dereferenced:
  // a mode built later at the same address is not `resumable`).
  const Mode* last_interval_mode = nullptr;

  // Per-instant state.
  std::vector<Equation> eqs;
  std::vector<BoolTell> bools;
  std::vector<Ask> asks;
  std::vector<Call> calls;
  // The waits met at this attempt whose delay reads a variable: started after a solve once
  // nothing pending can tell what the delay reads, or at the fixed point (attempt_instant),
  // with the instant's values.
  std::vector<Job> pending_waits;
  // A wait's delay taken now: its body at this instant (0: true) or a timer.
  bool start_wait(const Job& job);
  // Starts the pending waits (all, or those whose delays are settled); true when a body
  // ran at this instant.
  bool start_pending_waits(bool settled_only);
  // Of the calls still waiting at the fixed point (positions in `calls`), those to fire
  // together now: the cycles (and lone calls) that wait for no other waiting call.
  std::vector<size_t> fire_first(const std::vector<size_t>& waiting);
  // What a call's arguments read (reads_of of each): whether known, and the variables.
  std::pair<bool, std::vector<int>> argument_reads(const Call& call);
  std::vector<Job> prints;

  Impl(Model& m, const NativeRegistry& n, EngineOptions o, Recorder& r, std::ostream& p);

  // Point-phase evaluation: roots that fired hold with equality; inequalities on their
  // boundary are judged by the direction of the crossing.
  std::function<double(const Expr&, const Env&)> slope_fn = [this](const Expr& e, const Env& en) {
    return slope(e, en);
  };
  // On a right limit: from the steps' right limits (right_slope).
  std::function<double(const Expr&, const Env&)> right_slope_fn =
      [this](const Expr& e, const Env& en) { return right_slope(e, en); };
  // The argument of a step (floor, ceil, sign) a slope_step later, on the right limit.
  std::function<double(const Expr&, const Env&)> value_after_fn =
      [this](const Expr& e, const Env& en) { return value_after(e, en); };
  std::vector<std::pair<const Env*, const Env*>> right_after_envs;  // EvalContext::after_envs
  // At an instant a comparison is judged on the values there: a root's own atom by the
  // direction of its crossing while unchanged (zero_atoms), any other comparison on its
  // boundary as exactly on it (so `>=` holds and `>` does not); right limits are judged
  // separately. At an instant of its own for edges right after the last one
  // (edge_instant), which stands for t+, zero_atoms holds every comparison on its boundary
  // on that right limit with the direction it moves in.
  EvalContext ctx();
  // Guards on the right limit of the instant (guard_right, bools told there): comparisons
  // on their boundary by their slope, steps on theirs by the side their argument moves into.
  EvalContext right_limit_ctx();
  size_t nvars() const { return model.vars.size(); }

  // ------------------------------------------------------------------ expanding agents

  void expand(const Job& job);

  // The environments an agent makes for its body (`new` locals, `forall` indexes) are made
  // once per (agent, environment, index) and reused each time the agent runs again (under
  // always, at every instant and in every interval): the same local variable keeps its slot,
  // so the model does not grow and a recurring mode is found in the cache. Dropped when
  // their scope is aborted.
  struct ChildEnv {
    EnvPtr env;
    ScopePtr scope;
  };
  std::map<std::tuple<const Node*, const Env*, long long>, ChildEnv> child_envs;
  // The variables of dead `new` scopes, by declarator, for the next `new` of the same
  // declarator to take over (local_env): a command that makes `new clock in ...` each time
  // would otherwise add variables for as long as the run goes on, and every instant's work
  // grows with the number of variables. A slot is taken over only by its own declarator
  // (the same type, derivatives and role in the equations) and only once nothing holds its
  // environment any more (dead_locals until then).
  std::map<const lang::Declarator*, std::vector<int>> free_locals;
  struct DeadLocals {
    std::weak_ptr<const Env> env;
    std::vector<std::pair<const lang::Declarator*, int>> vars;
  };
  std::vector<DeadLocals> dead_locals;
  bool locals_reused = false;  // some slot was taken over: serials no longer follow indices
  void reuse_local(int id, Variable v);

  EnvPtr child_env(const Job& job, long long index, bool* made);

  void drop_dead_child_envs();

  // The locals of a `new`: fresh variables the first time, the same ones after.
  EnvPtr local_env(const Job& job, bool* made);

  // The body of `forall i in lo..hi do A`, once per index, with i bound.
  void for_each_index(const Job& job, const std::function<void(const Job&)>& f);

  void tell(const Job& job);

  // `a = b` between numbers (not bools) is an equation.
  bool is_equation(const Expr& e, const Env& env);

  void bool_tell(const Expr& e, const EnvPtr& env, bool negate);

  // ------------------------------------------------------------------ solving an instant

  // Lowers into the point pool. At a point prev(x) is the left limit, read as parameter x
  // (the solve passes the left limits as the parameter vector); within an interval
  // (`interval` true) it is x itself.
  solver::ExprId lower_point(const Expr& e, const Env& env, bool interval = false);

  RunError structure_error(const std::string& what, const std::vector<int>& eq_idx,
                           const std::vector<int>& var_slots);

  // The variable an equation is written for: `x = ...` (or the initial value's variable).
  int lhs_var(const Equation& q);

  int first_fresh = 0;  // variables from this index on were made at this instant

  // An under-determined part found while the instant is still growing: defaults may yet
  // supply its equations, so it is an error only if it survives to quiescence.
  std::optional<RunError> incomplete;
  // The last solve left variables to the interval (a pendulum's multiplier and the rates
  // only its constraint's derivatives determine): the instant's row would show stale
  // values for them, so it is written once the interval has made them consistent
  // (deferred_row, flush_deferred_row), or with what is known if the run stops first.
  // mentioned_vars follows user functions into their bodies, at most this deep (a
  // recursive function's reads are then unknown, and a guard on it waits).
  static constexpr int kMaxFunctionReadsDepth = 16;
  int function_reads_depth = 0;
  bool values_left_to_interval = false;
  bool deferred_row = false;
  std::vector<Job> deferred_prints;  // the instant's prints, with its row
  void flush_deferred_row();

  // Solves the real equations told at this instant. Continuous and discrete variables keep
  // their left limit unless the equations need them (then they are reset). An
  // under-determined part is set aside (see `incomplete`) and the rest is solved.
  void solve_reals();

  // The value each bool tell in `bools` gives its variable (1 or 0), -1 for a bool no tell
  // mentions. Two tells that disagree are an error at the second.
  // At the start of an interval (`right_limit`) comparisons on their boundary are judged on
  // the right limit, as the interval's guards are.
  // What the bool tells say: per slot 1 or 0, -1 when nothing tells it. With
  // `before_reals`, only the tells whose values read no real are evaluated, and a slot told
  // only by others is -2 (not known until the reals are solved).
  std::vector<double> told_bool_values(bool right_limit = false, bool before_reals = false);
  bool reads_no_real(const Expr& e, const Env& env);

  // Real solve and bool tells, to a fixed point (a bool may depend on a real and back).
  void solve_instant();

  // ------------------------------------------------------------------ point phase

  void fire_call(Call& call);

  // The method calls that led to `env` (innermost first), as notes for an error.
  static std::vector<std::pair<lang::SourceRange, std::string>> call_notes(const Env* env);

  // A contradiction among tells that method calls from two or more different places made
  // (two commands at one instant, `time`) is the calls' mistake, not the method bodies':
  // `err` moves to the last of those outermost call sites, with a note at each other one, then
  // its own location and notes. Unchanged when the tells come from fewer than two sites.
  static RunError at_colliding_calls(RunError err, const std::vector<const Env*>& envs,
                                     double time);

  void do_print(const Job& job);

  // What the bodies still pending at this instant could tell (see attempt_instant): per
  // variable, the bodies that could tell it; and the bodies whose tells are unknown.
  // A pending body: its node and the environment it would run in (two objects of one
  // class have the same nodes: a body is only a guard's own in the guard's environment).
  using BodyRef = std::pair<const Node*, const Env*>;
  struct PendingTells {
    std::map<int, std::vector<BodyRef>> by_var;
    // By component of the instant's last solve (solved_unknowns): the bodies that tell a
    // variable it mentions, so could change any of its unknowns.
    std::vector<std::vector<BodyRef>> by_component;
    std::vector<BodyRef> unknown;
    std::set<BodyRef> enabled;  // the bodies that can run now (before the closure)
  };
  std::map<std::pair<const Node*, const Env*>, std::pair<bool, std::set<int>>> tells_cache;

  const std::pair<bool, std::set<int>>& tells_of(const Node* body, const EnvPtr& env);

  // Dormant persistent agents (dormant.cc; docs/semantics.md, "Dormant agents"). A
  // `hence { if probing && probe == CmdID then reused }` left by every command would
  // otherwise be run, judged and analysed at every instant and collected into every
  // interval: a long command script's cost grew with the square of its length.
  struct SleeperTells {
    std::vector<std::pair<int, const Node*>> tells;
    std::vector<const Node*> unknown;  // bodies whose tells cannot be known
    std::set<std::pair<int, const Node*>> in_tells;
    // The union of their Dormancy::reach (each holds v: joining the union joins them all,
    // as joining each would), and whether all are known.
    std::vector<int> reach;
    std::set<int> in_reach;
    bool reach_known = true;
  };
  struct DormantIndex {
    std::unordered_map<int, double> seen;  // each watched variable's value at the last check
    std::unordered_map<int, std::unordered_map<double, std::vector<long>>> on_equal;
    std::unordered_map<int, std::vector<long>> on_change;
    size_t registered = 0;  // ids in the lists, stale ones included
    size_t asleep = 0;      // agents asleep (an upper bound: dead ones are not counted off)
    // What the sleepers watching each variable may tell (sleeper_tells), until they change.
    std::unordered_map<int, SleeperTells> tells;
    bool tells_valid = false;
  } dormant_index;
  long next_persistent_id = 0;
  void add_persistent(const Job& job);  // started at this instant
  std::shared_ptr<const Dormancy> make_dormancy(const Job& job);
  // Puts p to sleep if each of its asks has a false witness now (registering its wake keys).
  bool try_sleep(Persistent& p);
  void register_sleeper(const Persistent& p);
  void rebuild_dormant_index();
  Persistent* persistent_by_id(long id);
  // After a solve: runs the sleepers whose witnesses may have changed and no longer hold
  // them asleep. True when one woke.
  bool wake_changed();
  // What the sleepers watching v may tell, should v change at this instant: per variable,
  // the bodies (pending_tells adds them when a pending body could tell v).
  const SleeperTells& sleeper_tells(int v);
  void add_sleeper_tells(SleeperTells& st, const Persistent& p);
  struct Reach;  // point_phase.cc: what an agent's firing can reach at this instant
  // The components of the instant's last solve (solve_reals): the variables each solved,
  // and the components that mention each variable (as an unknown or a value read).
  std::vector<std::vector<int>> solved_unknowns;
  std::unordered_map<int, std::vector<int>> components_mentioning;
  std::unordered_map<int, int> component_solving;  // variable -> the component solving it
  // The equations of the last interval's mode (a state constraint among them holds at an
  // instant to IDA's accuracy, solve_reals).
  std::set<std::pair<const Expr*, const Env*>> last_interval_equations;

  // The bodies that could still run at this instant, and what they could tell: the asks,
  // defaults and watchers whose guards allow them to fire now, closed over those whose
  // guards read something an enabled body could tell.
  // The variables some equation of this instant mentions (solve_reals): an algebraic
  // variable none mentions has no value yet at this instant, so a guard reading it waits.
  std::vector<bool> told_now;
  // The variables of the under-determined part of this instant's equations (solve_reals
  // set it aside; they keep stale values): a guard reading one waits while a pending body
  // could tell any of them (`available = sum(drawbar)` before the ask that tells drawbar).
  std::vector<bool> undetermined_now;
  bool undetermined(int v) const {
    return v >= 0 && static_cast<size_t>(v) < undetermined_now.size() &&
           undetermined_now[static_cast<size_t>(v)];
  }
  // ready_only: only the bodies that can fire now, without the closure. `own` (bodies in
  // `own_env`): a guard's own bodies, left out of the closure (what only they could enable
  // cannot change the guard before it fires).
  PendingTells pending_tells(bool ready_only, const Env* own_env = nullptr,
                             std::initializer_list<const Node*> own = {});

  // No pending body but the guard's own (`own`) could tell what the guard reads.
  // `full`: what could still run at all (for algebraic variables not yet told); default p.
  // `by_enabled` (when given): set when the body found to stop the guard can run now (it is
  // then in any closure, also one without the guard's own bodies).
  bool settled(const Expr& guard, const EnvPtr& env, std::initializer_list<const Node*> own,
               const PendingTells& p, const PendingTells* full = nullptr,
               bool* by_enabled = nullptr);

  // A default could fire now (its guard does not hold).
  bool can_default();

  // One attempt at the instant from its start (see point_phase): expand what is due, then
  // solve, call, ask, watch and take defaults to a fixed point. Throws when the point it
  // reaches is inconsistent (a paradox, an over-determined system, ...).
  long calls_this_instant = 0;

  void attempt_instant(const std::vector<Job>& due, const std::vector<Equation>& extra);

  // ------------------------------------------------------------------ defaults (Default cc)
  //
  // A default (`if c then A else B`, `unless c then B`) fires B when c is not entailed at
  // quiescence. A choice of defaults stands only if the quiescent point it leads to is
  // consistent with its assumptions: every default that fired still does not entail its
  // guard, and every default assumed to be entailed (skipped) does entail it. The instant
  // is a search over these choices: each attempt replays the instant from its start with a
  // list of decisions (fire or skip, in the order the defaults come up); a default can be
  // skipped only if something else in the instant could still make its guard hold (its
  // guard reads a variable that a body not yet run, or a method call, could tell). The
  // result must be the only consistent point: none is a paradox, several an ambiguity,
  // both errors naming the defaults. The order in which defaults come up (textual) decides
  // only how the search proceeds, never which result stands.

  // The mutable state an attempt at the instant changes, to replay it from the start.
  struct InstantSnapshot {
    std::vector<Persistent> persistent;
    std::vector<Watcher> watchers;
    std::multimap<double, Job> timers;
    std::vector<Variable> vars;
    std::map<std::tuple<const Node*, const Env*, long long>, ChildEnv> child_envs;
    long local_counter = 0;
    std::map<const lang::Declarator*, std::vector<int>> free_locals;
    std::vector<DeadLocals> dead_locals;
    size_t recent_guards = 0;
  };
  InstantSnapshot snapshot() const;
  void restore(const InstantSnapshot& s);

  // One decision of the search: the default, what was chosen, and whether skipping it is
  // worth trying.
  struct DefaultDecision {
    const Node* node;  // the default's (null for an order decision)
    const Env* env;
    bool fire;
    bool can_skip;
    // An order decision (decide_order): whether this guard, in a cycle of unsettled ones,
    // fires before the others that hold.
    const Expr* guard = nullptr;
  };
  std::vector<DefaultDecision> decisions_made;  // this attempt's, in order
  const std::vector<DefaultDecision>* decisions_given = nullptr;

  // The variables an expression mentions at this instant, conservatively: an element of an
  // array whose index is not a constant stands for the whole array; prev(x) is fixed at the
  // instant, so it does not count. False when something cannot be resolved (unknown).
  bool mentioned_vars(const Expr& e, const Env& env, std::set<int>& vars_out);
  // mentioned_vars of a guard or a bool tell's value, remembered for the attempt at the
  // instant (they follow from the names, not the values): pending_tells and settled ask
  // them of every pending guard, again and again at an instant of a hundred rovers.
  struct ExprEnvHash {
    size_t operator()(const std::pair<const Expr*, const Env*>& k) const noexcept {
      return std::hash<const void*>()(k.first) * 31u ^ std::hash<const void*>()(k.second);
    }
  };
  std::unordered_map<std::pair<const Expr*, const Env*>, std::pair<bool, std::vector<int>>,
                     ExprEnvHash>
      reads_cache;
  // The environments the two caches' keys point to, kept alive while the keys are in use
  // (a freed one's address could come back for another environment).
  std::vector<EnvPtr> cached_envs;
  const std::pair<bool, std::vector<int>>& reads_of(const Expr& e, const EnvPtr& env);
  // An instant's equations lowered into the point pool, for the attempt (solve_reals lowers
  // every equation at each of the instant's solves): only those whose lowering reads no
  // value (lowering_is_static), and for the derivatives' base they were lowered with.
  std::unordered_map<std::pair<const Expr*, const Env*>, std::pair<int, solver::ExprId>,
                     ExprEnvHash>
      lowered_eqs;
  size_t lowered_base = 0;
  bool lowering_is_static(const Expr& e, const Env& env);
  // The equations of the last solve whose lowering read values (an element chosen by a
  // variable index, a sum's bounds), with what they were lowered to: solve_instant solves
  // again when the solve changed them (`y = a[i]` with i told at the instant).
  std::vector<std::pair<size_t, solver::ExprId>> lowered_from_values;
  solver::ExprId lower_equation(const Equation& q);
  bool lowering_changed();
  // The interval's equations lowered into the point pool (prev(x) read as x), kept from one
  // interval to the next: hold-still repair, algebraic_rates and mode_for lower the same
  // equations at every interval. Only those whose lowering reads no value
  // (lowering_is_static), for the derivatives' base they were lowered with; all dropped
  // beyond kMaxCachedIncidences entries. An entry holds its environment weakly (a scope
  // that ends frees its `new` locals' slots): one whose environment is gone is stale (its
  // address may have come back for another).
  struct IntervalLowered {
    std::weak_ptr<const Env> env;
    solver::ExprId r;
  };
  std::unordered_map<std::pair<const Expr*, const Env*>, IntervalLowered, ExprEnvHash>
      interval_lowered;
  size_t interval_lowered_base = 0;
  solver::ExprId lower_interval_equation(const Equation& q);

  // The variables a body could tell (every branch, nested agents, the bodies of the methods
  // it calls). False when that cannot be known (a native method, calls nested too deeply).
  bool body_tells(const Node& n, const EnvPtr& env, std::set<int>& vars_out, int depth = 0);

  // Could something not yet run at this instant make the guard of default `a` hold? Only a
  // body that can still run (pending_tells) and tells what the guard reads.
  bool guard_could_change(const Ask& a);
  std::optional<PendingTells> batch_pending;  // for the defaults of one round (point_phase)

  // The next default decision: the given one when replaying, else fire.
  bool decide_default(const Ask& a);
  // The next order decision for `guard` (fire it now, or let a later one that holds go
  // first); `can_wait`: a later one interferes with it (interferes).
  bool decide_order(const Expr* guard, bool can_wait);
  // Could firing one of these bodies change the other's guard (what one tells, the other's
  // guard reads, also through a bool told from an expression)?
  bool interferes(const Node* body_a, const Expr& guard_a, const Node* body_b, const Expr& guard_b,
                  const EnvPtr& env_a, const EnvPtr& env_b);

  // ------------------------------------------------------------------ point phase

  // One instant: runs `due` plus the persistent agents, to a fixed point, searching over
  // the defaults' choices (above).
  void point_phase(std::vector<Job> due, const std::string& cause,
                   const std::vector<Equation>& extra = {});

  // Zeno guard: `zeno_points` point phases in a row, each within `zeno_window` seconds of
  // the one before (a guard chattering at one instant, or events accumulating).
  void check_zeno();
  /// Throws Interrupted when opt.interrupt_signal reports a signal (EngineOptions).
  void poll_interrupt() const {
    if (opt.interrupt_signal != nullptr) {
      if (int sig = opt.interrupt_signal()) throw Interrupted{sig};
    }
  }
  bool have_last_point = false;
  double last_point = 0.0;
  int close_points = 0;

  // Accumulating events (the bouncing ball's impacts): a guard whose last 20 firings are
  // separated by gaps that shrink geometrically (each at most 0.9 of the one before) has an
  // accumulation point t* = t + d r / (1 - r). A geometric run alone proves nothing (a rest
  // rule may end it a few events later), so the run stops only when the gaps have shrunk
  // to the integrator's resolution (opt.zeno_gap, relative to max(1, t)) with t* before the
  // end: integrating on would only meet rounding error (the ball falls through the floor).
  struct Firings {
    std::vector<double> times;  // the last kGaps + 2
    long count = 0;
  };
  std::map<Atom, Firings> firings;
  void check_accumulation(const std::map<Atom, int>& fired);

  // ------------------------------------------------------------------ interval phase

  struct ModeParts {
    std::vector<Equation> eqs;
    std::vector<Atom> atoms;
    std::vector<EnvPtr> envs;  // keeps the environments the atoms point into alive
    std::vector<std::pair<const Expr*, EnvPtr>> bool_tells;
  };

  double slope(const Expr& cmp, const Env& env);
  // The rate of g (whose value now is g0, of magnitude `scale`) a slope step later, or a
  // kSlopeFineFactor of it when the two disagree in sign above rounding.
  double forward_rate(const std::function<double(EvalContext&)>& g, double g0, double scale);
  double right_slope(const Expr& cmp, const Env& env);
  // g a slope_step later along the current trajectory (every variable extrapolated by its
  // rate): slope's and value_after's extrapolation.
  double later(const std::function<double(EvalContext&)>& g);
  // The same a step h later (h > 0).
  double later(const std::function<double(EvalContext&)>& g, double h);
  // Whether a root of `atom` IDA reported in `direction` only touches zero: g is
  // within rounding of zero there, and kTouchStepTime later it points back to the side it
  // came from ((x - 1)^2 at x = 1).
  bool only_touches(const Atom& atom, int direction);
  // A value a slope_step later along the current trajectory (slope's extrapolation).
  double value_after(const Expr& e, const Env& env);

  bool guard_right(const Expr& g, const Env& env);

  void collect(const Job& job, ModeParts& parts);
  // An interval's parts of a sleeping persistent agent (dormant.cc): only its live atoms.
  void collect_sleeper(const Persistent& p, ModeParts& parts);

  // The unknowns of an interval with these equations (mode_for): its equations lowered
  // into the point pool, the derivative variables linked to their base (x' when x''
  // is written), the continuous variables they mention that are not held, sorted, and of
  // those the held ones that an equation needs (it mentions no other unknown: `z =
  // time^2` with z' a name of the model), algebraic in the interval.
  struct IntervalUnknowns {
    std::vector<solver::ExprId> scratch;
    std::vector<int> links;
    std::vector<int> unknowns;
    std::set<int> needed_held;
  };
  IntervalUnknowns interval_unknowns(const std::vector<Equation>& equations);
  Mode& mode_for(ModeParts& parts);

  // Index reduction of a mode (interval_runner.cc, docs/index_reduction.md): reduce_mode
  // makes the reduction and selects the states at the current values; build_reduced makes
  // `reduced` and its solver for `mode.selection`; reselect_if_due selects afresh when the
  // current choice is poorly conditioned at the current values (true when it did).
  void reduce_mode(Mode& mode, const ModeParts& parts, const std::vector<solver::ExprId>& residuals,
                   const std::vector<solver::ExprId>& roots);
  void build_reduced(Mode& mode);
  bool reselect_if_due(Mode& mode, bool at_step);
  // When a reduced mode next checks its states: a few of IDA's steps on, before `tout`.
  double reduced_check_time(const Mode& mode, double tout) const;
  // The working values of a reduced mode at the model's current values.
  std::vector<double> reduced_values(const Mode& mode);
  // The reduced mode's (y, y') at the model's values, and the model's values from IDA's.
  void reduced_start_point(const Mode& mode, std::vector<double>& y, std::vector<double>& yp);
  // Initial values (runtime/initial_values.cc; docs/semantics.md, "Initial values"). The
  // values before the creation instant (guesses among them), and after it which variables
  // an equation of the creation instant fixed on its own (`var x = 1`, `x' = 2`), where.
  std::vector<double> start_values;
  std::vector<char> initial_fixed;
  std::vector<lang::SourceRange> initial_fixed_at;
  bool initial_point_done = false;
  void note_initial_values();
  // The fixed initial values among the over-determined equations `eq_idx` (indices into
  // eqs) that a constraint on states contradicts, as an error at the values; none if none.
  std::optional<RunError> inconsistent_initial_values(const std::vector<int>& eq_idx);
  // The consistent initial point of an index-reduced first mode: the fixed values imposed or
  // checked, the guesses for the degrees of freedom left; (y, yp) receive it.
  void initial_point(const ModeParts& parts, Mode& mode, const std::vector<double>& p,
                     std::vector<double>& y, std::vector<double>& yp);
  void reduced_copy_back(Mode& mode);
  // The name of a slot of the reduced system: b.x, b.x', ...
  std::string reduced_slot_name(const Mode& mode, solver::VarRef v) const;

  // Makes the current values consistent with a mode's equations: the differential
  // variables keep their values; algebraic variables and all derivatives are solved.
  bool repair_with_newton(const ModeParts& parts, Mode& mode);

  // Output times are k * dt for whole k (never accumulated, never t + dt): the next one is
  // the first strictly after `from`. Computed from an integer so that it always advances,
  // however large t / dt is.
  long long output_k = 1;
  double output_time(long long k) const { return static_cast<double>(k) * opt.dt; }
  void advance_output_past(double from);

  // Roots that IDA located a rounding error apart are one event: an atom of the mode within
  // its boundary at the root (on_boundary), moving across it, crossed at this
  // instant too (x reaches 0.25 at t = 1.25 but sits 6e-17 short when another guard's
  // root stops the interval there).
  void add_simultaneous_roots(const Mode& mode, std::map<Atom, int>& fired);

  // The interval's agents with the plain bools settled on the right limit (interval_phase).
  void collect_settled(ModeParts& parts);
  // The atoms of the live watchers' conditions, root functions of the interval's mode.
  void add_watcher_atoms(ModeParts& parts);
  bool root_located = false;  // the current instant's time came from a root (EvalContext)
  // collect_settled: the discrete bools told anew on the right limit (an edge at t+).
  std::vector<std::string> discrete_bool_edges;
  // What the edge instant at t+ is for besides the pending watchers (interval_phase): those
  // bools, and the `watching` guards that turned true at a restart at a switch.
  std::vector<std::string> edge_causes;
  bool edge_after = false;  // interval_phase stopped for an edge right after the instant

  // A continuous variable whose derivative no equation of the interval mentions is held
  // (its motion was stopped, e.g. by watching): its rate on the right limit is 0, which is
  // what guards judged there must see (not the rate it had before).
  void hold_still_states(const ModeParts& parts, const std::set<int>& needed_held);
  // The rates of the algebraic variables on the right limit, by the mode's equations solved
  // at t and a step later (states moved along their rates): what guards judged there by the
  // slope must see (`v = 2 * time` at t = 0 rises). Leaves the rates as they are when the
  // mode's equations do not determine them.
  void algebraic_rates(const ModeParts& parts, const std::set<int>& needed_held);

  // Integrates until a root, a timer or the end. Returns the atoms whose roots fired.
  RunError ida_failure(const solver::IdaError& e, const ModeParts& parts, const Mode& mode,
                       const std::vector<double>& p);
  std::map<Atom, int> interval_phase(double stop);
  // IDAInit / IDAReInit of a mode's solver at (t0, y, y'), counted in EngineStats.
  void init_ida(Mode& mode, double t0, std::span<const double> y, std::span<const double> yp);
  // Adds IDA's counters since the last call (or init_ida) to EngineStats.
  void count_ida(Mode& mode);
  /// Judges on a short probe of the interval the when and every conditions whose atoms sit
  /// exactly on their boundary without moving at first order; true when one rises there (an
  /// edge right after the instant). Leaves IDA at the interval's start.
  bool probe_higher_order_edges(Mode& mode, double stop);
  // A when or every judged on the right limit (guard_right) at an interval's start: an
  // every remembers the value; one that turns true there is pending (an edge at t+).
  bool judge_on_right_limit(Watcher& w);
  // The model's values and rates from IDA's (a reduced mode's from its working variables).
  void copy_back(Mode& mode);
  // The direction each flat atom of the last probe moved in (probe_higher_order_edges), for
  // the edge instant at t+ that it causes.
  std::map<Atom, int> probed_directions;
  /// The order in which a block's items run: the text's, or a seeded permutation
  /// (EngineOptions::agent_order_seed).
  std::vector<size_t> item_order(const lang::Node& block) const;
  /// How far the probe looks (s, relative to 1 + |t|).
  static constexpr double kEdgeProbeTime = 1e-6;
  // A value or a rate of an unknown beyond this at an IDA failure is reported as a likely
  // blow-up (ida_failure): far beyond the quantities of the models run (forces of 1e6 N,
  // pressures of 1e9 Pa), and what 1 / (x - a) reaches as IDA gives up near x = a.
  static constexpr double kBlowUpSize = 1e10;

  // ------------------------------------------------------------------ the run

  // Watchers whose condition turned true right after the last instant fire now, at an
  // instant of its own at the same time that stands for t+ (see ctx).
  void edge_instant();

  void run();
  void run_loop();  // run() without the flush of a deferred row on failure
};

}  // namespace hcc::runtime
