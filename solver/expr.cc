#include "solver/expr.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>

#include "solver/ops.h"

namespace hcc::solver {

std::string_view op_name(Op op) {
  switch (op) {
    case Op::kConst:
      return "const";
    case Op::kVar:
      return "var";
    case Op::kDer:
      return "der";
    case Op::kParam:
      return "param";
    case Op::kTime:
      return "t";
    case Op::kNeg:
      return "-";
    case Op::kSin:
      return "sin";
    case Op::kCos:
      return "cos";
    case Op::kTan:
      return "tan";
    case Op::kAsin:
      return "asin";
    case Op::kAcos:
      return "acos";
    case Op::kAtan:
      return "atan";
    case Op::kExp:
      return "exp";
    case Op::kLog:
      return "log";
    case Op::kLog10:
      return "log10";
    case Op::kSqrt:
      return "sqrt";
    case Op::kAbs:
      return "abs";
    case Op::kSinh:
      return "sinh";
    case Op::kCosh:
      return "cosh";
    case Op::kTanh:
      return "tanh";
    case Op::kFloor:
      return "floor";
    case Op::kCeil:
      return "ceil";
    case Op::kSign:
      return "sign";
    case Op::kNot:
      return "!";
    case Op::kPowInt:
      return "powi";
    case Op::kAdd:
      return "+";
    case Op::kSub:
      return "-";
    case Op::kMul:
      return "*";
    case Op::kDiv:
      return "/";
    case Op::kPow:
      return "pow";
    case Op::kAtan2:
      return "atan2";
    case Op::kMin:
      return "min";
    case Op::kMax:
      return "max";
    case Op::kHypot:
      return "hypot";
    case Op::kLt:
      return "<";
    case Op::kLe:
      return "<=";
    case Op::kGt:
      return ">";
    case Op::kGe:
      return ">=";
    case Op::kEq:
      return "==";
    case Op::kNe:
      return "!=";
    case Op::kAnd:
      return "&&";
    case Op::kOr:
      return "||";
    case Op::kSelect:
      return "select";
    case Op::kCall:
      return "call";
    case Op::kCallGrad:
      return "call_grad";
  }
  return "?";
}

int op_arity(Op op) {
  if (op <= Op::kTime) return 0;
  if (is_unary(op) || op == Op::kPowInt) return 1;
  if (is_binary(op)) return 2;
  if (op == Op::kSelect) return 3;
  return -1;
}

namespace {

// The index's first size (slots; a power of two).
constexpr std::size_t kInitialIndexSlots = 64;
// Leaf tables by slot cover slots below this plus four times the pool's size: a table costs
// no more than the pool itself, however large a slot a caller asks for.
constexpr std::size_t kLeafTableSlack = 1024;

// A 32-bit hash of what makes a node itself (for a call: never indexed here).
std::uint32_t node_hash(const Node& n) {
  // Multiply-xorshift over the fields, then the murmur3 finaliser, so that nodes differing in
  // one small integer (an operand index, a slot) spread over the whole range.
  std::uint64_t h = static_cast<std::uint64_t>(n.op);
  auto mix = [&h](std::uint64_t v) {
    h = (h ^ v) * 0x9e3779b97f4a7c15ull;
    h ^= h >> 29;
  };
  mix(static_cast<std::uint32_t>(n.a) |
      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(n.b)) << 32));
  mix(static_cast<std::uint32_t>(n.c) |
      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(n.aux)) << 32));
  mix(std::bit_cast<std::uint64_t>(n.value));
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return static_cast<std::uint32_t>(h);
}

bool same_node(const Node& x, const Node& y) {
  return x.op == y.op && x.a == y.a && x.b == y.b && x.c == y.c && x.aux == y.aux &&
         std::bit_cast<std::uint64_t>(x.value) == std::bit_cast<std::uint64_t>(y.value);
}

}  // namespace

ExprPool::ExprPool() : index_(kInitialIndexSlots, 0) {
  zero_ = constant(0.0);
  one_ = constant(1.0);
}

void ExprPool::grow_index() {
  std::vector<std::uint64_t> bigger(index_.size() * 2, 0);
  const std::size_t mask = bigger.size() - 1;
  for (std::uint64_t slot : index_) {
    if (slot == 0) continue;
    std::size_t at = static_cast<std::size_t>(slot >> 32) & mask;
    while (bigger[at] != 0) at = (at + 1) & mask;
    bigger[at] = slot;
  }
  index_ = std::move(bigger);
}

