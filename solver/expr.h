// Expression graph for residuals, guards and their derivatives.
//
// Design: every expression lives as a node in one arena (`ExprPool`) and is named by a small
// integer (`ExprId`). Nodes are hash-consed, so structurally equal subexpressions are the
// same node: the derivative of `sin(x)*y` reuses `sin(x)`'s node, and a tape compiled from a
// residual and its Jacobian evaluates every shared subexpression once. Nodes are immutable
// and never freed while the pool lives; the price is memory that grows with every distinct
// expression ever built (a mode change builds new equations), which is fine for models of
// thousands of equations. The graph knows nothing of syntax: unknowns are numbered slots
// (`Var(i)` is y_i, `Der(i)` is y'_i), parameters are slots read at evaluation time (so a
// parameter change needs no recompilation), and native functions are registered with a
// value and an exact gradient. Constructors fold constants and apply a few identities
// (x+0, x*1, x*0, --x) so derivatives stay small; they never reorder floating point work
// beyond commutative operand order.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace hcc::solver {

/// Node kinds. Comparisons and logical operators yield 0 or 1; `kSelect(c, a, b)` is
/// `c != 0 ? a : b`.
enum class Op : std::uint8_t {
  // Leaves.
  kConst,
  kVar,    ///< y[slot]
  kDer,    ///< y'[slot]
  kParam,  ///< p[slot]
  kTime,
  // Unary.
  kNeg,
  kSin,
  kCos,
  kTan,
  kAsin,
  kAcos,
  kAtan,
  kExp,
  kLog,
  kLog10,
  kSqrt,
  kAbs,
  kSinh,
  kCosh,
  kTanh,
  kFloor,
  kCeil,
  kSign,
  kNot,
  kPowInt,  ///< a ^ n for a constant integer n (kept in `aux`)
  // Binary.
  kAdd,
  kSub,
  kMul,
  kDiv,
  kPow,
  kAtan2,
  kMin,
  kMax,
  kHypot,
  kLt,
  kLe,
  kGt,
  kGe,
  kEq,
  kNe,
  kAnd,
  kOr,
  // Ternary.
  kSelect,
  // Calls of registered native functions.
  kCall,      ///< f(args)
  kCallGrad,  ///< d f / d arg_k (args), k kept in `c`
};

/// Printable name of an operator ("sin", "+", "select", ...).
std::string_view op_name(Op op);

/// Number of fixed operands (0 for leaves, 1 unary, 2 binary, 3 select); -1 for calls.
int op_arity(Op op);

/// Handle of a node in an `ExprPool`. Cheap to copy; meaningful only with its pool.
struct ExprId {
  std::int32_t index = -1;
  constexpr bool valid() const { return index >= 0; }
  friend constexpr bool operator==(ExprId, ExprId) = default;
};

/// One node. Operands `a`, `b`, `c` are node indices (-1 when absent).
/// kConst: `value`. kVar/kDer/kParam: `aux` = slot. kPowInt: `aux` = exponent.
/// kCall/kCallGrad: `aux` = function id, `a` = offset of the arguments in the pool's argument
/// list, `b` = arity, and for kCallGrad `c` = which partial.
struct Node {
  Op op = Op::kConst;
  std::int32_t a = -1;
  std::int32_t b = -1;
  std::int32_t c = -1;
  std::int32_t aux = 0;
  double value = 0.0;
};

/// Value of a native function from its `arity` arguments.
using NativeValueFn = std::function<double(const double* args)>;
/// Writes the `arity` partial derivatives of a native function into `gradient`.
using NativeGradientFn = std::function<void(const double* args, double* gradient)>;

/// An affine function of a native function's arguments: sum_i coef[i] * args[i] + offset.
struct AffineBoundary {
  std::vector<double> coef;
  double offset = 0.0;
};

/// A native function made of smooth pieces that meet where its gradient (or a higher
/// derivative) jumps, such as the cells of a bilinear grid. The engine integrates one piece
/// at a time (solver/switches.h): the call is replaced by the piece that holds at the start
/// of an interval, extended smoothly beyond it, and the piece's boundaries become switching
/// functions that end the interval where they are crossed.
struct NativePieces {
  /// The piece at `args`; on a boundary, the piece the arguments move into at `rates` (d
  /// args / dt). May throw DomainError (a point off the function's domain).
  std::function<std::int64_t(const double* args, const double* rates)> piece_at;
  /// A piece holds while each of its boundaries is >= 0 (none on an unbounded side).
  std::function<std::vector<AffineBoundary>(std::int64_t piece)> boundaries;
  /// The piece's own smooth function, defined beyond the piece, and its exact gradient.
  std::function<double(std::int64_t piece, const double* args)> value;
  std::function<void(std::int64_t piece, const double* args, double* gradient)> gradient;
};

/// A function implemented in C++ (terrain height, motor curve, ...) with its exact gradient,
/// so Newton and IDA get exact Jacobians through it. It must be pure.
struct NativeFunction {
  std::string name;
  int arity = 0;
  NativeValueFn value;
  NativeGradientFn gradient;
  /// Set for a piecewise-smooth function (see NativePieces); null for a smooth one.
  std::shared_ptr<const NativePieces> pieces = nullptr;
};

/// The arena of expression nodes, with hash-consing and light simplification.
class ExprPool {
 public:
  ExprPool();

