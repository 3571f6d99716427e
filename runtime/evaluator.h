// Expressions at run time: direct evaluation (constants, guards at points, arguments)
// and lowering to the solver's expression graph (equations and root functions).
//
// Two paths on purpose: guards at a point phase and parameter values are evaluated once
// per instant, so walking the AST there is cheap and keeps the error locations; anything
// evaluated inside an interval (residuals, Jacobians, roots) is lowered once per mode into
// solver::ExprPool and compiled to tapes, so the hot loops never see the AST.
#pragma once

#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "lang/arguments.h"
#include "runtime/model.h"
#include "runtime/native_registry.h"
#include "solver/expr.h"

namespace hcc::runtime {

/// What a reference expression (x, a.b, w[i]) names.
struct Ref {
  enum Kind {
    kNone,
    kVar,
    kConst,
    kString,
    kObject,
    kVarArray,
    kObjArray,
    kMethod,
    kFunction,
    kTime
  };
  Kind kind = kNone;
  int var = -1;
  double value = 0.0;
  Instance* object = nullptr;
  const Binding* binding = nullptr;
};

/// When is a comparison g = a - b "on its boundary" (judged by the sign of dg/dt on a
/// right limit, or taken as crossing with a root that stopped the interval)? When g is a
/// rounding error of its operands (kRoundingTolerance relative to 1 + |a| + |b|: a reset
/// onto the boundary, 0.25 - 6e-17), or when g would reach zero within kCatchUpTime
/// (relative to 1 + |t|) at its current rate (IDA locates roots to ~1e-13 in time, which
/// leaves g ~ slope * 1e-13). A g that does not move at all (slope 0: a state stopped by
/// `watching` at the root of a guard keeps that root's location error, 100 uround (|t| +
/// |h|) times the rate it had) is on its boundary within kHeldTolerance (relative). A g
/// that is merely small but slow (a ball's height 6e-11 at an apex, moving at 1e-13) is
/// not on its boundary. kBoundaryTolerance bounds the search: a g larger than it
/// (relative) is never on its boundary.
constexpr double kRoundingTolerance = 1e-14;
constexpr double kHeldTolerance = 1e-13;
constexpr double kCatchUpTime = 1e-9;
constexpr double kBoundaryTolerance = 1e-9;
/// The step of the forward extrapolation that gives a value's rate at an instant (slopes of
/// guards, the side a step's argument moves into), relative to 1 + |t|: far above the
/// rounding of the states, far below any interval between switches.
constexpr double kSlopeStepTime = 1e-7;
inline double slope_step(double t) { return kSlopeStepTime * (1.0 + (t < 0 ? -t : t)); }
/// The step, relative to 1 + |t|, over which a root IDA stopped on exactly is told from a
/// touch (Engine::Impl::only_touches): far below a guard's narrowest window a run resolves
/// (2e-8 s at t = 5 is a crossing at kSlopeStepTime), above the rounding of t (1e-16).
constexpr double kTouchStepTime = 1e-12;
/// The shorter step a rate is checked over (relative to the slope step), for functions that
/// turn within the slope step (a kink or a window shorter than it).
constexpr double kSlopeFineFactor = 1e-3;
/// The rule above, for g = a - b at time t with dg/dt = slope.
bool on_boundary(double a, double b, double slope, double t);
/// At an instant, the error a located root leaves is what counts, not how soon g would
/// reach zero: IDA locates a root to ~100 uround (|t| + |h|) s, so g a root left behind is
/// within slope * kRootLocationTime (relative to 1 + |t|). Narrower than on_boundary, so
/// that `abs(time - 1.5) < 1e-9` at t = 1.5 + 1e-13 still holds.
constexpr double kRootLocationTime = 1e-12;
/// on_boundary with kRootLocationTime for kCatchUpTime.
/// Without `root_located`, only the rounding and the held tolerances apply.
bool near_boundary_at_instant(double a, double b, double slope, double t, bool root_located = true);

/// An atom of a guard (a comparison) in one environment: the identity of a root function.
using Atom = std::pair<const lang::Expr*, const Env*>;
/// A deterministic order of atoms for what a user sees (messages, the events log): by the
/// comparison's place in the source, then by the object's path. (Maps keyed by Atom order
/// by address, which differs between runs.)
bool atom_before(const Atom& x, const Atom& y);
/// The keys of `m`, in atom_before order.
template <class T>
std::vector<Atom> atoms_in_order(const std::map<Atom, T>& m) {
  std::vector<Atom> v;
  v.reserve(m.size());
  for (const auto& kv : m) v.push_back(kv.first);
  std::stable_sort(v.begin(), v.end(), atom_before);
  return v;
}
/// A root that caused the current instant: g = a - b at the root, and the direction of the
/// crossing (+1 increasing, -1 decreasing).
struct RootAtom {
  double g = 0.0;
  int direction = 0;
  /// An atom on its boundary on the right limit of the last instant, at the instant for
  /// edges at t+ (edge_instant): an equality is judged by the direction too (it is leaving).
  bool right_limit = false;
  /// g was taken again on the instant's first solve (its exact values at the root's time)
  /// and differs from the integrator's value there by no more than the integration error:
  /// the atom is on its boundary, and on the right limit it moves in `direction`.
  bool at_root = false;
  /// How far its g may be from `g` and still be at the root on the right limit: for an atom
  /// over a rate an equation gives, the interpolated rate's error (root_refresh_tolerance;
  /// the right limit's rate is solved afresh); 0 for others.
  double rate_tolerance = 0.0;
};

struct EvalContext {
  const Model& model;
  const NativeRegistry* natives = nullptr;
  double t = 0.0;
  bool constant_only = false;  // parameters and array sizes: no variables allowed
  /// Comparisons whose root just fired: while g = a - b still has exactly its value at the
  /// root (nothing at the instant changed what it reads), the atom is judged as the root
  /// left it: an equality holds, an inequality by the direction IDA saw g cross (increasing:
  /// g > 0 and g >= 0 hold). Once a reset changes g, it is judged on its value.
  const std::map<Atom, RootAtom>* zero_atoms = nullptr;
  /// When set, a comparison exactly on its boundary is judged by the sign this returns
  /// (dg/dt along the trajectory): guards are judged on the right limit. zero_atoms are
  /// then the roots of the instant just past: on their boundary while unchanged.
  const std::function<double(const lang::Expr&, const Env&)>* right_slope = nullptr;
  bool slope_for_equality = false;  // also judge = and != by the slope (interval start)
  /// At an instant: a comparison on its boundary (near_boundary_at_instant with dg/dt) that
  /// is not one of zero_atoms is judged as exactly on it (a reset onto it, or a value a
  /// located root left a rounding error off): `>=` and `=` hold, `>` does not.
  const std::function<double(const lang::Expr&, const Env&)>* boundary_slope = nullptr;
  /// The instant's time was located by a root finder (roots caused it, or it is the t+
  /// instant after such one): values then carry the root's location error, which
  /// near_boundary_at_instant allows for. At a wait's exact time they do not, and a
  /// comparison such as `abs(s - 0.5) < 1e-12` is judged on its values.
  bool root_located = true;
  /// On a right limit (with right_slope): a step (floor, ceil, sign) whose argument is on
  /// a step's boundary (on_boundary) takes its value at the argument's value this returns,
  /// a slope_step later along the trajectory: the side the argument moves into, as the
  /// interval's frozen switch takes (a kink or step in the argument itself is then seen
  /// after it, not as a jump over the step).
  const std::function<double(const lang::Expr&, const Env&)>* right_value_after = nullptr;
  /// With right_value_after: the Env of each user function being evaluated, beside the
  /// same Env with its parameters' arguments taken a slope step later, so that a step in
  /// the function's body (`function fl(a) = floor(a)`) sees its argument move.
  std::vector<std::pair<const Env*, const Env*>>* after_envs = nullptr;
};

Ref resolve(const lang::Expr& e, const Env& env, EvalContext& ctx);
/// The solver's operator for a binary operator of the language (solver/ops.h gives its
/// value: the one definition of what `<`, `==`... mean on numbers).
solver::Op op_of(lang::BinaryOp op);
/// The environment a user function's body runs in (f a Ref::kFunction): its owner object,
/// and one local slot per parameter, for the caller to bind.
Env function_env(const Ref& f, const Model& model);

/// The argument expression for each parameter of a call (null: the parameter's default),
/// by lang::bind_arguments, the rule the checker applied. A call the checker would have
/// refused throws RunError (ModelError when `model_error`) at the first problem.
std::vector<const lang::Expr*> bind_call(const std::vector<lang::ParamSpec>& params,
                                         const std::vector<lang::Argument>& args,
                                         const lang::CallSite& site, bool model_error = false);
/// `obj.f` where obj is a native object: its bound function, else null.
const NativeFunction* native_member(const lang::Expr& callee, const Env& env, EvalContext& ctx);
double eval(const lang::Expr& e, const Env& env, EvalContext& ctx);
/// The text of a string expression (a literal, or a name of a string parameter); nullopt
/// when `e` is not a string.
std::optional<std::string> string_value(const lang::Expr& e, const Env& env, EvalContext& ctx);
/// A print or error argument as printed: strings as they are, bools as true/false, ints
/// in full, reals with 10 significant digits.
std::string print_text(const lang::Expr& e, const Env& env, EvalContext& ctx);
bool eval_bool(const lang::Expr& e, const Env& env, EvalContext& ctx);
/// True when `e` has type bool (a comparison, a logical operator, a bool variable...).
bool is_bool(const lang::Expr& e, const Env& env, EvalContext& ctx);

/// Where the `order`-th derivative (order >= 1) of variable `var` lives: the value of a
/// variable of its own (x' when x'' is written, Variable::derivative_var) or, at the top
/// of the chain, the derivative of the variable below (`der`).
struct DerivativeRef {
  int var = -1;
  bool der = false;
};
/// Throws RunError at `where` when the chain is too short (a derivative the checker did not
/// make variables for).
DerivativeRef derivative_ref(const Model& model, int var, int order,
                             const lang::SourceRange& where);

/// How model variables appear in lowered expressions.
struct LowerContext {
  solver::ExprPool& pool;
  EvalContext& eval;
  std::function<solver::ExprId(int var)> value;  // x
  std::function<solver::ExprId(int var)> deriv;  // x'
  std::function<solver::ExprId(int var)> prev;   // prev(x)
  /// Parameters of the functions being inlined, innermost last: a use of parameter k
  /// (a local at slot k of `env`) stands for params[k].
  struct Subst {
    const Env* env;
    std::vector<std::optional<solver::ExprId>> params;
  };
  std::vector<Subst> subst;
};

solver::ExprId lower(const lang::Expr& e, const Env& env, LowerContext& ctx);

/// The bounds of a `forall` or `sum` range (`lo..hi`), checked: finite whole numbers
/// covering at most lang::kMaxElements indexes (an empty range is fine). Throws a RunError
/// at `where` otherwise.
std::pair<double, double> range_bounds(const lang::Expr& lo, const lang::Expr& hi, const Env& env,
                                       EvalContext& ctx, const lang::SourceRange& where);

/// Calls `f` for each comparison atom of a bool guard (the candidates for root functions).
/// Bool equalities (`flag = x > 1`) are looked into, by the checker's types.
void for_each_atom(const lang::Expr& e, const std::function<void(const lang::Expr&)>& f);

}  // namespace hcc::runtime