ExprId ExprPool::intern(const Node& n) {
  const std::uint32_t h = node_hash(n);
  const std::size_t mask = index_.size() - 1;
  std::size_t at = h & mask;
  for (; index_[at] != 0; at = (at + 1) & mask) {
    const std::uint64_t slot = index_[at];
    if (static_cast<std::uint32_t>(slot >> 32) != h) continue;
    const auto id = static_cast<std::int32_t>(static_cast<std::uint32_t>(slot) - 1);
    if (same_node(nodes_[static_cast<std::size_t>(id)], n)) return ExprId{id};
  }
  const auto id = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back(n);
  index_[at] = (static_cast<std::uint64_t>(h) << 32) | (static_cast<std::uint32_t>(id) + 1u);
  if (++indexed_ * 2 > index_.size()) grow_index();
  return ExprId{id};
}

void ExprPool::check(ExprId id) const {
  if (!id.valid() || static_cast<std::size_t>(id.index) >= nodes_.size()) {
    throw std::invalid_argument(fmt::format("ExprPool: invalid expression id {}", id.index));
  }
}

ExprId ExprPool::constant(double v) {
  Node n;
  n.op = Op::kConst;
  n.value = v;
  return intern(n);
}

static Node slot_node(Op op, int slot) {
  if (slot < 0) throw std::invalid_argument(fmt::format("ExprPool: negative slot {}", slot));
  Node n;
  n.op = op;
  n.aux = slot;
  return n;
}

ExprId ExprPool::leaf(Op op, int slot, std::vector<std::int32_t>& ids) {
  const auto s = static_cast<std::size_t>(slot);
  if (slot >= 0 && s < ids.size() && ids[s] >= 0) return ExprId{ids[s]};
  const ExprId id = intern(slot_node(op, slot));
  // The table grows with the pool, never far beyond it (a stray huge slot is just interned).
  if (s < kLeafTableSlack + 4 * nodes_.size()) {
    if (ids.size() <= s) ids.resize(s + 1, -1);
    ids[s] = id.index;
  }
  return id;
}

ExprId ExprPool::var(int slot) { return leaf(Op::kVar, slot, var_ids_); }
ExprId ExprPool::der(int slot) { return leaf(Op::kDer, slot, der_ids_); }
ExprId ExprPool::param(int slot) { return leaf(Op::kParam, slot, param_ids_); }
ExprId ExprPool::time() {
  Node n;
  n.op = Op::kTime;
  return intern(n);
}

std::optional<double> ExprPool::constant_value(ExprId id) const {
  check(id);
  const Node& n = node(id);
  if (n.op == Op::kConst) return n.value;
  return std::nullopt;
}

bool ExprPool::is_constant(ExprId id, double v) const {
  auto c = constant_value(id);
  return c.has_value() && *c == v;
}

ExprId ExprPool::add(ExprId a, ExprId b) { return binary(Op::kAdd, a, b); }
ExprId ExprPool::sub(ExprId a, ExprId b) { return binary(Op::kSub, a, b); }
ExprId ExprPool::mul(ExprId a, ExprId b) { return binary(Op::kMul, a, b); }
ExprId ExprPool::div(ExprId a, ExprId b) { return binary(Op::kDiv, a, b); }
ExprId ExprPool::neg(ExprId a) { return unary(Op::kNeg, a); }

ExprId ExprPool::pow(ExprId a, ExprId b) {
  auto e = constant_value(b);
  if (e && std::nearbyint(*e) == *e && std::fabs(*e) <= kPowiMaxExponent) {
    return powi(a, static_cast<int>(*e));
  }
  if (e && *e == 0.5) return unary(Op::kSqrt, a);
  return binary(Op::kPow, a, b);
}

ExprId ExprPool::powi(ExprId a, int n) {
  check(a);
  if (n == 0) return one_;
  if (n == 1) return a;
  if (auto c = constant_value(a)) return constant(hcc::solver::powi(*c, n));
  Node node_value;
  node_value.op = Op::kPowInt;
  node_value.a = a.index;
  node_value.aux = n;
  return intern(node_value);
}

ExprId ExprPool::unary(Op op, ExprId a) {
  check(a);
  if (!is_unary(op)) {
    throw std::invalid_argument(fmt::format("ExprPool::unary: `{}` is not unary", op_name(op)));
  }
  return fold_unary(op, a);
}

