#include "solver/derivative.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <fmt/format.h>

namespace hcc::solver {

ExprId differentiate(ExprPool& pool, ExprId e, Slot wrt) { return Differentiator(pool, wrt)(e); }

ExprId time_derivative(ExprPool& pool, ExprId e, const std::function<ExprId(Slot)>& rate) {
  Incidence inc = incidence(pool, e);
  ExprId sum = pool.zero();
  auto term = [&](Slot s) {
    ExprId partial = differentiate(pool, e, s);
    if (partial == pool.zero()) return;
    sum = pool.add(sum, s.kind == SlotKind::kTime ? partial : pool.mul(partial, rate(s)));
  };
  for (int i : inc.vars) term(Slot::var(i));
  for (int i : inc.ders) term(Slot::der(i));
  if (inc.time) term(Slot::time());
  return sum;
}

ExprId Differentiator::operator()(ExprId e) {
  if (const std::int32_t* done = memo_.find(e.index)) return ExprId{*done};
  for (std::int32_t i : topological_order(pool_, std::span<const ExprId>(&e, 1))) {
    if (!memo_.contains(i)) memo_.emplace(i, rule(ExprId{i}).index);
  }
  return ExprId{memo_.at(e.index)};
}

// The derivative of node `id`, its operands' derivatives being in the memo already.
ExprId Differentiator::rule(ExprId id) {
  ExprPool& p = pool_;
  const Node n = p.node(id);  // a copy: building nodes may grow the arena
  const ExprId zero = p.zero();
  ExprId a{n.a};
  ExprId b{n.b};
  auto da = [&] { return d(n.a); };
  auto db = [&] { return d(n.b); };
  switch (n.op) {
    case Op::kConst:
    case Op::kParam:
      return zero;
    case Op::kTime:
      return wrt_.kind == SlotKind::kTime ? p.one() : zero;
    case Op::kVar:
      return wrt_.kind == SlotKind::kVar && wrt_.index == n.aux ? p.one() : zero;
    case Op::kDer:
      return wrt_.kind == SlotKind::kDer && wrt_.index == n.aux ? p.one() : zero;
    case Op::kCall: {
      std::vector<ExprId> args;
      for (std::int32_t arg : p.call_args(id)) args.push_back(ExprId{arg});
      ExprId sum = zero;
      for (std::size_t k = 0; k < args.size(); ++k) {
        ExprId dk = d(args[k].index);
        if (dk == zero) continue;
        sum = p.add(sum, p.mul(p.call_gradient(n.aux, static_cast<int>(k), args), dk));
      }
      return sum;
    }
    case Op::kCallGrad: {
      for (std::int32_t arg : p.call_args(id)) {
        if (d(arg) != zero) {
          throw std::runtime_error(
              fmt::format("not supported yet: second derivative of native function `{}`",
                          p.function(n.aux).name));
        }
      }
      return zero;
    }
    default:
      break;
  }

  // Fixed-arity operators: a derivative that is zero in every operand is zero.
  // (The operands directly: a vector of children per node cost an allocation each.)
  const int arity = op_arity(n.op);
  bool all_zero = true;
  if (arity >= 1) all_zero = d(n.a) == zero;
  if (arity >= 2) all_zero = all_zero && d(n.b) == zero;
  if (arity >= 3) all_zero = all_zero && d(n.c) == zero;
  if (all_zero) return zero;

  switch (n.op) {
    case Op::kNeg:
      return p.neg(da());
    case Op::kAdd:
      return p.add(da(), db());
    case Op::kSub:
      return p.sub(da(), db());
    case Op::kMul:
      return p.add(p.mul(da(), b), p.mul(a, db()));
    case Op::kDiv:
      // (da - (a/b) db) / b: reuses the node a/b itself.
      return p.div(p.sub(da(), p.mul(id, db())), b);
    case Op::kPowInt:
      return p.mul(p.mul(p.constant(n.aux), p.powi(a, n.aux - 1)), da());
    case Op::kPow: {
      // d a^b = a^b (db ln a + b da / a); with db = 0 this is b a^(b-1) da.
      if (db() == zero) return p.mul(p.mul(b, p.pow(a, p.sub(b, p.one()))), da());
      ExprId t1 = p.mul(db(), p.unary(Op::kLog, a));
      ExprId t2 = p.div(p.mul(b, da()), a);
      return p.mul(id, p.add(t1, t2));
    }
    case Op::kSin:
      return p.mul(p.unary(Op::kCos, a), da());
    case Op::kCos:
      return p.neg(p.mul(p.unary(Op::kSin, a), da()));
    case Op::kTan:
      return p.div(da(), p.powi(p.unary(Op::kCos, a), 2));
    case Op::kAsin:
      return p.div(da(), p.unary(Op::kSqrt, p.sub(p.one(), p.powi(a, 2))));
    case Op::kAcos:
      return p.neg(p.div(da(), p.unary(Op::kSqrt, p.sub(p.one(), p.powi(a, 2)))));
    case Op::kAtan:
      return p.div(da(), p.add(p.one(), p.powi(a, 2)));
    case Op::kAtan2: {
      // atan2(a, b) = angle of (b, a): (b da - a db) / (a^2 + b^2).
      ExprId num = p.sub(p.mul(b, da()), p.mul(a, db()));
      return p.div(num, p.add(p.powi(a, 2), p.powi(b, 2)));
    }
    case Op::kExp:
      return p.mul(id, da());
    case Op::kLog:
      return p.div(da(), a);
    case Op::kLog10:
      return p.div(da(), p.mul(a, p.constant(std::numbers::ln10)));
    case Op::kSqrt:
      // At sqrt(0) the derivative is 0/0 for sqrt(v^2) (or infinite): 0 there, the limit
      // along the solution of `L' = sqrt(vx^2 + vy^2)` at rest, so a Jacobian stays finite.
      return p.select(p.binary(Op::kGt, id, zero), p.div(da(), p.mul(p.constant(2.0), id)), zero);
    case Op::kAbs:
      return p.mul(p.unary(Op::kSign, a), da());
    case Op::kSinh:
      return p.mul(p.unary(Op::kCosh, a), da());
    case Op::kCosh:
      return p.mul(p.unary(Op::kSinh, a), da());
    case Op::kTanh:
      return p.mul(p.sub(p.one(), p.powi(id, 2)), da());
    case Op::kHypot:
      // 0 at the origin, as for sqrt (its gradient there is not defined).
      return p.select(p.binary(Op::kGt, id, zero), p.div(p.add(p.mul(a, da()), p.mul(b, db())), id),
                      zero);
    case Op::kMin:
      return p.select(p.binary(Op::kLe, a, b), da(), db());
    case Op::kMax:
      return p.select(p.binary(Op::kGe, a, b), da(), db());
    case Op::kSelect:
      return p.select(ExprId{n.c}, da(), db());
    case Op::kFloor:
    case Op::kCeil:
    case Op::kSign:
    case Op::kNot:
    case Op::kLt:
    case Op::kLe:
    case Op::kGt:
    case Op::kGe:
    case Op::kEq:
    case Op::kNe:
    case Op::kAnd:
    case Op::kOr:
      return zero;
    default:
      throw std::logic_error(fmt::format("differentiate: unhandled op `{}`", op_name(n.op)));
  }
}

}  // namespace hcc::solver
