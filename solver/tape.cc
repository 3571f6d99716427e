#include "solver/tape.h"

#include <algorithm>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>

#include "solver/derivative.h"
#include "solver/id_map.h"
#include "solver/ops.h"

namespace hcc::solver {

namespace {

// An operand is kind << kIndexBits | index. kReg and kOut are written (registers, the
// caller's outputs); the others are read only.
enum Kind : std::uint32_t { kReg, kOut, kY, kYp, kParam, kConst, kTime, kNumKinds };
constexpr int kKindBits = 3;
static_assert(kNumKinds <= (1 << kKindBits));
constexpr int kIndexBits = 32 - kKindBits;
constexpr std::uint32_t kIndexMask = (std::uint32_t{1} << kIndexBits) - 1;
// Largest index an operand can name (the kind takes the top kKindBits bits): 536 million
// registers, outputs, slots or constants, far beyond any system IDA or Newton can factor.
constexpr std::uint32_t kMaxOperandIndex = kIndexMask;

constexpr std::uint32_t operand(Kind kind, std::size_t index) {
  return (static_cast<std::uint32_t>(kind) << kIndexBits) | static_cast<std::uint32_t>(index);
}

enum class TapeOp : std::uint8_t {
  kNeg,        // -a
  kAdd,        // a + b
  kSub,        // a - b
  kMul,        // a * b
  kDiv,        // a / b
  kMulAdd,     // a * b + c
  kAddMul,     // c + a * b
  kMulSub,     // a * b - c
  kSubMul,     // c - a * b
  kDivAdd,     // a / b + c
  kAddDiv,     // c + a / b
  kDivSub,     // a / b - c
  kSubDiv,     // c - a / b
  kMulAddMul,  // a * b + e * f, (e, f) = products_[c]
  kMulSubMul,  // a * b - e * f
  kPowInt,     // powi(a, c as int32)
  kSelect,     // c != 0 ? a : b
  kUnary,      // apply_unary(Op(c), a)
  kBinary,     // apply_binary(Op(c), a, b)
  kCall,       // calls_[c]: a native function's value or one partial derivative
};

bool is_leaf(Op op) {
  return op == Op::kConst || op == Op::kVar || op == Op::kDer || op == Op::kParam ||
         op == Op::kTime;
}

void check_index(std::size_t index, const char* what) {
  if (index > kMaxOperandIndex) {
    throw std::length_error(fmt::format("Tape: more than {} {}", kMaxOperandIndex, what));
  }
}

// An instruction before register allocation: operands are positions in the topological
// order (-1 when absent), `imm` the exponent, operator or call index.
struct Pending {
  TapeOp op;
  std::int32_t self;
  std::int32_t a = -1, b = -1, c = -1;
  std::uint32_t imm = 0;
  std::int32_t d = -1;  // the second product's second factor (kMulAddMul, kMulSubMul)
};

}  // namespace

Tape Tape::compile(const ExprPool& pool, std::span<const ExprId> outputs) {
  Tape tape;
  tape.num_outputs_ = outputs.size();
  check_index(outputs.size(), "outputs");
  const std::vector<std::int32_t> order = topological_order(pool, outputs);
  const std::size_t count = order.size();
  IdMap position;  // node -> position in `order`
  position.reserve(count);
  for (std::size_t i = 0; i < count; ++i) position.emplace(order[i], static_cast<std::int32_t>(i));
  auto pos = [&position](std::int32_t node) { return position.at(node); };
  auto node_at = [&](std::int32_t p) -> const Node& {
    return pool.node(ExprId{order[static_cast<std::size_t>(p)]});
  };

  // Readers of each node (an operand used twice counts twice) and its first output.
  std::vector<std::int32_t> readers(count, 0);
  std::vector<std::int32_t> first_output(count, -1);
  for (std::size_t i = 0; i < count; ++i) {
    const std::int32_t id = order[i];
    const Node& n = pool.node(ExprId{id});
    if (n.op == Op::kCall || n.op == Op::kCallGrad) {
      for (std::int32_t arg : pool.call_args(ExprId{id}))
        ++readers[static_cast<std::size_t>(pos(arg))];
    } else if (!is_leaf(n.op)) {
      for (std::int32_t child : {n.a, n.b, n.c}) {
        if (child >= 0) ++readers[static_cast<std::size_t>(pos(child))];
      }
    }
  }
  for (std::size_t j = 0; j < outputs.size(); ++j) {
    auto& first = first_output[static_cast<std::size_t>(pos(outputs[j].index))];
    if (first < 0) first = static_cast<std::int32_t>(j);
  }

  // Folding: a product or negation whose one reader is a sum or difference becomes part of
  // that reader's instruction.
  std::vector<bool> folded(count, false);
  auto foldable = [&](std::int32_t p, Op op) {
    const auto u = static_cast<std::size_t>(p);
    return node_at(p).op == op && readers[u] == 1 && first_output[u] < 0;
  };
  std::vector<Pending> pending;
  pending.reserve(count);
  std::vector<std::vector<std::int32_t>> call_args;  // per call, argument positions
  std::unordered_map<int, std::int32_t> native;      // pool function id -> tape native
  std::size_t max_arity = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const std::int32_t id = order[i];
    const Node& n = pool.node(ExprId{id});
    if (is_leaf(n.op)) continue;
    Pending in{TapeOp::kUnary, static_cast<std::int32_t>(i)};
    const std::int32_t a = n.a >= 0 && n.op != Op::kCall && n.op != Op::kCallGrad ? pos(n.a) : -1;
    const std::int32_t b = n.b >= 0 && n.op != Op::kCall && n.op != Op::kCallGrad ? pos(n.b) : -1;
    auto fold = [&](TapeOp op, std::int32_t into, std::int32_t other) {
      folded[static_cast<std::size_t>(into)] = true;
      const Node& m = node_at(into);
      in.op = op;
      in.a = pos(m.a);
      in.b = m.op == Op::kMul || m.op == Op::kDiv ? pos(m.b) : -1;
      in.c = other;
    };
    switch (n.op) {
      case Op::kNeg:
        in.op = TapeOp::kNeg;
        in.a = a;
        break;
      case Op::kAdd:
        if (foldable(a, Op::kMul) && foldable(b, Op::kMul)) {
          fold(TapeOp::kMulAddMul, b, -1);  // c, d: the second product
          in.c = in.a;
          in.d = in.b;
          fold(TapeOp::kMulAddMul, a, in.c);
        } else if (foldable(a, Op::kMul)) {
          fold(TapeOp::kMulAdd, a, b);
        } else if (foldable(b, Op::kMul)) {
          fold(TapeOp::kAddMul, b, a);
        } else if (foldable(a, Op::kDiv)) {
          fold(TapeOp::kDivAdd, a, b);
        } else if (foldable(b, Op::kDiv)) {
          fold(TapeOp::kAddDiv, b, a);
        } else if (foldable(b, Op::kNeg)) {  // a + (-x) is a - x
          fold(TapeOp::kSub, b, -1);
          in.b = in.a;
          in.a = a;
        } else if (foldable(a, Op::kNeg)) {  // (-x) + b is b - x
          fold(TapeOp::kSub, a, -1);
          in.b = in.a;
          in.a = b;
        } else {
          in = {TapeOp::kAdd, in.self, a, b};
        }
        break;
      case Op::kSub:
        if (foldable(a, Op::kMul) && foldable(b, Op::kMul)) {
          fold(TapeOp::kMulSubMul, b, -1);
          in.c = in.a;
          in.d = in.b;
          fold(TapeOp::kMulSubMul, a, in.c);
        } else if (foldable(b, Op::kMul)) {
          fold(TapeOp::kSubMul, b, a);
        } else if (foldable(a, Op::kMul)) {
          fold(TapeOp::kMulSub, a, b);
        } else if (foldable(b, Op::kDiv)) {
          fold(TapeOp::kSubDiv, b, a);
        } else if (foldable(a, Op::kDiv)) {
          fold(TapeOp::kDivSub, a, b);
        } else if (foldable(b, Op::kNeg)) {  // a - (-x) is a + x
          fold(TapeOp::kAdd, b, -1);
          in.b = in.a;
          in.a = a;
        } else {
          in = {TapeOp::kSub, in.self, a, b};
        }
        break;
      case Op::kMul:
        in = {TapeOp::kMul, in.self, a, b};
        break;
      case Op::kDiv:
        in = {TapeOp::kDiv, in.self, a, b};
        break;
      case Op::kPowInt:
        in = {TapeOp::kPowInt, in.self, a, -1, -1, static_cast<std::uint32_t>(n.aux)};
        break;
      case Op::kSelect:
        in = {TapeOp::kSelect, in.self, a, b, pos(n.c)};
        break;
      case Op::kCall:
      case Op::kCallGrad: {
        auto [it, fresh] = native.emplace(n.aux, static_cast<std::int32_t>(tape.natives_.size()));
        if (fresh) tape.natives_.push_back(pool.function(n.aux));
        tape.calls_.push_back(Call{it->second, 0, n.b, n.op == Op::kCallGrad ? n.c : -1});
        std::vector<std::int32_t>& args = call_args.emplace_back();
        for (std::int32_t arg : pool.call_args(ExprId{id})) args.push_back(pos(arg));
        max_arity = std::max(max_arity, static_cast<std::size_t>(n.b));
        in = {
            TapeOp::kCall, in.self, -1, -1, -1, static_cast<std::uint32_t>(tape.calls_.size() - 1)};
        break;
      }
      default:
        in = {is_binary(n.op) ? TapeOp::kBinary : TapeOp::kUnary,
              in.self,
              a,
              b,
              -1,
              static_cast<std::uint32_t>(n.op)};
    }
    pending.push_back(in);
  }
  // A folded node's instruction was emitted before its reader's: drop it.
  std::erase_if(pending,
                [&](const Pending& p) { return folded[static_cast<std::size_t>(p.self)]; });