ExprId ExprPool::fold_unary(Op op, ExprId a) {
  if (auto c = constant_value(a)) return constant(apply_unary(op, *c));
  const Node& na = node(a);
  if (op == Op::kNeg && na.op == Op::kNeg) return ExprId{na.a};
  if (op == Op::kAbs && (na.op == Op::kAbs || na.op == Op::kNeg)) {
    return na.op == Op::kAbs ? a : unary(Op::kAbs, ExprId{na.a});
  }
  Node n;
  n.op = op;
  n.a = a.index;
  return intern(n);
}

ExprId ExprPool::binary(Op op, ExprId a, ExprId b) {
  check(a);
  check(b);
  if (!is_binary(op)) {
    throw std::invalid_argument(fmt::format("ExprPool::binary: `{}` is not binary", op_name(op)));
  }
  return fold_binary(op, a, b);
}

ExprId ExprPool::fold_binary(Op op, ExprId a, ExprId b) {
  auto ca = constant_value(a);
  auto cb = constant_value(b);
  if (ca && cb) return constant(apply_binary(op, *ca, *cb));
  switch (op) {
    case Op::kAdd:
      if (ca && *ca == 0.0) return b;
      if (cb && *cb == 0.0) return a;
      if (node(b).op == Op::kNeg) return sub(a, ExprId{node(b).a});
      if (node(a).op == Op::kNeg) return sub(b, ExprId{node(a).a});
      break;
    case Op::kSub:
      if (cb && *cb == 0.0) return a;
      if (ca && *ca == 0.0) return neg(b);
      if (a == b) return zero_;
      if (node(b).op == Op::kNeg) return add(a, ExprId{node(b).a});
      break;
    case Op::kMul:
      // x*0 = 0 deliberately ignores inf*0 = nan: derivatives rely on it to vanish.
      if ((ca && *ca == 0.0) || (cb && *cb == 0.0)) return zero_;
      if (ca && *ca == 1.0) return b;
      if (cb && *cb == 1.0) return a;
      if (ca && *ca == -1.0) return neg(b);
      if (cb && *cb == -1.0) return neg(a);
      if (a == b) return powi(a, 2);
      if (node(a).op == Op::kNeg && node(b).op == Op::kNeg) {
        return mul(ExprId{node(a).a}, ExprId{node(b).a});
      }
      if (node(a).op == Op::kNeg) return neg(mul(ExprId{node(a).a}, b));
      if (node(b).op == Op::kNeg) return neg(mul(a, ExprId{node(b).a}));
      break;
    case Op::kDiv:
      if (ca && *ca == 0.0) return zero_;
      if (cb && *cb == 1.0) return a;
      if (cb && *cb == -1.0) return neg(a);
      if (a == b) return one_;
      break;
    case Op::kPow:
      // Integer exponents were routed to powi by pow(); nothing else to simplify here.
      break;
    case Op::kMin:
    case Op::kMax:
      if (a == b) return a;
      break;
    default:
      break;
  }
  if (is_commutative(op) && b.index < a.index) std::swap(a, b);
  Node n;
  n.op = op;
  n.a = a.index;
  n.b = b.index;
  return intern(n);
}

ExprId ExprPool::select(ExprId cond, ExprId if_true, ExprId if_false) {
  check(cond);
  check(if_true);
  check(if_false);
  if (auto c = constant_value(cond)) return *c != 0.0 ? if_true : if_false;
  if (if_true == if_false) return if_true;
  Node n;
  n.op = Op::kSelect;
  n.a = if_true.index;
  n.b = if_false.index;
  n.c = cond.index;
  return intern(n);
}

int ExprPool::register_function(NativeFunction f) {
  if (f.arity < 0) throw std::invalid_argument("register_function: negative arity");
  if (!f.value) throw std::invalid_argument(fmt::format("native `{}` has no value", f.name));
  if (find_function(f.name)) {
    throw std::invalid_argument(fmt::format("native function `{}` registered twice", f.name));
  }
  const int id = static_cast<int>(functions_.size());
  function_ids_.emplace(f.name, id);
  functions_.push_back(std::move(f));
  return id;
}

std::optional<int> ExprPool::find_function(std::string_view name) const {
  auto it = function_ids_.find(std::string(name));
  if (it == function_ids_.end()) return std::nullopt;
  return it->second;
}