  /// @name Leaves
  ///@{
  ExprId constant(double v);
  ExprId zero() const { return zero_; }
  ExprId one() const { return one_; }
  ExprId var(int slot);
  ExprId der(int slot);
  ExprId param(int slot);
  ExprId time();
  ///@}

  /// @name Operators (all fold constants)
  ///@{
  ExprId add(ExprId a, ExprId b);
  ExprId sub(ExprId a, ExprId b);
  ExprId mul(ExprId a, ExprId b);
  ExprId div(ExprId a, ExprId b);
  ExprId neg(ExprId a);
  /// a^b; becomes `powi` when b is a constant integer.
  ExprId pow(ExprId a, ExprId b);
  ExprId powi(ExprId a, int n);
  /// Any unary op (kNeg ... kNot); kPowInt is built with `powi`.
  ExprId unary(Op op, ExprId a);
  /// Any binary op (kAdd ... kOr).
  ExprId binary(Op op, ExprId a, ExprId b);
  ExprId select(ExprId cond, ExprId if_true, ExprId if_false);
  ///@}

  /// @name Native functions
  ///@{
  /// Registers `f` and returns its id; a second function with the same name is an error.
  int register_function(NativeFunction f);
  std::optional<int> find_function(std::string_view name) const;
  const NativeFunction& function(int id) const;
  int num_functions() const { return static_cast<int>(functions_.size()); }
  /// The function of one piece of a piecewise native `function` (registered on first use,
  /// then the same id): smooth, with the piece's value and gradient.
  int piece_function(int function, std::int64_t piece);
  /// f(args); checks the arity.
  ExprId call(int function, std::span<const ExprId> args);
  /// The k-th partial derivative of f at args (used by differentiation).
  ExprId call_gradient(int function, int k, std::span<const ExprId> args);
  ///@}

  /// @name Inspection
  ///@{
  const Node& node(ExprId id) const { return nodes_[static_cast<std::size_t>(id.index)]; }
  /// Argument node indices of a kCall / kCallGrad node.
  std::span<const std::int32_t> call_args(ExprId id) const;
  /// Operand node ids of any node, in order.
  std::vector<ExprId> children(ExprId id) const;
  std::size_t size() const { return nodes_.size(); }
  std::optional<double> constant_value(ExprId id) const;
  bool is_constant(ExprId id, double v) const;
  /// Infix rendering for messages and tests: y[0], y'[1], p[2], t.
  std::string to_string(ExprId id) const;
  ///@}

 private:
  ExprId intern(const Node& n);
  // Grows the hash index to twice its size (load factor above 1/2).
  void grow_index();
  // Var, Der and Param leaves through a table by slot (`ids`: node per slot, -1 unknown).
  ExprId leaf(Op op, int slot, std::vector<std::int32_t>& ids);
  ExprId intern_call(Op op, int function, int k, std::span<const ExprId> args);
  ExprId fold_unary(Op op, ExprId a);
  ExprId fold_binary(Op op, ExprId a, ExprId b);
  void check(ExprId id) const;

  std::vector<Node> nodes_;
  std::vector<std::int32_t> args_;
  // The hash-consing index over the non-call nodes: open addressing with linear probing, at
  // most half full. A slot holds 0 (empty) or (hash << 32) | (node + 1), so a probe
  // compares a node only when its 32 hash bits match, and the index costs 16-32 bytes per
  // node (a node-based std::unordered_map cost about 70 and an allocation per node; its
  // look-ups were the largest part of setting up a model of 100,000 unknowns).
  std::vector<std::uint64_t> index_;
  std::size_t indexed_ = 0;  // nodes in index_
  // The leaves by slot: lowering reads a slot's leaf at every mention, and an array avoids a
  // probe of the (large, cache-cold) index for each.
  std::vector<std::int32_t> var_ids_, der_ids_, param_ids_;
  std::map<std::vector<std::int32_t>, std::int32_t> call_index_;
  std::vector<NativeFunction> functions_;
  std::unordered_map<std::string, int> function_ids_;
  std::map<std::pair<int, std::int64_t>, int> piece_functions_;
  ExprId zero_;
  ExprId one_;
};

/// Node indices reachable from `roots`, each once, operands before users (post-order).
/// Iterative, so deep chains (long sums) do not overflow the stack.
std::vector<std::int32_t> topological_order(const ExprPool& pool, std::span<const ExprId> roots);

/// Which slots an expression reads (sorted, unique).
struct Incidence {
  std::vector<int> vars;
  std::vector<int> ders;
  std::vector<int> params;
  bool time = false;
};
Incidence incidence(const ExprPool& pool, ExprId root);

/// Rebuilds `root` with every Var / Der / Time leaf replaced by `leaf(that leaf)` (returning
/// the leaf itself keeps it) and every other node rebuilt through the pool's constructors, so
/// the usual folding applies to the result. Used to move an expression into other slots (index
/// reduction's working variables and reduced system).
ExprId map_leaves(ExprPool& pool, ExprId root, const std::function<ExprId(ExprId leaf)>& leaf);

/// Where an expression is evaluated. Pointers may be null when the expression does not read
/// that kind of slot.
struct EvalPoint {
  const double* y = nullptr;
  const double* yp = nullptr;
  const double* params = nullptr;
  double t = 0.0;
};

/// Direct (graph-walking) evaluation: for one-off values and as the reference for tapes.
/// Allocates; the hot path is `Tape`.
double evaluate(const ExprPool& pool, ExprId root, const EvalPoint& at);

}  // namespace hcc::solver
