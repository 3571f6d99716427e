// Symbolic partial derivatives on the expression graph.
//
// Design: forward-mode differentiation over the topological order of one expression, building
// new nodes in the same pool. Because the pool hash-conses and folds `x*0`, a derivative
// shares every subexpression with its primal (d sin(x) = cos(x) * dx reuses nothing new but
// `cos(x)`), and terms that do not depend on the slot vanish structurally, which is what gives
// sparse Jacobians their pattern. Piecewise functions get their one-sided classical
// derivatives (abs -> sign, min/max/select -> the active branch, floor/ceil/sign and
// comparisons -> 0); native calls use their registered gradient. Second derivatives through
// native functions are not supported (their gradient has no gradient).
#pragma once

#include <cstdint>
#include <functional>
#include "solver/expr.h"
#include "solver/id_map.h"

namespace hcc::solver {

/// Which leaf a derivative is taken with respect to.
enum class SlotKind : std::uint8_t { kVar, kDer, kTime };

/// A differentiation variable: `Var(index)` (y_i), `Der(index)` (y'_i) or the time leaf `t`
/// (the explicit partial d/dt; `index` unused).
struct Slot {
  SlotKind kind = SlotKind::kVar;
  int index = 0;
  static constexpr Slot var(int i) { return Slot{SlotKind::kVar, i}; }
  static constexpr Slot der(int i) { return Slot{SlotKind::kDer, i}; }
  static constexpr Slot time() { return Slot{SlotKind::kTime, 0}; }
  friend constexpr bool operator==(Slot, Slot) = default;
};

/// Differentiates many expressions with respect to one slot, sharing the work: the memo of
/// already differentiated nodes persists across calls.
class Differentiator {
 public:
  Differentiator(ExprPool& pool, Slot wrt) : pool_(pool), wrt_(wrt) {}
  /// d e / d wrt, as a node of the same pool. Throws std::runtime_error for a native function
  /// without gradient and for derivatives of native gradients.
  ExprId operator()(ExprId e);

 private:
  ExprId rule(ExprId id);
  ExprId d(std::int32_t node) const { return ExprId{memo_.at(node)}; }

  ExprPool& pool_;
  Slot wrt_;
  IdMap memo_;  // node -> the node of its derivative
};

/// Convenience: d e / d wrt.
ExprId differentiate(ExprPool& pool, ExprId e, Slot wrt);

/// The total derivative along a trajectory, d e / dt = sum_i de/dy_i * rate(y_i) + sum_i
/// de/dy'_i * rate(y'_i) + de/dt (chain rule over the leaves `e` reads). `rate` gives the
/// expression of d/dt of each Var / Der leaf read (for index reduction, the slot of the next
/// higher derivative); it is called only for leaves whose partial is not zero. Parameters are
/// constant in time. Throws like `Differentiator` (natives without a second derivative).
ExprId time_derivative(ExprPool& pool, ExprId e, const std::function<ExprId(Slot)>& rate);

}  // namespace hcc::solver
