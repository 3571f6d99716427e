#include "runtime/evaluator.h"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <optional>

namespace hcc::runtime {

using lang::BinaryOp;
using lang::Expr;
using lang::ExprKind;
using lang::UnaryOp;

namespace {

Ref from_binding(const Binding& b) {
  Ref r;
  r.binding = &b;
  switch (b.kind) {
    case Binding::kVar:
      r.kind = Ref::kVar;
      r.var = b.var;
      break;
    case Binding::kConst:
      r.kind = Ref::kConst;
      r.value = b.value;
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

double math1(const std::string& n, double a) {
  if (n == "sin") return std::sin(a);
  if (n == "cos") return std::cos(a);
  if (n == "tan") return std::tan(a);
  if (n == "asin") return std::asin(a);
  if (n == "acos") return std::acos(a);
  if (n == "atan") return std::atan(a);
  if (n == "exp") return std::exp(a);
  if (n == "log") return std::log(a);
  if (n == "log10") return std::log10(a);
  if (n == "sqrt") return std::sqrt(a);
  if (n == "abs") return std::abs(a);
  if (n == "floor") return std::floor(a);
  if (n == "ceil") return std::ceil(a);
  if (n == "sign") return a > 0 ? 1.0 : (a < 0 ? -1.0 : 0.0);
  if (n == "sinh") return std::sinh(a);
  if (n == "cosh") return std::cosh(a);
  if (n == "tanh") return std::tanh(a);
  return NAN;
}

double math2(const std::string& n, double a, double b) {
  if (n == "atan2") return std::atan2(a, b);
  if (n == "min") return std::min(a, b);
  if (n == "max") return std::max(a, b);
  if (n == "hypot") return std::hypot(a, b);
  if (n == "pow") return std::pow(a, b);
  return NAN;
}

const std::map<std::string, solver::Op>& unary_ops() {
  static const std::map<std::string, solver::Op> m = {
      {"sin", solver::Op::kSin},   {"cos", solver::Op::kCos},   {"tan", solver::Op::kTan},
      {"asin", solver::Op::kAsin}, {"acos", solver::Op::kAcos}, {"atan", solver::Op::kAtan},
      {"exp", solver::Op::kExp},   {"log", solver::Op::kLog},   {"log10", solver::Op::kLog10},
      {"sqrt", solver::Op::kSqrt}, {"abs", solver::Op::kAbs},   {"floor", solver::Op::kFloor},
      {"ceil", solver::Op::kCeil}, {"sign", solver::Op::kSign}, {"sinh", solver::Op::kSinh},
      {"cosh", solver::Op::kCosh}, {"tanh", solver::Op::kTanh}};
  return m;
}

const std::map<std::string, solver::Op>& binary_ops() {
  static const std::map<std::string, solver::Op> m = {{"atan2", solver::Op::kAtan2},
                                                      {"min", solver::Op::kMin},
                                                      {"max", solver::Op::kMax},
                                                      {"hypot", solver::Op::kHypot},
                                                      {"pow", solver::Op::kPow}};
  return m;
}

// The environment a function's body runs in: its owner object, parameters bound.
Env function_env(const Ref& f, const Model& model) {
  Env fenv;
  fenv.self = f.object ? f.object : model.root;
  return fenv;
}

}  // namespace

// The argument a call passes for parameter i of `fn` (positional or named), else null.
const Expr* function_argument(const lang::Node& fn, size_t i, const Expr& call) {
  const Expr* arg = nullptr;
  if (i < call.args.size() && call.args[i].name.empty()) arg = call.args[i].value.get();
  for (const auto& a : call.args) {
    if (a.name == fn.params[i].name) arg = a.value.get();
  }
  return arg;
}

// `obj.f` where obj is a native object: its bound function, else null.
const NativeFunction* native_member(const Expr& callee, const Env& env, EvalContext& ctx) {
  if (callee.kind != ExprKind::kMember) return nullptr;
  Ref base = resolve(*callee.a, env, ctx);
  if (base.kind != Ref::kObject || base.object == nullptr || !base.object->native) return nullptr;
  const NativeFunction* f = base.object->native->function(callee.text);
  if (f == nullptr) {
    throw RunError(callee.name_range,
                   fmt::format("'{}' has no function '{}'", base.object->path, callee.text));
  }
  return f;
}

Ref resolve(const Expr& e, const Env& env, EvalContext& ctx) {
  switch (e.kind) {
    case ExprKind::kName: {
      if (const Binding* b = ctx.model.lookup(env, e.text)) return from_binding(*b);
      if (e.text == "time") return Ref{Ref::kTime};
      return {};
    }
    case ExprKind::kMember: {
      Ref base = resolve(*e.a, env, ctx);
      if (base.kind != Ref::kObject || base.object == nullptr) return {};
      auto it = base.object->members.find(e.text);
      if (it == base.object->members.end()) return {};
      return from_binding(it->second);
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

bool is_bool(const Expr& e, const Env& env, EvalContext& ctx) {
  // The checker typed every expression it saw: use that, not a guess from the syntax.
  if (ctx.model.checked != nullptr) {
    lang::TypeKind k = ctx.model.checked->type_of(e);
    if (k != lang::TypeKind::kError) return k == lang::TypeKind::kBool;
  }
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
      if (e.a->kind == ExprKind::kName && e.a->text == "prev" && e.args.size() == 1) {
        return is_bool(*e.args[0].value, env, ctx);
      }
      return false;
    default:
      return false;
  }
}

double eval(const Expr& e, const Env& env, EvalContext& ctx) {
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
        default:
          throw RunError(e.range, "this name has no numeric value at run time");
      }
    }
    case ExprKind::kDerivative: {
      need_variable_free("a derivative");
      Ref r = resolve(*e.a, env, ctx);
      if (r.kind != Ref::kVar) throw RunError(e.range, "only a variable has a derivative");
      return ctx.model.vars[static_cast<size_t>(r.var)].deriv;
    }
    case ExprKind::kUnary: {
      double a = eval(*e.a, env, ctx);
      switch (e.unary_op) {
        case UnaryOp::kNeg:
          return -a;
        case UnaryOp::kPlus:
          return a;
        case UnaryOp::kNot:
          return a != 0.0 ? 0.0 : 1.0;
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
      double d = a - b;
      if (ctx.zero_atoms != nullptr) {
        auto z = ctx.zero_atoms->find({&e, &env});
        if (z != ctx.zero_atoms->end() && d == z->second.g) {
          bool equality = e.binary_op == BinaryOp::kEq || e.binary_op == BinaryOp::kNe;
          d = equality ? 0.0 : static_cast<double>(z->second.direction);
        }
      }
      // On the boundary, judge by the right limit: at the start of an interval every
      // comparison; at a root-triggered point only inequalities (an equality guard holds
      // for the root's own function).
      // On the right limit, a comparison on its boundary (within kBoundaryTolerance, the
      // rounding a reset or a located root leaves) is judged by the sign of dg/dt.
      bool equality = e.binary_op == BinaryOp::kEq || e.binary_op == BinaryOp::kNe;
      if (ctx.right_slope != nullptr && e.binary_op >= BinaryOp::kEq &&
          e.binary_op <= BinaryOp::kGe && (!equality || ctx.slope_for_equality) &&
          std::abs(d) <= kBoundaryTolerance * (1.0 + std::abs(a) + std::abs(b))) {
        d = (*ctx.right_slope)(e, env);
      }
      switch (e.binary_op) {
        case BinaryOp::kAdd:
          return a + b;
        case BinaryOp::kSub:
          return a - b;
        case BinaryOp::kMul:
          return a * b;
        case BinaryOp::kDiv:
          return a / b;
        case BinaryOp::kPow:
          return std::pow(a, b);
        case BinaryOp::kEq:
          return d == 0.0 ? 1.0 : 0.0;
        case BinaryOp::kNe:
          return d != 0.0 ? 1.0 : 0.0;
        case BinaryOp::kLt:
          return d < 0.0 ? 1.0 : 0.0;
        case BinaryOp::kLe:
          return d <= 0.0 ? 1.0 : 0.0;
        case BinaryOp::kGt:
          return d > 0.0 ? 1.0 : 0.0;
        case BinaryOp::kGe:
          return d >= 0.0 ? 1.0 : 0.0;
        default:
          return NAN;
      }
    }
    case ExprKind::kConditional:
      return eval_bool(*e.a, env, ctx) ? eval(*e.b, env, ctx) : eval(*e.c, env, ctx);
    case ExprKind::kSum: {
      double lo = eval(*e.a, env, ctx), hi = eval(*e.b, env, ctx);
      double s = 0.0;
      Env inner;
      inner.self = env.self;
      for (double i = lo; i <= hi; i += 1.0) {
        inner.locals[e.text] = Binding::constant(i);
        // The sum's body sees the enclosing environment through `inner`'s parent chain.
        Env chained = inner;
        chained.parent = std::shared_ptr<const Env>(std::shared_ptr<const Env>{}, &env);
        s += eval(*e.c, chained, ctx);
      }
      return s;
    }
    case ExprKind::kCall: {
      const Expr& callee = *e.a;
      if (callee.kind == ExprKind::kName && callee.text == "prev") {
        need_variable_free("prev()");
        Ref r = resolve(*e.args[0].value, env, ctx);
        if (r.kind != Ref::kVar) throw RunError(e.range, "prev() needs a variable");
        return ctx.model.vars[static_cast<size_t>(r.var)].left;
      }
      if (callee.kind == ExprKind::kName && !ctx.model.lookup(env, callee.text)) {
        const std::string& n = callee.text;
        if (e.args.size() == 1 && unary_ops().count(n))
          return math1(n, eval(*e.args[0].value, env, ctx));
        if (e.args.size() == 2 && binary_ops().count(n)) {
          return math2(n, eval(*e.args[0].value, env, ctx), eval(*e.args[1].value, env, ctx));
        }
        if (ctx.natives) {
          if (const NativeFunction* f = ctx.natives->find_function(n)) {
            std::vector<double> args;
            for (const auto& a : e.args) args.push_back(eval(*a.value, env, ctx));
            return f->value(args.data());
          }
        }
        throw RunError(callee.range, fmt::format("unknown function '{}'", n));
      }
      if (const NativeFunction* nf = native_member(callee, env, ctx)) {
        std::vector<double> args;
        for (const auto& a : e.args) args.push_back(eval(*a.value, env, ctx));
        return nf->value(args.data());
      }
      Ref f = resolve(callee, env, ctx);
      if (f.kind != Ref::kFunction) {
        throw RunError(callee.range, "only a function has a value when called");
      }
      const lang::Node& fn = *f.binding->node;
      Env fenv = function_env(f, ctx.model);
      for (size_t i = 0; i < fn.params.size(); ++i) {
        const Expr* arg = function_argument(fn, i, e);
        // A default sees the parameters before it (already bound in fenv).
        double v = arg ? eval(*arg, env, ctx) : eval(*fn.params[i].default_value, fenv, ctx);
        fenv.locals[fn.params[i].name] = Binding::constant(v);
      }
      return eval(*fn.expr, fenv, ctx);
    }
  }
  return NAN;
}

bool eval_bool(const Expr& e, const Env& env, EvalContext& ctx) { return eval(e, env, ctx) != 0.0; }

solver::ExprId lower(const Expr& e, const Env& env, LowerContext& lc) {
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
      if (e.kind == ExprKind::kName && !lc.subst.empty()) {
        const auto& top = lc.subst.back();
        for (const Env* p = &env; p != nullptr; p = p->parent.get()) {
          if (p != top.env) continue;
          auto it = top.names.find(e.text);
          if (it != top.names.end()) return it->second;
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
      return lc.deriv(r.var);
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
      double lo = eval(*e.a, env, ctx), hi = eval(*e.b, env, ctx);
      solver::ExprId s = pool.zero();
      for (double i = lo; i <= hi; i += 1.0) {
        Env inner;
        inner.self = env.self;
        inner.parent = std::shared_ptr<const Env>(std::shared_ptr<const Env>{}, &env);
        inner.locals[e.text] = Binding::constant(i);
        s = pool.add(s, lower(*e.c, inner, lc));
      }
      return s;
    }
    case ExprKind::kCall: {
      const Expr& callee = *e.a;
      if (callee.kind == ExprKind::kName && callee.text == "prev") {
        Ref r = resolve(*e.args[0].value, env, ctx);
        if (r.kind != Ref::kVar) throw RunError(e.range, "prev() needs a variable");
        return lc.prev(r.var);
      }
      if (callee.kind == ExprKind::kName && !ctx.model.lookup(env, callee.text)) {
        const std::string& n = callee.text;
        if (e.args.size() == 1) {
          auto it = unary_ops().find(n);
          if (it != unary_ops().end())
            return pool.unary(it->second, lower(*e.args[0].value, env, lc));
        }
        if (e.args.size() == 2) {
          auto it = binary_ops().find(n);
          if (it != binary_ops().end()) {
            auto a = lower(*e.args[0].value, env, lc);
            auto b = lower(*e.args[1].value, env, lc);
            return n == "pow" ? pool.pow(a, b) : pool.binary(it->second, a, b);
          }
        }
        if (ctx.natives) {
          if (const NativeFunction* f = ctx.natives->find_function(n)) {
            auto id = pool.find_function(n);
            int fid = id ? *id
                         : pool.register_function(solver::NativeFunction{
                               n, static_cast<int>(f->arity()), f->value, f->gradient});
            std::vector<solver::ExprId> args;
            for (const auto& a : e.args) args.push_back(lower(*a.value, env, lc));
            return pool.call(fid, args);
          }
        }
        throw RunError(callee.range, fmt::format("unknown function '{}'", n));
      }
      if (const NativeFunction* nf = native_member(callee, env, ctx)) {
        Ref base = resolve(*callee.a, env, ctx);
        std::string key = base.object->path + "." + callee.text;
        auto id = pool.find_function(key);
        int fid = id ? *id
                     : pool.register_function(solver::NativeFunction{
                           key, static_cast<int>(nf->arity()), nf->value, nf->gradient});
        std::vector<solver::ExprId> args;
        for (const auto& a : e.args) args.push_back(lower(*a.value, env, lc));
        return pool.call(fid, args);
      }
      Ref f = resolve(callee, env, ctx);
      if (f.kind != Ref::kFunction) {
        throw RunError(callee.range, "only a function has a value when called");
      }
      // Inline the function: each parameter stands for its lowered argument.
      const lang::Node& fn = *f.binding->node;
      Env fenv = function_env(f, ctx.model);
      LowerContext::Subst subst{&fenv, {}};
      // Each parameter stands for its lowered argument; a constant argument is also bound
      // as a constant, so the body can use it where a number is needed (an index, a sum's
      // bounds). Defaults see the parameters before them.
      // Arguments are lowered in the caller's context (before this call's substitution
      // is pushed); defaults afterwards, in the function's, seeing the parameters before.
      std::vector<std::optional<solver::ExprId>> ids(fn.params.size());
      for (size_t i = 0; i < fn.params.size(); ++i) {
        if (const Expr* arg = function_argument(fn, i, e)) ids[i] = lower(*arg, env, lc);
      }
      lc.subst.push_back(std::move(subst));
      for (size_t i = 0; i < fn.params.size(); ++i) {
        solver::ExprId id = ids[i] ? *ids[i] : lower(*fn.params[i].default_value, fenv, lc);
        lc.subst.back().names[fn.params[i].name] = id;
        if (auto k = lc.pool.constant_value(id))
          fenv.locals[fn.params[i].name] = Binding::constant(*k);
      }
      auto result = lower(*fn.expr, fenv, lc);
      lc.subst.pop_back();
      return result;
    }
  }
  return pool.zero();
}

void for_each_atom(const Expr& e, const lang::CheckResult* types,
                   const std::function<void(const Expr&)>& f) {
  auto bool_operand = [&](const Expr& x) {
    return types != nullptr && types->type_of(x) == lang::TypeKind::kBool;
  };
  switch (e.kind) {
    case ExprKind::kBinary:
      if (e.binary_op == BinaryOp::kAnd || e.binary_op == BinaryOp::kOr ||
          ((e.binary_op == BinaryOp::kEq || e.binary_op == BinaryOp::kNe) &&
           (bool_operand(*e.a) || bool_operand(*e.b)))) {
        // `flag = x > 1` and `p == (x < 0)` compare truth values: the atoms are inside.
        for_each_atom(*e.a, types, f);
        for_each_atom(*e.b, types, f);
      } else if (e.binary_op >= BinaryOp::kEq) {
        f(e);
      }
      break;
    case ExprKind::kUnary:
      if (e.unary_op == UnaryOp::kNot) for_each_atom(*e.a, types, f);
      break;
    case ExprKind::kConditional:
      for_each_atom(*e.a, types, f);
      for_each_atom(*e.b, types, f);
      for_each_atom(*e.c, types, f);
      break;
    default:
      break;
  }
}

}  // namespace hcc::runtime