  // The last instruction that reads each position.
  std::vector<std::int32_t> last_read(count, -1);
  for (std::size_t k = 0; k < pending.size(); ++k) {
    const Pending& in = pending[k];
    for (std::int32_t p : {in.a, in.b, in.c, in.d}) {
      if (p >= 0) last_read[static_cast<std::size_t>(p)] = static_cast<std::int32_t>(k);
    }
    if (in.op == TapeOp::kCall) {
      for (std::int32_t p : call_args[in.imm])
        last_read[static_cast<std::size_t>(p)] = static_cast<std::int32_t>(k);
    }
  }

  // Where each value is: leaves where they are read, instructions' results as allocated.
  std::vector<Operand> where(count, 0);
  for (std::size_t i = 0; i < count; ++i) {
    const Node& n = pool.node(ExprId{order[i]});
    auto slot = [&](Kind kind, int& max_slot) {
      if (n.aux < 0) throw std::invalid_argument("Tape: a negative slot");
      check_index(static_cast<std::size_t>(n.aux), "slots");
      max_slot = std::max(max_slot, n.aux);
      where[i] = operand(kind, static_cast<std::size_t>(n.aux));
    };
    switch (n.op) {
      case Op::kConst:
        check_index(tape.consts_.size(), "constants");
        where[i] = operand(kConst, tape.consts_.size());
        tape.consts_.push_back(n.value);
        break;
      case Op::kVar:
        slot(kY, tape.max_var_);
        break;
      case Op::kDer:
        slot(kYp, tape.max_der_);
        break;
      case Op::kParam:
        slot(kParam, tape.max_param_);
        break;
      case Op::kTime:
        where[i] = operand(kTime, 0);
        break;
      default:
        break;
    }
  }