int ExprPool::piece_function(int function_id, std::int64_t piece) {
  auto it = piece_functions_.find({function_id, piece});
  if (it != piece_functions_.end()) return it->second;
  const NativeFunction& f = function(function_id);
  if (!f.pieces) {
    throw std::invalid_argument(fmt::format("native `{}` has no pieces", f.name));
  }
  auto pieces = f.pieces;
  NativeFunction one;
  one.name = fmt::format("{}#{}", f.name, piece);  // '#' is no identifier character
  one.arity = f.arity;
  one.value = [pieces, piece](const double* args) { return pieces->value(piece, args); };
  one.gradient = [pieces, piece](const double* args, double* g) {
    pieces->gradient(piece, args, g);
  };
  const int id = register_function(std::move(one));
  piece_functions_.emplace(std::make_pair(function_id, piece), id);
  return id;
}

const NativeFunction& ExprPool::function(int id) const {
  if (id < 0 || static_cast<std::size_t>(id) >= functions_.size()) {
    throw std::invalid_argument(fmt::format("ExprPool: invalid function id {}", id));
  }
  return functions_[static_cast<std::size_t>(id)];
}

ExprId ExprPool::intern_call(Op op, int function_id, int k, std::span<const ExprId> args) {
  const NativeFunction& f = function(function_id);
  if (static_cast<int>(args.size()) != f.arity) {
    throw std::invalid_argument(
        fmt::format("native `{}` takes {} arguments, got {}", f.name, f.arity, args.size()));
  }
  std::vector<std::int32_t> key{static_cast<std::int32_t>(op), function_id, k};
  for (ExprId a : args) {
    check(a);
    key.push_back(a.index);
  }
  auto it = call_index_.find(key);
  if (it != call_index_.end()) return ExprId{it->second};
  Node n;
  n.op = op;
  n.aux = function_id;
  n.a = static_cast<std::int32_t>(args_.size());
  n.b = f.arity;
  n.c = op == Op::kCallGrad ? k : -1;
  for (ExprId a : args) args_.push_back(a.index);
  auto id = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back(n);
  call_index_.emplace(std::move(key), id);
  return ExprId{id};
}

ExprId ExprPool::call(int function_id, std::span<const ExprId> args) {
  return intern_call(Op::kCall, function_id, -1, args);
}

ExprId ExprPool::call_gradient(int function_id, int k, std::span<const ExprId> args) {
  const NativeFunction& f = function(function_id);
  if (k < 0 || k >= f.arity) {
    throw std::invalid_argument(fmt::format("native `{}`: no partial {}", f.name, k));
  }
  if (!f.gradient) {
    throw std::runtime_error(fmt::format(
        "native function `{}` has no gradient, so it cannot be differentiated", f.name));
  }
  return intern_call(Op::kCallGrad, function_id, k, args);
}

std::span<const std::int32_t> ExprPool::call_args(ExprId id) const {
  check(id);
  const Node& n = node(id);
  if (n.op != Op::kCall && n.op != Op::kCallGrad) return {};
  return std::span<const std::int32_t>(args_).subspan(static_cast<std::size_t>(n.a),
                                                      static_cast<std::size_t>(n.b));
}

std::vector<ExprId> ExprPool::children(ExprId id) const {
  check(id);
  const Node& n = node(id);
  std::vector<ExprId> out;
  if (n.op == Op::kCall || n.op == Op::kCallGrad) {
    for (std::int32_t a : call_args(id)) out.push_back(ExprId{a});
    return out;
  }
  if (n.op == Op::kSelect) return {ExprId{n.c}, ExprId{n.a}, ExprId{n.b}};
  if (n.a >= 0) out.push_back(ExprId{n.a});
  if (n.b >= 0) out.push_back(ExprId{n.b});
  return out;
}

