#include "solver/tape.h"

#include <algorithm>
#include <stdexcept>
#include <unordered_map>

#include <fmt/format.h>

#include "solver/derivative.h"
#include "solver/id_map.h"
#include "solver/ops.h"

namespace hcc::solver {

Tape Tape::compile(const ExprPool& pool, std::span<const ExprId> outputs) {
  Tape tape;
  std::vector<std::int32_t> order = topological_order(pool, outputs);
  IdMap reg;                                     // node -> register
  std::unordered_map<int, std::int32_t> native;  // pool function id -> tape native
  std::size_t max_arity = 0;
  reg.reserve(order.size());
  tape.regs_.reserve(order.size());
  for (std::int32_t id : order) {
    const Node& n = pool.node(ExprId{id});
    auto dst = static_cast<std::int32_t>(tape.regs_.size());
    tape.regs_.push_back(n.op == Op::kConst ? n.value : 0.0);
    reg.emplace(id, dst);
    if (n.op == Op::kConst) continue;  // preloaded, no instruction
    Instr in{n.op, dst, -1, -1, -1, n.aux};
    switch (n.op) {
      case Op::kVar:
        tape.max_var_ = std::max(tape.max_var_, n.aux);
        break;
      case Op::kDer:
        tape.max_der_ = std::max(tape.max_der_, n.aux);
        break;
      case Op::kParam:
        tape.max_param_ = std::max(tape.max_param_, n.aux);
        break;
      case Op::kTime:
        break;
      case Op::kCall:
      case Op::kCallGrad: {
        auto [it, fresh] = native.emplace(n.aux, static_cast<std::int32_t>(tape.natives_.size()));
        if (fresh) tape.natives_.push_back(pool.function(n.aux));
        in.aux = it->second;
        in.a = static_cast<std::int32_t>(tape.arg_regs_.size());
        in.b = n.b;
        in.c = n.c;
        for (std::int32_t arg : pool.call_args(ExprId{id})) tape.arg_regs_.push_back(reg.at(arg));
        max_arity = std::max(max_arity, static_cast<std::size_t>(n.b));
        break;
      }
      default:
        if (n.a >= 0) in.a = reg.at(n.a);
        if (n.b >= 0) in.b = reg.at(n.b);
        if (n.c >= 0) in.c = reg.at(n.c);
    }
    tape.code_.push_back(in);
  }
  for (ExprId out : outputs) tape.outputs_.push_back(reg.at(out.index));
  tape.scratch_args_.assign(max_arity, 0.0);
  tape.scratch_grad_.assign(max_arity, 0.0);
  return tape;
}

void Tape::evaluate(const double* y, const double* yp, const double* params, double t,
                    double* out) {
  double* r = regs_.data();
  double* args = scratch_args_.data();
  for (const Instr& in : code_) {
    double& d = r[in.dst];
    switch (in.op) {
      case Op::kVar:
        d = y[in.aux];
        break;
      case Op::kDer:
        d = yp[in.aux];
        break;
      case Op::kParam:
        d = params[in.aux];
        break;
      case Op::kTime:
        d = t;
        break;
      case Op::kNeg:
        d = -r[in.a];
        break;
      case Op::kAdd:
        d = r[in.a] + r[in.b];
        break;
      case Op::kSub:
        d = r[in.a] - r[in.b];
        break;
      case Op::kMul:
        d = r[in.a] * r[in.b];
        break;
      case Op::kDiv:
        d = r[in.a] / r[in.b];
        break;
      case Op::kPowInt:
        d = powi(r[in.a], in.aux);
        break;
      case Op::kSelect:
        d = apply_select(r[in.c], r[in.a], r[in.b]);
        break;
      case Op::kCall:
      case Op::kCallGrad: {
        const std::int32_t* ar = arg_regs_.data() + in.a;
        for (std::int32_t k = 0; k < in.b; ++k) args[k] = r[ar[k]];
        const NativeFunction& f = natives_[static_cast<std::size_t>(in.aux)];
        if (in.op == Op::kCall) {
          d = f.value(args);
        } else {
          f.gradient(args, scratch_grad_.data());
          d = scratch_grad_[static_cast<std::size_t>(in.c)];
        }
        break;
      }
      default:
        // Remaining unary and binary ops; the shared kernels keep folding and tapes identical.
        d = in.b < 0 ? apply_unary(in.op, r[in.a]) : apply_binary(in.op, r[in.a], r[in.b]);
    }
  }
  for (std::size_t i = 0; i < outputs_.size(); ++i) out[i] = r[outputs_[i]];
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
  // Candidate rows of each column from the incidence of each row.
  std::vector<std::vector<int>> rows_of(unknowns.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    Incidence inc = incidence(pool, rows[i]);
    auto note = [&](int slot) {
      auto it = col_of.find(slot);
      if (it == col_of.end()) return;
      auto& list = rows_of[static_cast<std::size_t>(it->second)];
      if (list.empty() || list.back() != static_cast<int>(i)) list.push_back(static_cast<int>(i));
    };
    for (int v : inc.vars) note(v);
    if (with_derivatives) {
      for (int v : inc.ders) note(v);
    }
  }
  std::vector<ExprId> outputs;
  jac.col_start_.push_back(0);
  for (std::size_t j = 0; j < unknowns.size(); ++j) {
    Differentiator dy(pool, Slot::var(unknowns[j]));
    Differentiator dyp(pool, Slot::der(unknowns[j]));
    for (int i : rows_of[j]) {
      ExprId row = rows[static_cast<std::size_t>(i)];
      ExprId a = dy(row);
      ExprId b = with_derivatives ? dyp(row) : pool.zero();
      if (a == pool.zero() && b == pool.zero()) continue;
      jac.row_.push_back(i);
      jac.col_.push_back(static_cast<int>(j));
      jac.dy_out_.push_back(a == pool.zero() ? -1 : static_cast<std::int32_t>(outputs.size()));
      if (a != pool.zero()) outputs.push_back(a);
      jac.dyp_out_.push_back(b == pool.zero() ? -1 : static_cast<std::int32_t>(outputs.size()));
      if (b != pool.zero()) outputs.push_back(b);
    }
    jac.col_start_.push_back(static_cast<int>(jac.row_.size()));
  }
  jac.tape_ = Tape::compile(pool, outputs);
  jac.out_.assign(outputs.size(), 0.0);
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