  // Registers by liveness: free after the last read (most recently freed first, so the
  // working set stays small); an output goes straight to the caller's array.
  std::vector<std::uint32_t> free_regs;
  std::size_t num_regs = 0;
  tape.code_.reserve(pending.size());
  for (std::size_t k = 0; k < pending.size(); ++k) {
    const Pending& p = pending[k];
    auto at = [&](std::int32_t q) { return q >= 0 ? where[static_cast<std::size_t>(q)] : 0u; };
    Instr in{static_cast<std::uint8_t>(p.op), 0, at(p.a), at(p.b), at(p.c)};
    if (p.op == TapeOp::kPowInt || p.op == TapeOp::kUnary || p.op == TapeOp::kBinary ||
        p.op == TapeOp::kCall) {
      in.c = p.imm;
    }
    if (p.op == TapeOp::kMulAddMul || p.op == TapeOp::kMulSubMul) {
      in.c = static_cast<std::uint32_t>(tape.products_.size());
      tape.products_.emplace_back(at(p.c), at(p.d));
    }
    if (p.op == TapeOp::kCall) {
      Call& call = tape.calls_[p.imm];
      call.first_arg = static_cast<std::int32_t>(tape.call_args_.size());
      for (std::int32_t q : call_args[p.imm]) tape.call_args_.push_back(at(q));
    }
    auto release = [&](std::int32_t q) {
      if (q < 0) return;
      auto& last = last_read[static_cast<std::size_t>(q)];
      if (last != static_cast<std::int32_t>(k)) return;
      last = -1;  // once, even when read twice here
      const Operand o = where[static_cast<std::size_t>(q)];
      if ((o >> kIndexBits) == kReg) free_regs.push_back(o & kIndexMask);
    };
    release(p.a);
    release(p.b);
    release(p.c);
    release(p.d);
    if (p.op == TapeOp::kCall) {
      for (std::int32_t q : call_args[p.imm]) release(q);
    }
    // The result may take a register just freed: every operand is read before it is written.
    const auto self = static_cast<std::size_t>(p.self);
    if (first_output[self] >= 0) {
      in.dst = operand(kOut, static_cast<std::size_t>(first_output[self]));
    } else if (!free_regs.empty()) {
      in.dst = operand(kReg, free_regs.back());
      free_regs.pop_back();
    } else {
      check_index(num_regs, "registers");
      in.dst = operand(kReg, num_regs++);
    }
    where[self] = in.dst;
    if (last_read[self] < 0 && first_output[self] < 0 && (in.dst >> kIndexBits) == kReg) {
      free_regs.push_back(in.dst & kIndexMask);  // never read (not expected; harmless)
    }
    tape.code_.push_back(in);
  }
  for (std::size_t j = 0; j < outputs.size(); ++j) {
    const auto p = static_cast<std::size_t>(pos(outputs[j].index));
    const bool written =
        first_output[p] == static_cast<std::int32_t>(j) && !is_leaf(pool.node(outputs[j]).op);
    if (!written) tape.copies_.push_back(Copy{static_cast<std::int32_t>(j), where[p]});
  }
  tape.regs_.assign(num_regs, 0.0);
  tape.scratch_args_.assign(max_arity, 0.0);
  tape.scratch_grad_.assign(max_arity, 0.0);
  return tape;
}