std::string ExprPool::to_string(ExprId id) const {
  // Rendered bottom-up over the topological order, so deep graphs do not recurse.
  std::vector<std::int32_t> order = topological_order(*this, std::span<const ExprId>(&id, 1));
  std::unordered_map<std::int32_t, std::string> text;
  auto of = [&text](std::int32_t i) -> const std::string& { return text.at(i); };
  for (std::int32_t i : order) {
    const Node& n = nodes_[static_cast<std::size_t>(i)];
    std::string s;
    switch (n.op) {
      case Op::kConst:
        s = fmt::format("{}", n.value);
        break;
      case Op::kVar:
        s = fmt::format("y[{}]", n.aux);
        break;
      case Op::kDer:
        s = fmt::format("y'[{}]", n.aux);
        break;
      case Op::kParam:
        s = fmt::format("p[{}]", n.aux);
        break;
      case Op::kTime:
        s = "t";
        break;
      case Op::kNeg:
        s = fmt::format("(-{})", of(n.a));
        break;
      case Op::kNot:
        s = fmt::format("(!{})", of(n.a));
        break;
      case Op::kPowInt:
        s = fmt::format("({}^{})", of(n.a), n.aux);
        break;
      case Op::kSelect:
        s = fmt::format("select({}, {}, {})", of(n.c), of(n.a), of(n.b));
        break;
      case Op::kCall:
      case Op::kCallGrad: {
        std::string args;
        for (std::int32_t a : call_args(ExprId{i})) {
          if (!args.empty()) args += ", ";
          args += of(a);
        }
        const std::string& name = functions_[static_cast<std::size_t>(n.aux)].name;
        s = n.op == Op::kCall ? fmt::format("{}({})", name, args)
                              : fmt::format("d{}/d{}({})", name, n.c, args);
        break;
      }
      default:
        if (is_unary(n.op)) {
          s = fmt::format("{}({})", op_name(n.op), of(n.a));
        } else if (n.op == Op::kPow || n.op == Op::kAtan2 || n.op == Op::kMin || n.op == Op::kMax ||
                   n.op == Op::kHypot) {
          s = fmt::format("{}({}, {})", op_name(n.op), of(n.a), of(n.b));
        } else {
          s = fmt::format("({} {} {})", of(n.a), op_name(n.op), of(n.b));
        }
    }
    text.emplace(i, std::move(s));
  }
  return text.at(id.index);
}

namespace {

// Visit marks for traversals of a pool: a stamp per node index, so a traversal costs what it
// visits (no hash set, no pool-sized array cleared per call; the incidence of each of
// 100,000 small equations must not cost the pool's size each). Per thread, because a const
// pool may be read from several threads; a stamp array serves every pool of its thread.
class VisitMarks {
 public:
  // Starts a traversal of a pool of `size` nodes: nothing is marked.
  void begin(std::size_t size) {
    if (stamp_.size() < size) stamp_.resize(size, 0);
    if (++epoch_ == 0) {  // wrapped around: forget every old stamp
      std::fill(stamp_.begin(), stamp_.end(), 0u);
      epoch_ = 1;
    }
  }
  // Marks node i; false if it was marked already in this traversal.
  bool mark(std::int32_t i) {
    std::uint32_t& s = stamp_[static_cast<std::size_t>(i)];
    if (s == epoch_) return false;
    s = epoch_;
    return true;
  }

 private:
  std::vector<std::uint32_t> stamp_;
  std::uint32_t epoch_ = 0;
};

thread_local VisitMarks visit_marks;

// Operand k of node `n` (index `id`) in the order `ExprPool::children` gives; -1 past the last.
std::int32_t operand(const ExprPool& pool, std::int32_t id, const Node& n, std::size_t k) {
  switch (n.op) {
    case Op::kCall:
    case Op::kCallGrad: {
      auto args = pool.call_args(ExprId{id});
      return k < args.size() ? args[k] : -1;
    }
    case Op::kSelect:
      return k == 0 ? n.c : (k == 1 ? n.a : (k == 2 ? n.b : -1));
    default:
      if (k == 0) return n.a;
      if (k == 1 && n.a >= 0) return n.b;
      return -1;
  }
}

// Calls visit(i) for each node reachable from `roots`, once, operands before users, in the
// order of an iterative depth-first search (deep chains do not overflow the stack).
template <class Visit>
void post_order(const ExprPool& pool, std::span<const ExprId> roots, Visit&& visit) {
  for (ExprId root : roots) {
    if (!root.valid() || static_cast<std::size_t>(root.index) >= pool.size()) {
      throw std::invalid_argument("topological_order: invalid root");
    }
  }
  visit_marks.begin(pool.size());
  // Explicit DFS stack of (node, next operand). A node is marked when pushed: in a DAG a
  // marked node is finished or an ancestor, and an ancestor would be a cycle.
  std::vector<std::pair<std::int32_t, std::size_t>> stack;
  for (ExprId root : roots) {
    if (!visit_marks.mark(root.index)) continue;
    stack.emplace_back(root.index, 0);
    while (!stack.empty()) {
      auto& [id, next] = stack.back();
      const Node& n = pool.node(ExprId{id});
      const std::int32_t child = operand(pool, id, n, next);
      if (child >= 0) {
        ++next;
        if (visit_marks.mark(child)) stack.emplace_back(child, 0);
        continue;
      }
      visit(id);
      stack.pop_back();
    }
  }
}

}  // namespace

