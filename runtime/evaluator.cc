#include "runtime/evaluator.h"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <optional>
#include <tuple>

#include "lang/builtins.h"
#include "solver/ops.h"

namespace hcc::runtime {

using lang::BinaryOp;
using lang::Expr;
using lang::ExprKind;
using lang::UnaryOp;

namespace {

// (the one of evaluator.h, overloaded by the builtins one below)
using ::hcc::runtime::op_of;

Ref from_binding(const Binding& b) {
  Ref r;
  r.binding = &b;
  switch (b.kind) {
    case Binding::kNone:
      break;
    case Binding::kVar:
      r.kind = Ref::kVar;
      r.var = b.var;
      break;
    case Binding::kConst:
      r.kind = Ref::kConst;
      r.value = b.value;
      break;
    case Binding::kString:
      r.kind = Ref::kString;
      break;
    case Binding::kObject:
      r.kind = Ref::kObject;
      r.object = b.object;
      break;
    case Binding::kVarArray:
      r.kind = Ref::kVarArray;
      break;
    case Binding::kObjArray:
      r.kind = Ref::kObjArray;
      break;
    case Binding::kMethod:
      r.kind = Ref::kMethod;
      r.object = b.object;
      break;
    case Binding::kFunction:
      r.kind = Ref::kFunction;
      r.object = b.object;
      break;
  }
  return r;
}

long long index_value(const Expr& e, const Env& env, EvalContext& ctx, size_t size) {
  double v = eval(e, env, ctx);
  if (std::floor(v) != v || v < 0 || v >= static_cast<double>(size)) {
    throw RunError(e.range, fmt::format("index {} is out of range: the array has {} element{} "
                                        "(indexes 0 to {})",
                                        v, size, size == 1 ? "" : "s", size - 1));
  }
  return static_cast<long long>(v);
}

// The solver operation a builtin computes; div and mod are several operations (below).
std::optional<solver::Op> op_of(lang::BuiltinFn f) {
  using lang::BuiltinFn;
  using solver::Op;
  switch (f) {
    case BuiltinFn::kSin:
      return Op::kSin;
    case BuiltinFn::kCos:
      return Op::kCos;
    case BuiltinFn::kTan:
      return Op::kTan;
    case BuiltinFn::kAsin:
      return Op::kAsin;
    case BuiltinFn::kAcos:
      return Op::kAcos;
    case BuiltinFn::kAtan:
      return Op::kAtan;
    case BuiltinFn::kExp:
      return Op::kExp;
    case BuiltinFn::kLog:
      return Op::kLog;
    case BuiltinFn::kLog10:
      return Op::kLog10;
    case BuiltinFn::kSqrt:
      return Op::kSqrt;
    case BuiltinFn::kAbs:
      return Op::kAbs;
    case BuiltinFn::kFloor:
      return Op::kFloor;
    case BuiltinFn::kCeil:
      return Op::kCeil;
    case BuiltinFn::kSign:
      return Op::kSign;
    case BuiltinFn::kSinh:
      return Op::kSinh;
    case BuiltinFn::kCosh:
      return Op::kCosh;
    case BuiltinFn::kTanh:
      return Op::kTanh;
    case BuiltinFn::kAtan2:
      return Op::kAtan2;
    case BuiltinFn::kMin:
      return Op::kMin;
    case BuiltinFn::kMax:
      return Op::kMax;
    case BuiltinFn::kHypot:
      return Op::kHypot;
    case BuiltinFn::kPow:
      return Op::kPow;
    case BuiltinFn::kDiv:
    case BuiltinFn::kMod:
      return std::nullopt;
  }
  return std::nullopt;
}

// The value of `v` as an int argument of `what`, or a located run error.
long long int_argument(double v, const Expr& where, const char* what) {
  if (!lang::is_int_value(v)) {
    throw RunError(where.range, fmt::format("{} needs ints, found {}", what, v));
  }
  return static_cast<long long>(v);
}

// div and mod on ints, exactly (no rounding through a real quotient).
double int_division(lang::BuiltinFn f, double a, double b, const Expr& call) {
  const char* what = f == lang::BuiltinFn::kDiv ? "div" : "mod";
  long long x = int_argument(a, *call.args[0].value, what);
  long long y = int_argument(b, *call.args[1].value, what);
  if (y == 0) throw RunError(call.range, fmt::format("{}: division by zero", what));
  long long q = x / y;
  if ((x % y != 0) && ((x < 0) != (y < 0))) --q;  // round down, not toward zero
  return static_cast<double>(f == lang::BuiltinFn::kDiv ? q : x - y * q);
}

// The value of a builtin at `args` (one per parameter), with solver/ops.h's semantics.
double eval_builtin(const lang::BuiltinFunction& bf, const std::vector<double>& args,
                    const Expr& call) {
  if (auto op = op_of(bf.fn)) {
    if (solver::is_unary(*op)) return solver::apply_unary(*op, args[0]);
    if (*op == solver::Op::kPow) return solver::power(args[0], args[1]);
    return solver::apply_binary(*op, args[0], args[1]);
  }
  return int_division(bf.fn, args[0], args[1], call);
}

// A builtin in the expression graph. div and mod of two constants are computed exactly;
// otherwise div(a, b) is floor(a / b) and mod(a, b) is a - b * floor(a / b).
solver::ExprId lower_builtin(const lang::BuiltinFunction& bf,
                             const std::vector<solver::ExprId>& args, const Expr& call,
                             solver::ExprPool& pool) {
  if (auto op = op_of(bf.fn)) {
    if (solver::is_unary(*op)) return pool.unary(*op, args[0]);
    if (*op == solver::Op::kPow) return pool.pow(args[0], args[1]);
    return pool.binary(*op, args[0], args[1]);
  }
  auto a = pool.constant_value(args[0]);
  auto b = pool.constant_value(args[1]);
  if (a && b) return pool.constant(int_division(bf.fn, *a, *b, call));
  solver::ExprId q = pool.unary(solver::Op::kFloor, pool.div(args[0], args[1]));
  return bf.fn == lang::BuiltinFn::kDiv ? q : pool.sub(args[0], pool.mul(args[1], q));
}

using lang::Resolution;

// On a right limit, a step whose argument u is on one of its boundaries (a whole number
// for floor and ceil, 0 for sign; on_boundary with u's rate) takes its value at u a
// slope_step later (right_value_after): the side u moves into. floor(x) with x = 1 - 2e-16
// rising is 1 there, sign(x - 1) is 1, ceil(min(x, 1)) stays 1. Nothing (the plain value)
// when u is not on a boundary.
std::optional<double> step_right_limit(lang::BuiltinFn fn, double u, const Expr& arg,
                                       const Env& env, EvalContext& ctx) {
  if (fn != lang::BuiltinFn::kFloor && fn != lang::BuiltinFn::kCeil && fn != lang::BuiltinFn::kSign)
    return std::nullopt;
  if (!std::isfinite(u)) return std::nullopt;
  const double k = fn == lang::BuiltinFn::kSign ? 0.0 : std::nearbyint(u);
  if (std::abs(u - k) > kBoundaryTolerance * (1.0 + std::abs(u) + std::abs(k))) return std::nullopt;
  const double after = (*ctx.right_value_after)(arg, env);
  if (!std::isfinite(after) || !on_boundary(u, k, (after - u) / slope_step(ctx.t), ctx.t))
    return std::nullopt;
  // Only the side is taken from the later value (a fast argument may pass several steps
  // in a slope step): just above k, or just below it, or on it (a kink held it there).
  const int side = after > k ? 1 : (after < k ? -1 : 0);
  switch (fn) {
    case lang::BuiltinFn::kFloor:
      return side < 0 ? k - 1.0 : k;
    case lang::BuiltinFn::kCeil:
      return side > 0 ? k + 1.0 : k;
    default:
      return static_cast<double>(side);
  }
}

// A name the checker did not resolve reaches the runtime only through a defect.
RunError unresolved(const Expr& e) {
  return RunError(e.range,
                  fmt::format("internal error: '{}' was not resolved by the checker", e.text));
}

// The Env that holds a local: `depth` scopes up from `env`, as the checker counted them.
const Env& env_of_local(const Expr& e, const Env& env) {
  const Env* at = &env;
  for (int i = 0; i < e.resolution.depth && at != nullptr; ++i) at = at->parent.get();
  if (at == nullptr || e.resolution.slot < 0 ||
      static_cast<size_t>(e.resolution.slot) >= at->locals.size()) {
    throw unresolved(e);
  }
  return *at;
}

// The binding at `slot` of `members`, or a located internal error.
const Binding& member_at(const std::vector<Binding>& members, const Expr& e) {
  if (e.resolution.slot < 0 || static_cast<size_t>(e.resolution.slot) >= members.size()) {
    throw unresolved(e);
  }
  return members[static_cast<size_t>(e.resolution.slot)];
}

// The native function the checker resolved `callee` to (bound when the model was made), or
// null when none is available here (no registry: a constant such as a parameter's value).
const NativeFunction* native_function(const Expr& callee, const EvalContext& ctx) {
  // Bound once per model (Model::native_functions), so parameters evaluated while the
  // model is built (ctx.natives unset) can call them too.
  const auto& fns = ctx.model.native_functions;
  const int slot = callee.resolution.slot;
  return slot >= 0 && static_cast<size_t>(slot) < fns.size() ? fns[static_cast<size_t>(slot)]
                                                             : nullptr;
}

}  // namespace

solver::Op op_of(BinaryOp op) {
  switch (op) {
    case BinaryOp::kAdd:
      return solver::Op::kAdd;
    case BinaryOp::kSub:
      return solver::Op::kSub;
    case BinaryOp::kMul:
      return solver::Op::kMul;
    case BinaryOp::kDiv:
      return solver::Op::kDiv;
    case BinaryOp::kPow:
      return solver::Op::kPow;
    case BinaryOp::kEq:
      return solver::Op::kEq;
    case BinaryOp::kNe:
      return solver::Op::kNe;
    case BinaryOp::kLt:
      return solver::Op::kLt;
    case BinaryOp::kLe:
      return solver::Op::kLe;
    case BinaryOp::kGt:
      return solver::Op::kGt;
    case BinaryOp::kGe:
      return solver::Op::kGe;
    case BinaryOp::kAnd:
      return solver::Op::kAnd;
    case BinaryOp::kOr:
      return solver::Op::kOr;
  }
  return solver::Op::kAdd;
}

// The environment a function's body runs in: its owner object, and a slot for each
// parameter (bound by the caller).
Env function_env(const Ref& f, const Model& model) {
  Env fenv;
  fenv.self = f.object ? f.object : model.root;
  fenv.locals.resize(f.binding->node->params.size());
  return fenv;
}

std::vector<const Expr*> bind_call(const std::vector<lang::ParamSpec>& params,
                                   const std::vector<lang::Argument>& args,
                                   const lang::CallSite& site, bool model_error) {
  lang::BoundArguments bound = lang::bind_arguments(params, args, site);
  if (!bound.ok()) {
    const lang::ArgumentError& first = bound.errors.front();
    if (model_error) {
      ModelError err(first.where, first.message);
      err.notes = first.notes;
      throw err;
    }
    RunError err(first.where, first.message);
    err.notes = first.notes;
    throw err;
  }
  std::vector<const Expr*> out;
  for (const lang::Argument* a : bound.by_param) out.push_back(a ? a->value.get() : nullptr);
  return out;
}

namespace {

// The checker's binding of the call's arguments (Expr::bound_args), when it recorded one
// for `params` parameters. Every checked call has one; the binder below (the checker's
// rule, lang/arguments.h) is the fallback for a call that reaches here unchecked.
const std::vector<const Expr*>* checked_arguments(const Expr& call, size_t params) {
  return call.args_bound && call.bound_args.size() == params ? &call.bound_args : nullptr;
}

// True when every argument is positional and there is one per parameter: the binding is
// the identity, and the hot path of direct evaluation skips the binder (and its messages).
bool plain_call(const Expr& call, size_t params) {
  if (call.args.size() != params) return false;
  for (const auto& a : call.args) {
    if (!a.name.empty()) return false;
  }
  return true;
}

std::vector<const Expr*> plain_arguments(const Expr& call) {
  std::vector<const Expr*> out;
  out.reserve(call.args.size());
  for (const auto& a : call.args) out.push_back(a.value.get());
  return out;
}

// The arguments of a call of a native function, one per parameter, by name or position
// (native functions have no defaults: NativeRegistry::add_function refuses them).
std::vector<const Expr*> native_arguments(const NativeFunction& f, const Expr& call) {
  auto bound = [&] {
    if (const auto* checked = checked_arguments(call, f.decl.params.size())) return *checked;
    if (plain_call(call, f.decl.params.size())) return plain_arguments(call);
    return bind_call(lang::param_specs(f.decl.params), call.args,
                     {fmt::format("function '{}'", f.decl.name), call.range, {}, true});
  }();
  for (size_t i = 0; i < bound.size(); ++i) {
    if (bound[i] == nullptr) {  // a native object's function declared with a default
      throw RunError(call.range, fmt::format("not supported yet: the default of parameter '{}' "
                                             "of native function '{}'",
                                             f.decl.params[i].name, f.decl.name));
    }
  }
  return bound;
}

std::vector<const Expr*> builtin_arguments(const lang::BuiltinFunction& bf, const Expr& call) {
  if (const auto* checked = checked_arguments(call, bf.params.size())) return *checked;
  if (plain_call(call, bf.params.size())) return plain_arguments(call);
  return bind_call(lang::param_specs(bf.params), call.args,
                   {fmt::format("function '{}'", bf.name), call.range, {}, true});
}

std::vector<const Expr*> function_arguments(const lang::Node& fn, const Expr& call) {
  if (const auto* checked = checked_arguments(call, fn.params.size())) return *checked;
  if (plain_call(call, fn.params.size())) return plain_arguments(call);
  return bind_call(lang::param_specs(fn.params), call.args,
                   {fmt::format("function '{}'", fn.name), call.range, fn.name_range, true});
}

}  // namespace

// `obj.f` where obj is a native object: its bound function, else null.
const NativeFunction* native_member(const Expr& callee, const Env& env, EvalContext& ctx) {
  if (callee.kind != ExprKind::kMember) return nullptr;
  Ref base = resolve(*callee.a, env, ctx);
  if (base.kind != Ref::kObject || base.object == nullptr || !base.object->native) return nullptr;
  // The checker's slot for a native class's function is its index in the declaration,
  // the order the object bound its functions in when it was made.
  const auto& fns = base.object->native_functions;
  const int slot = callee.resolution.slot;
  const NativeFunction* f = slot >= 0 && static_cast<size_t>(slot) < fns.size()
                                ? fns[static_cast<size_t>(slot)]
                                : nullptr;
  if (f == nullptr) {
    throw RunError(callee.name_range,
                   fmt::format("'{}' has no function '{}'", base.object->path, callee.text));
  }
  return f;
}

Ref resolve(const Expr& e, const Env& env, EvalContext& ctx) {
  switch (e.kind) {
    case ExprKind::kName: {
      // Where the checker found the name: an index walk, no lookup by string.
      switch (e.resolution.kind) {
        case Resolution::kLocal:
          return from_binding(env_of_local(e, env).locals[static_cast<size_t>(e.resolution.slot)]);
        case Resolution::kSelf:
          if (env.self == nullptr) throw unresolved(e);
          return from_binding(member_at(env.self->members, e));
        case Resolution::kGlobal:
          return from_binding(member_at(ctx.model.root->members, e));
        case Resolution::kTime:
          return Ref{Ref::kTime};
        case Resolution::kBlockLocal:
          throw RunError(e.range,
                         "not supported yet: declarations inside a block at run time (use "
                         "'new x in ...' for local variables)");
        case Resolution::kBuiltin:
        case Resolution::kNative:
        case Resolution::kPrev:
        case Resolution::kPrint:
        case Resolution::kError:
          return {};  // a function name: callers handle calls before they resolve
        case Resolution::kMember:
        case Resolution::kUnresolved:
          break;
      }
      throw unresolved(e);
    }
    case ExprKind::kMember: {
      Ref base = resolve(*e.a, env, ctx);
      if (base.kind != Ref::kObject || base.object == nullptr) return {};
      // The slot of the member in the static class of `a`, which is the same in any
      // subclass; a native object holds no members (its functions: native_member).
      const auto& members = base.object->members;
      const int slot = e.resolution.slot;
      if (e.resolution.kind != Resolution::kMember || slot < 0 ||
          static_cast<size_t>(slot) >= members.size()) {
        if (base.object->native) return {};
        throw unresolved(e);
      }
      return from_binding(members[static_cast<size_t>(slot)]);
    }
    case ExprKind::kIndex: {
      Ref base = resolve(*e.a, env, ctx);
      if (base.kind == Ref::kVarArray) {
        auto i = index_value(*e.b, env, ctx, base.binding->vars.size());
        Ref r{Ref::kVar};
        r.var = base.binding->vars[static_cast<size_t>(i)];
        return r;
      }
      if (base.kind == Ref::kObjArray) {
        auto i = index_value(*e.b, env, ctx, base.binding->objects.size());
        Ref r{Ref::kObject};
        r.object = base.binding->objects[static_cast<size_t>(i)];
        return r;
      }
      return {};
    }
    default:
      return {};
  }
}

// A native function's failure at a converged state (a terrain query off the map) is a run
// error at the call, naming the function and its object.
double call_native(const NativeFunction& f, const std::vector<double>& args, const Expr& call,
                   const std::string& who) {
  try {
    return f.value(args.data());
  } catch (const RunError&) {
    throw;
  } catch (const std::exception& ex) {
    throw RunError(call.range, fmt::format("{}: {}", who, ex.what()));
  }
}

std::optional<std::string> string_value(const Expr& e, const Env& env, EvalContext& ctx) {
  if (e.kind == ExprKind::kString) return e.text;
  if (e.kind == ExprKind::kConditional && e.type == lang::TypeKind::kString) {
    return string_value(eval(*e.a, env, ctx) != 0.0 ? *e.b : *e.c, env, ctx);
  }
  if (e.kind != ExprKind::kName && e.kind != ExprKind::kMember) return std::nullopt;
  Ref r = resolve(e, env, ctx);
  if (r.kind != Ref::kString) return std::nullopt;
  return r.binding->text;
}

std::string print_text(const Expr& e, const Env& env, EvalContext& ctx) {
  if (auto s = string_value(e, env, ctx)) return *s;
  double v = eval(e, env, ctx);
  if (is_bool(e, env, ctx)) return v != 0.0 ? "true" : "false";
  if (e.int_typed()) return fmt::format("{}", static_cast<long long>(v));  // eval checked it
  return fmt::format("{:.10g}", v + 0.0);
}

bool is_bool(const Expr& e, const Env& env, EvalContext& ctx) {
  // The checker typed every expression it saw: use that, not a guess from the syntax.
  if (e.type != lang::TypeKind::kError) return e.type == lang::TypeKind::kBool;
  switch (e.kind) {
    case ExprKind::kBool:
      return true;
    case ExprKind::kUnary:
      return e.unary_op == UnaryOp::kNot;
    case ExprKind::kBinary:
      return e.binary_op >= BinaryOp::kEq;  // comparisons and logical operators
    case ExprKind::kConditional:
      return is_bool(*e.b, env, ctx);
    case ExprKind::kName:
    case ExprKind::kMember:
    case ExprKind::kIndex: {
      Ref r = resolve(e, env, ctx);
      return r.kind == Ref::kVar &&
             ctx.model.vars[static_cast<size_t>(r.var)].type == lang::TypeKind::kBool;
    }
    case ExprKind::kCall:
      if (e.a->resolution.kind == Resolution::kPrev && e.args.size() == 1) {
        return is_bool(*e.args[0].value, env, ctx);
      }
      return false;
    default:
      return false;
  }
}

namespace {

// The error for an int-typed expression whose value is not an int (lang::is_int_value).
RunError not_an_int(const Expr& e, double v, const Env& env, EvalContext& ctx) {
  if (e.kind == ExprKind::kName || e.kind == ExprKind::kMember || e.kind == ExprKind::kIndex) {
    Ref r = resolve(e, env, ctx);
    if (r.kind == Ref::kVar) {
      return RunError(e.range, fmt::format("int variable '{}' holds {}, which is not an int (an "
                                           "equation gave it a real: use floor, ceil, div or "
                                           "mod)",
                                           ctx.model.vars[static_cast<size_t>(r.var)].path, v));
    }
  }
  if (std::isfinite(v) && std::floor(v) == v) {
    return RunError(e.range, fmt::format("int overflow: this int expression is {}, beyond the "
                                         "int range (+-{}, 2^53 - 1)",
                                         v, static_cast<long long>(lang::kMaxInt)));
  }
  return RunError(e.range, fmt::format("this int expression is {}, which is not an int", v));
}

}  // namespace

DerivativeRef derivative_ref(const Model& model, int var, int order,
                             const lang::SourceRange& where) {
  int v = var;
  for (int k = 1; k <= order; ++k) {
    int next = model.vars[static_cast<size_t>(v)].derivative_var;
    if (next < 0) {
      if (k == order) return {v, true};
      throw RunError(where, fmt::format("the derivative of order {} of {} has no variable "
                                        "(the checker made none)",
                                        order, model.vars[static_cast<size_t>(var)].path));
    }
    v = next;
  }
  return {v, false};
}

namespace {

// The variable prev() reads: x, or for prev(x') the variable that holds x'.
int prev_variable(const Expr& arg, const Env& env, EvalContext& ctx,
                  const lang::SourceRange& where) {
  if (arg.kind == ExprKind::kDerivative) {
    Ref r = resolve(*arg.a, env, ctx);
    if (r.kind != Ref::kVar) throw RunError(where, "prev() needs a variable");
    DerivativeRef d = derivative_ref(ctx.model, r.var, arg.derivative_order, arg.range);
    if (d.der) {
      throw RunError(where,
                     "prev() of this derivative needs a variable for it (the checker "
                     "made none)");
    }
    return d.var;
  }
  Ref r = resolve(arg, env, ctx);
  if (r.kind != Ref::kVar) throw RunError(where, "prev() needs a variable");
  return r.var;
}

double eval_unchecked(const Expr& e, const Env& env, EvalContext& ctx);

}  // namespace

// Whether `e` reads a rate that is no variable of its own (x' with no x'' in the model):
// slope() does not know its rate and takes it as 0.
static bool reads_unstated_rate(const Expr& e, const Env& env, EvalContext& ctx) {
  if (e.kind == ExprKind::kDerivative) {
    try {
      Ref r = resolve(*e.a, env, ctx);
      return r.kind == Ref::kVar &&
             derivative_ref(ctx.model, r.var, e.derivative_order, e.range).der;
    } catch (const RunError&) {
      return false;
    }
  }
  for (const auto* x : {e.a.get(), e.b.get(), e.c.get()}) {
    if (x && reads_unstated_rate(*x, env, ctx)) return true;
  }
  for (const auto& arg : e.args) {
    if (reads_unstated_rate(*arg.value, env, ctx)) return true;
  }
  return false;
}

double eval(const Expr& e, const Env& env, EvalContext& ctx) {
  double v = eval_unchecked(e, env, ctx);
  if (e.int_typed() && !lang::is_int_value(v)) throw not_an_int(e, v, env, ctx);
  return v;
}

namespace {

double eval_unchecked(const Expr& e, const Env& env, EvalContext& ctx) {
  auto need_variable_free = [&](const char* what) {
    if (ctx.constant_only) {
      throw ModelError(e.range, fmt::format("{} cannot be used here: this value must be a "
                                            "constant (parameters and numbers only)",
                                            what));
    }
  };
  switch (e.kind) {
    case ExprKind::kNumber:
      return e.number;
    case ExprKind::kBool:
      return e.boolean ? 1.0 : 0.0;
    case ExprKind::kString:
      throw RunError(e.range, "a string has no numeric value");
    case ExprKind::kName:
    case ExprKind::kMember:
    case ExprKind::kIndex: {
      Ref r = resolve(e, env, ctx);
      switch (r.kind) {
        case Ref::kConst:
          return r.value;
        case Ref::kVar:
          need_variable_free("a variable");
          return ctx.model.vars[static_cast<size_t>(r.var)].value;
        case Ref::kTime:
          need_variable_free("time");
          return ctx.t;
        case Ref::kString:
          throw RunError(e.range, "a string has no numeric value");
        default:
          throw RunError(e.range, "this name has no numeric value at run time");
      }
    }
    case ExprKind::kDerivative: {
      need_variable_free("a derivative");
      Ref r = resolve(*e.a, env, ctx);
      if (r.kind != Ref::kVar) throw RunError(e.range, "only a variable has a derivative");
      DerivativeRef d = derivative_ref(ctx.model, r.var, e.derivative_order, e.range);
      const Variable& x = ctx.model.vars[static_cast<size_t>(d.var)];
      return d.der ? x.deriv : x.value;
    }
    case ExprKind::kUnary: {
      double a = eval(*e.a, env, ctx);
      switch (e.unary_op) {
        case UnaryOp::kNeg:
          return solver::apply_unary(solver::Op::kNeg, a);
        case UnaryOp::kPlus:
          return a;
        case UnaryOp::kNot:
          return solver::apply_unary(solver::Op::kNot, a);
      }
      return a;
    }
    case ExprKind::kBinary: {
      if (e.binary_op == BinaryOp::kAnd) {
        return eval_bool(*e.a, env, ctx) && eval_bool(*e.b, env, ctx) ? 1.0 : 0.0;
      }
      if (e.binary_op == BinaryOp::kOr) {
        return eval_bool(*e.a, env, ctx) || eval_bool(*e.b, env, ctx) ? 1.0 : 0.0;
      }
      double a = eval(*e.a, env, ctx);
      double b = eval(*e.b, env, ctx);
      const solver::Op op = op_of(e.binary_op);
      if (e.binary_op < BinaryOp::kEq) {
        return op == solver::Op::kPow ? solver::power(a, b) : solver::apply_binary(op, a, b);
      }
      // A comparison: solver/ops.h's, so `1e308 * 10 == 1e308 * 10` holds here as in an
      // equation's tape, except on a boundary:
      // - a root that caused this instant, while g = a - b keeps its value at the root
      //   (within rounding), is judged as the root left it: an equality holds, an
      //   inequality by the direction IDA saw g cross;
      // - on the right limit, a comparison within kBoundaryTolerance of its boundary (the
      //   rounding a reset or a located root leaves), or a root of the instant just past
      //   that kept its value there (zero_atoms), is judged by the sign of dg/dt (0: as
      //   exactly on it).
      if (std::isnan(a) || std::isnan(b)) {
        // A NaN compares false with everything: a guard on it would silently take its else
        // branch.
        throw RunError(e.range, fmt::format("at t = {}: this comparison has an operand that is "
                                            "not a number (NaN: {} {} {}); the condition is "
                                            "undefined",
                                            ctx.t, a, lang::to_string(e.binary_op), b));
      }
      // Ints are exact (docs/language.md, whole numbers up to 2^53 - 1): no boundary to
      // judge (the boundary tolerance made 10^15 + 1 == 10^15 hold).
      if (e.a->int_typed() && e.b->int_typed()) return solver::apply_binary(op, a, b);
      bool equality = e.binary_op == BinaryOp::kEq || e.binary_op == BinaryOp::kNe;
      bool at_root = false;
      int root_direction = 0;  // a root of the instant just past: the direction it crossed in
      if (ctx.zero_atoms != nullptr) {
        auto z = ctx.zero_atoms->find({&e, &env});
        // Unchanged: within rounding or the root's location error (a reset to the value it
        // had at the exact root: 1.5 onto 1.5 - 9e-16, 0.5 onto 0.5 + 4e-14 rising).
        auto unchanged = [&](double g0) {
          double d = std::abs(a - b - g0);
          if (d <= kRoundingTolerance * (1.0 + std::abs(a) + std::abs(b))) return true;
          if (d <= z->second.rate_tolerance) return true;
          const auto* sl = ctx.boundary_slope != nullptr ? ctx.boundary_slope : ctx.right_slope;
          return sl != nullptr && d <= kBoundaryTolerance * (1.0 + std::abs(a) + std::abs(b)) &&
                 d <= std::abs((*sl)(e, env)) * kRootLocationTime * (1.0 + std::abs(ctx.t));
        };
        if (z != ctx.zero_atoms->end() && unchanged(z->second.g)) {
          if (ctx.right_slope == nullptr) {
            return solver::apply_binary(
                op,
                equality && !z->second.right_limit ? 0.0 : static_cast<double>(z->second.direction),
                0.0);
          }
          // On the right limit of that instant: on its boundary (if it is near it at all:
          // a root's g read through prev() during the interval is not g).
          at_root = z->second.at_root ||
                    std::abs(a - b) <= kBoundaryTolerance * (1.0 + std::abs(a) + std::abs(b));
          root_direction = z->second.direction;
        }
      }
      // - at an instant, any other comparison on its boundary is judged as exactly on it.
      if (ctx.boundary_slope != nullptr && a != b &&
          std::abs(a - b) <= kBoundaryTolerance * (1.0 + std::abs(a) + std::abs(b)) &&
          near_boundary_at_instant(a, b, (*ctx.boundary_slope)(e, env), ctx.t, ctx.root_located)) {
        return solver::apply_binary(op, 0.0, 0.0);
      }
      if (ctx.right_slope != nullptr && (!equality || ctx.slope_for_equality) &&
          (at_root || std::abs(a - b) <= kBoundaryTolerance * (1.0 + std::abs(a) + std::abs(b)))) {
        double sl = (*ctx.right_slope)(e, env);
        // A root over a rate that is no variable of its own (x' = sin(t)): its slope is not
        // known (0 here); the root's direction says where it went (judged on the boundary,
        // `x' < -0.5` was false just after it fired, and fired again at the crossing back).
        if (at_root && sl == 0.0 && root_direction != 0 && reads_unstated_rate(e, env, ctx))
          return solver::apply_binary(op, static_cast<double>(root_direction), 0.0);
        if (at_root || on_boundary(a, b, sl, ctx.t)) return solver::apply_binary(op, sl, 0.0);
      }
      return solver::apply_binary(op, a, b);
    }
    case ExprKind::kConditional:
      return eval_bool(*e.a, env, ctx) ? eval(*e.b, env, ctx) : eval(*e.c, env, ctx);
    case ExprKind::kSum: {
      auto [lo, hi] = range_bounds(*e.a, *e.b, env, ctx, e.range);
      double s = 0.0;
      // The index is the only local of the sum's Env; its body sees the enclosing
      // environment through the parent chain.
      Env inner;
      inner.self = env.self;
      inner.parent = std::shared_ptr<const Env>(std::shared_ptr<const Env>{}, &env);
      inner.locals.resize(1);
      for (double i = lo; i <= hi; i += 1.0) {
        inner.locals[0] = Binding::constant(i);
        s += eval(*e.c, inner, ctx);
      }
      return s;
    }
    case ExprKind::kCall: {
      const Expr& callee = *e.a;
      const Resolution& rc = callee.resolution;
      if (rc.kind == Resolution::kPrev) {
        need_variable_free("prev()");
        int v = prev_variable(*e.args[0].value, env, ctx, e.range);
        return ctx.model.vars[static_cast<size_t>(v)].left;
      }
      if (rc.kind == Resolution::kBuiltin && rc.builtin != nullptr) {
        std::vector<double> args;
        const auto arg_exprs = builtin_arguments(*rc.builtin, e);
        for (const Expr* a : arg_exprs) args.push_back(eval(*a, env, ctx));
        if (ctx.right_value_after != nullptr && args.size() == 1) {
          if (auto v = step_right_limit(rc.builtin->fn, args[0], *arg_exprs[0], env, ctx))
            return *v;
        }
        return eval_builtin(*rc.builtin, args, e);
      }
      if (rc.kind == Resolution::kNative) {
        if (const NativeFunction* f = native_function(callee, ctx)) {
          std::vector<double> args;
          for (const Expr* a : native_arguments(*f, e)) args.push_back(eval(*a, env, ctx));
          return call_native(*f, args, e, callee.text);
        }
        throw RunError(callee.range, fmt::format("unknown function '{}'", callee.text));
      }
      if (const NativeFunction* nf = native_member(callee, env, ctx)) {
        std::vector<double> args;
        for (const Expr* a : native_arguments(*nf, e)) args.push_back(eval(*a, env, ctx));
        std::string who = callee.text;
        if (callee.kind == ExprKind::kMember) {
          Ref obj = resolve(*callee.a, env, ctx);
          if (obj.kind == Ref::kObject && obj.object != nullptr)
            who = obj.object->path + "." + callee.text;
        }
        return call_native(*nf, args, e, who);
      }
      Ref f = resolve(callee, env, ctx);
      if (f.kind != Ref::kFunction) {
        throw RunError(callee.range, "only a function has a value when called");
      }
      const lang::Node& fn = *f.binding->node;
      Env fenv = function_env(f, ctx.model);
      auto bound = function_arguments(fn, e);
      for (size_t i = 0; i < fn.params.size(); ++i) {
        // A default sees the parameters before it (already bound in fenv).
        double v =
            bound[i] ? eval(*bound[i], env, ctx) : eval(*fn.params[i].default_value, fenv, ctx);
        fenv.locals[i] = Binding::constant(v);
      }
      if (ctx.right_value_after == nullptr || ctx.after_envs == nullptr)
        return eval(*fn.expr, fenv, ctx);
      // On a right limit: the same Env with each argument a slope step later (a default
      // keeps its value), for the steps in the body (step_right_limit).
      Env after = fenv;
      for (size_t i = 0; i < fn.params.size(); ++i) {
        if (bound[i] && fenv.locals[i].kind == Binding::kConst)
          after.locals[i] = Binding::constant((*ctx.right_value_after)(*bound[i], env));
      }
      ctx.after_envs->push_back({&fenv, &after});
      struct Pop {
        std::vector<std::pair<const Env*, const Env*>>* v;
        ~Pop() { v->pop_back(); }
      } pop{ctx.after_envs};
      return eval(*fn.expr, fenv, ctx);
    }
  }
  return NAN;
}

solver::ExprId lower_unchecked(const Expr& e, const Env& env, LowerContext& lc);

}  // namespace

bool eval_bool(const Expr& e, const Env& env, EvalContext& ctx) { return eval(e, env, ctx) != 0.0; }

// An int-typed part of an equation that folds to a constant is checked like a direct
// evaluation (`n = 9007199254740991 + 1` is an overflow, not 2^53).
solver::ExprId lower(const Expr& e, const Env& env, LowerContext& lc) {
  solver::ExprId id = lower_unchecked(e, env, lc);
  if (e.int_typed()) {
    if (auto k = lc.pool.constant_value(id); k && !lang::is_int_value(*k)) {
      throw not_an_int(e, *k, env, lc.eval);
    }
  }
  return id;
}

namespace {

solver::ExprId lower_unchecked(const Expr& e, const Env& env, LowerContext& lc) {
  auto& pool = lc.pool;
  auto& ctx = lc.eval;
  switch (e.kind) {
    case ExprKind::kNumber:
      return pool.constant(e.number);
    case ExprKind::kBool:
      return pool.constant(e.boolean ? 1.0 : 0.0);
    case ExprKind::kString:
      throw RunError(e.range, "a string cannot be part of an equation");
    case ExprKind::kName:
    case ExprKind::kMember:
    case ExprKind::kIndex: {
      if (e.kind == ExprKind::kName && !lc.subst.empty() &&
          e.resolution.kind == Resolution::kLocal) {
        // A parameter of the function being inlined stands for its lowered argument.
        const auto& top = lc.subst.back();
        const Env& at = env_of_local(e, env);
        const auto slot = static_cast<size_t>(e.resolution.slot);
        if (&at == top.env && slot < top.params.size() && top.params[slot]) {
          return *top.params[slot];
        }
      }
      Ref r = resolve(e, env, ctx);
      switch (r.kind) {
        case Ref::kConst:
          return pool.constant(r.value);
        case Ref::kVar:
          return lc.value(r.var);
        case Ref::kTime:
          return pool.time();
        default:
          throw RunError(e.range, "this name has no numeric value in an equation");
      }
    }
    case ExprKind::kDerivative: {
      Ref r = resolve(*e.a, env, ctx);
      if (r.kind != Ref::kVar) throw RunError(e.range, "only a variable has a derivative");
      DerivativeRef d = derivative_ref(ctx.model, r.var, e.derivative_order, e.range);
      return d.der ? lc.deriv(d.var) : lc.value(d.var);
    }
    case ExprKind::kUnary: {
      auto a = lower(*e.a, env, lc);
      switch (e.unary_op) {
        case UnaryOp::kNeg:
          return pool.neg(a);
        case UnaryOp::kPlus:
          return a;
        case UnaryOp::kNot:
          return pool.unary(solver::Op::kNot, a);
      }
      return a;
    }
    case ExprKind::kBinary: {
      auto a = lower(*e.a, env, lc);
      auto b = lower(*e.b, env, lc);
      switch (e.binary_op) {
        case BinaryOp::kAdd:
          return pool.add(a, b);
        case BinaryOp::kSub:
          return pool.sub(a, b);
        case BinaryOp::kMul:
          return pool.mul(a, b);
        case BinaryOp::kDiv:
          return pool.div(a, b);
        case BinaryOp::kPow:
          return pool.pow(a, b);
        case BinaryOp::kEq:
          return pool.binary(solver::Op::kEq, a, b);
        case BinaryOp::kNe:
          return pool.binary(solver::Op::kNe, a, b);
        case BinaryOp::kLt:
          return pool.binary(solver::Op::kLt, a, b);
        case BinaryOp::kLe:
          return pool.binary(solver::Op::kLe, a, b);
        case BinaryOp::kGt:
          return pool.binary(solver::Op::kGt, a, b);
        case BinaryOp::kGe:
          return pool.binary(solver::Op::kGe, a, b);
        case BinaryOp::kAnd:
          return pool.binary(solver::Op::kAnd, a, b);
        case BinaryOp::kOr:
          return pool.binary(solver::Op::kOr, a, b);
      }
      return a;
    }
    case ExprKind::kConditional:
      return pool.select(lower(*e.a, env, lc), lower(*e.b, env, lc), lower(*e.c, env, lc));
    case ExprKind::kSum: {
      auto [lo, hi] = range_bounds(*e.a, *e.b, env, ctx, e.range);
      solver::ExprId s = pool.zero();
      for (double i = lo; i <= hi; i += 1.0) {
        Env inner;
        inner.self = env.self;
        inner.parent = std::shared_ptr<const Env>(std::shared_ptr<const Env>{}, &env);
        inner.locals.assign(1, Binding::constant(i));  // the index, the Env's only slot
        s = pool.add(s, lower(*e.c, inner, lc));
      }
      return s;
    }
    case ExprKind::kCall: {
      const Expr& callee = *e.a;
      const Resolution& rc = callee.resolution;
      if (rc.kind == Resolution::kPrev) {
        return lc.prev(prev_variable(*e.args[0].value, env, ctx, e.range));
      }
      if (rc.kind == Resolution::kBuiltin && rc.builtin != nullptr) {
        std::vector<solver::ExprId> args;
        for (const Expr* a : builtin_arguments(*rc.builtin, e)) args.push_back(lower(*a, env, lc));
        return lower_builtin(*rc.builtin, args, e, pool);
      }
      if (rc.kind == Resolution::kNative) {
        const std::string& n = callee.text;
        if (const NativeFunction* f = native_function(callee, ctx)) {
          // The expression pool shares one function per native (its table is keyed by name).
          auto id = pool.find_function(n);
          int fid = id ? *id
                       : pool.register_function(solver::NativeFunction{
                             n, static_cast<int>(f->arity()), f->value, f->gradient, f->pieces});
          std::vector<solver::ExprId> args;
          for (const Expr* a : native_arguments(*f, e)) args.push_back(lower(*a, env, lc));
          return pool.call(fid, args);
        }
        throw RunError(callee.range, fmt::format("unknown function '{}'", n));
      }
      if (const NativeFunction* nf = native_member(callee, env, ctx)) {
        Ref base = resolve(*callee.a, env, ctx);
        std::string key = base.object->path + "." + callee.text;
        auto id = pool.find_function(key);
        int fid =
            id ? *id
               : pool.register_function(solver::NativeFunction{
                     key, static_cast<int>(nf->arity()), nf->value, nf->gradient, nf->pieces});
        std::vector<solver::ExprId> args;
        for (const Expr* a : native_arguments(*nf, e)) args.push_back(lower(*a, env, lc));
        return pool.call(fid, args);
      }
      Ref f = resolve(callee, env, ctx);
      if (f.kind != Ref::kFunction) {
        throw RunError(callee.range, "only a function has a value when called");
      }
      // Inline the function: each parameter stands for its lowered argument.
      const lang::Node& fn = *f.binding->node;
      Env fenv = function_env(f, ctx.model);
      LowerContext::Subst subst{&fenv,
                                std::vector<std::optional<solver::ExprId>>(fn.params.size())};
      // Each parameter stands for its lowered argument; a constant argument is also bound
      // as a constant, so the body can use it where a number is needed (an index, a sum's
      // bounds). Defaults see the parameters before them.
      // Arguments are lowered in the caller's context (before this call's substitution
      // is pushed); defaults afterwards, in the function's, seeing the parameters before.
      std::vector<std::optional<solver::ExprId>> ids(fn.params.size());
      auto bound = function_arguments(fn, e);
      for (size_t i = 0; i < fn.params.size(); ++i) {
        if (bound[i]) ids[i] = lower(*bound[i], env, lc);
      }
      lc.subst.push_back(std::move(subst));
      for (size_t i = 0; i < fn.params.size(); ++i) {
        solver::ExprId id = ids[i] ? *ids[i] : lower(*fn.params[i].default_value, fenv, lc);
        lc.subst.back().params[i] = id;
        if (auto k = lc.pool.constant_value(id)) fenv.locals[i] = Binding::constant(*k);
      }
      auto result = lower(*fn.expr, fenv, lc);
      lc.subst.pop_back();
      return result;
    }
  }
  return pool.zero();
}

}  // namespace

bool atom_before(const Atom& x, const Atom& y) {
  const lang::SourceRange &rx = x.first->range, &ry = y.first->range;
  auto key = [](const lang::SourceRange& r) {
    return std::tuple(r.file, r.begin.line, r.begin.column, r.end.line, r.end.column);
  };
  if (key(rx) != key(ry)) return key(rx) < key(ry);
  auto path = [](const Atom& a) -> const std::string& {
    static const std::string none;
    return a.second && a.second->self ? a.second->self->path : none;
  };
  return path(x) < path(y);
}

bool near_boundary_at_instant(double a, double b, double slope, double t, bool root_located) {
  double g = std::abs(a - b), scale = 1.0 + std::abs(a) + std::abs(b);
  if (g > kBoundaryTolerance * scale) return false;
  return g <= kRoundingTolerance * scale || (slope == 0.0 && g <= kHeldTolerance * scale) ||
         (root_located && g <= std::abs(slope) * kRootLocationTime * (1.0 + std::abs(t)));
}

bool on_boundary(double a, double b, double slope, double t) {
  double g = std::abs(a - b), scale = 1.0 + std::abs(a) + std::abs(b);
  if (g > kBoundaryTolerance * scale) return false;
  return g <= kRoundingTolerance * scale || (slope == 0.0 && g <= kHeldTolerance * scale) ||
         g <= std::abs(slope) * kCatchUpTime * (1.0 + std::abs(t));
}

std::pair<double, double> range_bounds(const Expr& lo_e, const Expr& hi_e, const Env& env,
                                       EvalContext& ctx, const lang::SourceRange& where) {
  double lo = eval(lo_e, env, ctx), hi = eval(hi_e, env, ctx);
  if (!lang::is_int_value(lo) || !lang::is_int_value(hi)) {
    throw RunError(
        where, fmt::format("the bounds of a range must be whole numbers, found {}..{}", lo, hi));
  }
  if (hi - lo + 1 > lang::kMaxElements) {
    throw RunError(where, fmt::format("the range {}..{} has {} indexes; the limit is {} "
                                      "(docs/language.md, Limits)",
                                      lo, hi, hi - lo + 1, lang::kMaxElements));
  }
  return {lo, hi};
}

void for_each_atom(const Expr& e, const std::function<void(const Expr&)>& f) {
  auto bool_operand = [](const Expr& x) { return x.type == lang::TypeKind::kBool; };
  switch (e.kind) {
    case ExprKind::kBinary:
      if (e.binary_op == BinaryOp::kAnd || e.binary_op == BinaryOp::kOr ||
          ((e.binary_op == BinaryOp::kEq || e.binary_op == BinaryOp::kNe) &&
           (bool_operand(*e.a) || bool_operand(*e.b)))) {
        // `flag = x > 1` and `p == (x < 0)` compare truth values: the atoms are inside.
        for_each_atom(*e.a, f);
        for_each_atom(*e.b, f);
      } else if (e.binary_op >= BinaryOp::kEq) {
        f(e);
      }
      break;
    case ExprKind::kUnary:
      if (e.unary_op == UnaryOp::kNot) for_each_atom(*e.a, f);
      break;
    case ExprKind::kConditional:
      for_each_atom(*e.a, f);
      for_each_atom(*e.b, f);
      for_each_atom(*e.c, f);
      break;
    default:
      break;
  }
}

}  // namespace hcc::runtime