void Tape::evaluate(const double* y, const double* yp, const double* params, double t,
                    double* out) {
  double* r = regs_.data();
  double* args = scratch_args_.data();
  const double* from[kNumKinds] = {r, out, y, yp, params, consts_.data(), &t};
  double* to[2] = {r, out};
  auto in = [&from](Operand o) { return from[o >> kIndexBits][o & kIndexMask]; };
  for (const Instr& x : code_) {
    double& d = to[x.dst >> kIndexBits][x.dst & kIndexMask];
    switch (static_cast<TapeOp>(x.op)) {
      case TapeOp::kNeg:
        d = -in(x.a);
        break;
      case TapeOp::kAdd:
        d = in(x.a) + in(x.b);
        break;
      case TapeOp::kSub:
        d = in(x.a) - in(x.b);
        break;
      case TapeOp::kMul:
        d = in(x.a) * in(x.b);
        break;
      case TapeOp::kDiv:
        d = in(x.a) / in(x.b);
        break;
      case TapeOp::kMulAdd: {
        const double m = in(x.a) * in(x.b);
        d = m + in(x.c);
        break;
      }
      case TapeOp::kAddMul: {
        const double m = in(x.a) * in(x.b);
        d = in(x.c) + m;
        break;
      }
      case TapeOp::kMulSub: {
        const double m = in(x.a) * in(x.b);
        d = m - in(x.c);
        break;
      }
      case TapeOp::kSubMul: {
        const double m = in(x.a) * in(x.b);
        d = in(x.c) - m;
        break;
      }
      case TapeOp::kDivAdd: {
        const double q = in(x.a) / in(x.b);
        d = q + in(x.c);
        break;
      }
      case TapeOp::kAddDiv: {
        const double q = in(x.a) / in(x.b);
        d = in(x.c) + q;
        break;
      }
      case TapeOp::kDivSub: {
        const double q = in(x.a) / in(x.b);
        d = q - in(x.c);
        break;
      }
      case TapeOp::kSubDiv: {
        const double q = in(x.a) / in(x.b);
        d = in(x.c) - q;
        break;
      }
      case TapeOp::kMulAddMul: {
        const auto [e, f] = products_[x.c];
        const double m = in(x.a) * in(x.b);
        const double n = in(e)*in(f);
        d = m + n;
        break;
      }
      case TapeOp::kMulSubMul: {
        const auto [e, f] = products_[x.c];
        const double m = in(x.a) * in(x.b);
        const double n = in(e)*in(f);
        d = m - n;
        break;
      }
      case TapeOp::kPowInt:
        d = powi(in(x.a), static_cast<std::int32_t>(x.c));
        break;
      case TapeOp::kSelect:
        d = apply_select(in(x.c), in(x.a), in(x.b));
        break;
      case TapeOp::kUnary:
        d = apply_unary(static_cast<Op>(x.c), in(x.a));
        break;
      case TapeOp::kBinary:
        d = apply_binary(static_cast<Op>(x.c), in(x.a), in(x.b));
        break;
      case TapeOp::kCall: {
        const Call& call = calls_[x.c];
        const Operand* ar = call_args_.data() + call.first_arg;
        for (std::int32_t k = 0; k < call.arity; ++k) args[k] = in(ar[k]);
        const NativeFunction& f = natives_[static_cast<std::size_t>(call.native)];
        if (call.partial < 0) {
          d = f.value(args);
        } else {
          f.gradient(args, scratch_grad_.data());
          d = scratch_grad_[static_cast<std::size_t>(call.partial)];
        }
        break;
      }
    }
  }
  for (const Copy& c : copies_) out[c.out] = in(c.from);
}