std::vector<std::int32_t> topological_order(const ExprPool& pool, std::span<const ExprId> roots) {
  std::vector<std::int32_t> order;
  post_order(pool, roots, [&order](std::int32_t id) { order.push_back(id); });
  return order;
}

Incidence incidence(const ExprPool& pool, ExprId root) {
  Incidence inc;
  post_order(pool, std::span<const ExprId>(&root, 1), [&](std::int32_t i) {
    const Node& n = pool.node(ExprId{i});
    switch (n.op) {
      case Op::kVar:
        inc.vars.push_back(n.aux);
        break;
      case Op::kDer:
        inc.ders.push_back(n.aux);
        break;
      case Op::kParam:
        inc.params.push_back(n.aux);
        break;
      case Op::kTime:
        inc.time = true;
        break;
      default:
        break;
    }
  });
  std::sort(inc.vars.begin(), inc.vars.end());
  std::sort(inc.ders.begin(), inc.ders.end());
  std::sort(inc.params.begin(), inc.params.end());
  return inc;
}

double evaluate(const ExprPool& pool, ExprId root, const EvalPoint& at) {
  std::unordered_map<std::int32_t, double> value;
  auto v = [&value](std::int32_t i) { return value.at(i); };
  std::vector<double> args;
  std::vector<double> grad;
  for (std::int32_t i : topological_order(pool, std::span<const ExprId>(&root, 1))) {
    const Node& n = pool.node(ExprId{i});
    double r = 0.0;
    switch (n.op) {
      case Op::kConst:
        r = n.value;
        break;
      case Op::kVar:
        r = at.y[n.aux];
        break;
      case Op::kDer:
        r = at.yp[n.aux];
        break;
      case Op::kParam:
        r = at.params[n.aux];
        break;
      case Op::kTime:
        r = at.t;
        break;
      case Op::kPowInt:
        r = powi(v(n.a), n.aux);
        break;
      case Op::kSelect:
        r = apply_select(v(n.c), v(n.a), v(n.b));
        break;
      case Op::kCall:
      case Op::kCallGrad: {
        args.clear();
        for (std::int32_t a : pool.call_args(ExprId{i})) args.push_back(v(a));
        const NativeFunction& f = pool.function(n.aux);
        if (n.op == Op::kCall) {
          r = f.value(args.data());
        } else {
          grad.assign(args.size(), 0.0);
          f.gradient(args.data(), grad.data());
          r = grad[static_cast<std::size_t>(n.c)];
        }
        break;
      }
      default:
        r = is_unary(n.op) ? apply_unary(n.op, v(n.a)) : apply_binary(n.op, v(n.a), v(n.b));
    }
    value.emplace(i, r);
  }
  return value.at(root.index);
}

ExprId map_leaves(ExprPool& pool, ExprId root, const std::function<ExprId(ExprId leaf)>& leaf) {
  std::unordered_map<std::int32_t, ExprId> done;
  auto m = [&done](std::int32_t i) { return done.at(i); };
  for (std::int32_t i : topological_order(pool, std::span<const ExprId>(&root, 1))) {
    const Node n = pool.node(ExprId{i});  // a copy: building nodes may grow the arena
    ExprId r{i};
    switch (n.op) {
      case Op::kConst:
      case Op::kParam:
        break;
      case Op::kVar:
      case Op::kDer:
      case Op::kTime:
        r = leaf(ExprId{i});
        break;
      case Op::kPowInt:
        r = pool.powi(m(n.a), n.aux);
        break;
      case Op::kSelect:
        r = pool.select(m(n.c), m(n.a), m(n.b));
        break;
      case Op::kCall:
      case Op::kCallGrad: {
        std::vector<ExprId> args;
        for (std::int32_t a : pool.call_args(ExprId{i})) args.push_back(m(a));
        r = n.op == Op::kCall ? pool.call(n.aux, args) : pool.call_gradient(n.aux, n.c, args);
        break;
      }
      default:
        r = op_arity(n.op) == 1 ? pool.unary(n.op, m(n.a)) : pool.binary(n.op, m(n.a), m(n.b));
    }
    done.emplace(i, r);
  }
  return done.at(root.index);
}

}  // namespace hcc::solver