JacobianTape JacobianTape::compile(ExprPool& pool, std::span<const ExprId> rows,
                                   std::span<const int> unknowns, bool with_derivatives) {
  JacobianTape jac;
  jac.num_rows_ = rows.size();
  jac.num_cols_ = unknowns.size();
  std::unordered_map<int, int> col_of;
  for (std::size_t j = 0; j < unknowns.size(); ++j) {
    if (!col_of.emplace(unknowns[j], static_cast<int>(j)).second) {
      throw std::invalid_argument(fmt::format("JacobianTape: unknown {} twice", unknowns[j]));
    }
  }
  // Candidate rows of each column from the incidence of each row, with the kinds of slot the
  // row reads (kReadsVar, kReadsDer): a row is differentiated only by the slots it reads
  // (the partial by any other slot is zero).
  constexpr int kReadsVar = 1, kReadsDer = 2;
  std::vector<std::vector<std::pair<int, int>>> rows_of(unknowns.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    Incidence inc = incidence(pool, rows[i]);
    auto note = [&](int slot, int kind) {
      auto it = col_of.find(slot);
      if (it == col_of.end()) return;
      auto& list = rows_of[static_cast<std::size_t>(it->second)];
      if (list.empty() || list.back().first != static_cast<int>(i)) {
        list.emplace_back(static_cast<int>(i), kind);
      } else {
        list.back().second |= kind;
      }
    };
    for (int v : inc.vars) note(v, kReadsVar);
    if (with_derivatives) {
      for (int v : inc.ders) note(v, kReadsDer);
    }
  }
  std::vector<ExprId> outputs;
  std::vector<double> constants;
  // Constant partials are numbered from -2 down (-1 is zero) until the tape's size is known.
  auto place = [&](ExprId e) -> std::int32_t {
    if (e == pool.zero()) return -1;
    if (auto v = pool.constant_value(e)) {
      constants.push_back(*v);
      return -1 - static_cast<std::int32_t>(constants.size());
    }
    outputs.push_back(e);
    return static_cast<std::int32_t>(outputs.size() - 1);
  };
  jac.col_start_.push_back(0);
  for (std::size_t j = 0; j < unknowns.size(); ++j) {
    Differentiator dy(pool, Slot::var(unknowns[j]));
    Differentiator dyp(pool, Slot::der(unknowns[j]));
    for (auto [i, reads] : rows_of[j]) {
      ExprId row = rows[static_cast<std::size_t>(i)];
      ExprId a = (reads & kReadsVar) != 0 ? dy(row) : pool.zero();
      ExprId b = (reads & kReadsDer) != 0 ? dyp(row) : pool.zero();
      if (a == pool.zero() && b == pool.zero()) continue;
      jac.row_.push_back(i);
      jac.col_.push_back(static_cast<int>(j));
      jac.dy_out_.push_back(place(a));
      jac.dyp_out_.push_back(place(b));
    }
    jac.col_start_.push_back(static_cast<int>(jac.row_.size()));
  }
  jac.tape_ = Tape::compile(pool, outputs);
  jac.out_.assign(outputs.size(), 0.0);
  jac.out_.insert(jac.out_.end(), constants.begin(), constants.end());
  const auto base = static_cast<std::int32_t>(outputs.size());
  for (auto* list : {&jac.dy_out_, &jac.dyp_out_}) {
    for (std::int32_t& k : *list) {
      if (k < -1) k = base + (-2 - k);
    }
  }
  return jac;
}

void JacobianTape::evaluate(const double* y, const double* yp, const double* params, double t,
                            double cj, double* values) {
  tape_.evaluate(y, yp, params, t, out_.data());
  for (std::size_t k = 0; k < row_.size(); ++k) {
    std::int32_t a = dy_out_[k];
    std::int32_t b = dyp_out_[k];
    double v = a >= 0 ? out_[static_cast<std::size_t>(a)] : 0.0;
    if (b >= 0) v += cj * out_[static_cast<std::size_t>(b)];
    values[k] = v;
  }
}

}  // namespace hcc::solver
