// Compiled evaluation of many expressions at once: the hot loop of Newton and IDA.
//
// Design: a tape is the topological order of all its outputs' nodes flattened into an array
// of fixed-size instructions, evaluated by a single switch: no virtual calls, no recursion,
// no allocation (native calls gather their arguments into a preallocated scratch area). Each
// shared subexpression is a single instruction, so it is computed once per evaluation.
//
// Operands name a value by kind and index: a register, an output already written, y, y',
// a parameter, a constant or t. Leaves are therefore no instructions (an operation reads
// y[i] or a constant where it is), and an output is written by the instruction that computes
// it straight into the caller's array. Registers hold the remaining intermediate values and
// are allocated by liveness: a register is free again after the last instruction that reads
// it, so the register file stays a few dozen doubles (in L1) however large the tape; before,
// each node had a register of its own and a residual of 100,000 unknowns walked through
// megabytes of them. A few common patterns are one instruction: a * b + c, c + a * b,
// a * b - c, c - a * b, a * b + e * f, a * b - e * f, the same four with a / b (each product
// or quotient is rounded to double first: no fused multiply-add, the file is compiled with
// -ffp-contract=off, so the result is bit for bit the unfused one), and a sum or difference
// with a negated operand (x + (-y) is x - y, exactly). A product, quotient or negation is
// folded into its user only when that user is its one reader, so nothing is computed twice. A tape
// copies the native functions it calls, so it does not refer back to its pool after compilation.
// Evaluation mutates the register file: use one tape per thread.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "solver/expr.h"

namespace hcc::solver {

/// A compiled list of outputs.
class Tape {
 public:
  Tape() = default;
  /// Compiles `outputs` (in this order) from `pool`.
  static Tape compile(const ExprPool& pool, std::span<const ExprId> outputs);

  /// Evaluates every output into `out[0 .. num_outputs())`. Null pointers are allowed for
  /// the kinds of slot the tape does not read (see `max_var_slot()` and friends). `out` must
  /// not overlap `y`, `yp` or `params`: outputs are written (and read back) during the
  /// evaluation, not at its end.
  void evaluate(const double* y, const double* yp, const double* params, double t, double* out);

  std::size_t num_outputs() const { return num_outputs_; }
  std::size_t num_instructions() const { return code_.size(); }
  /// Registers for intermediate values (after reuse by liveness).
  std::size_t num_registers() const { return regs_.size(); }
  /// Largest slot read of each kind, -1 when none (callers check their buffer sizes).
  int max_var_slot() const { return max_var_; }
  int max_der_slot() const { return max_der_; }
  int max_param_slot() const { return max_param_; }

 private:
  // An operand: kind in the top kKindBits bits, index below (see tape.cc).
  using Operand = std::uint32_t;
  struct Instr {
    std::uint8_t op;  // a TapeOp (tape.cc)
    Operand dst, a, b, c;
  };
  struct Call {
    std::int32_t native, first_arg, arity, partial;  // partial: -1 for the value
  };
  struct Copy {
    std::int32_t out;
    Operand from;
  };
  std::vector<Instr> code_;
  std::vector<double> regs_;
  std::vector<double> consts_;
  std::vector<Copy> copies_;  // outputs no instruction writes (leaves, repeated outputs)
  std::vector<std::pair<Operand, Operand>> products_;  // second products of fused sums
  std::vector<Call> calls_;
  std::vector<Operand> call_args_;
  std::vector<NativeFunction> natives_;
  std::vector<double> scratch_args_;
  std::vector<double> scratch_grad_;
  std::size_t num_outputs_ = 0;
  int max_var_ = -1;
  int max_der_ = -1;
  int max_param_ = -1;
};

/// A sparse Jacobian J = dF/dy + cj * dF/dy' restricted to chosen unknowns, with its pattern.
///
/// Column j is unknown `unknowns[j]` (a Var slot, and with `with_derivatives` also the Der
/// slot of the same index); row i is `rows[i]`. Entries are stored column-major (CSC order:
/// by column, rows ascending), exactly what SUNDIALS' CSC matrix and a dense fill need.
/// Entries whose partials fold to zero are not in the pattern.
class JacobianTape {
 public:
  JacobianTape() = default;
  static JacobianTape compile(ExprPool& pool, std::span<const ExprId> rows,
                              std::span<const int> unknowns, bool with_derivatives);

  /// Values of the entries, in pattern order, into `values[0 .. nnz())`.
  void evaluate(const double* y, const double* yp, const double* params, double t, double cj,
                double* values);

  std::size_t nnz() const { return row_.size(); }
  std::size_t num_rows() const { return num_rows_; }
  std::size_t num_cols() const { return num_cols_; }
  /// Row and column of each entry.
  std::span<const int> entry_rows() const { return row_; }
  std::span<const int> entry_cols() const { return col_; }
  /// CSC column pointers (size num_cols() + 1).
  std::span<const int> column_starts() const { return col_start_; }

 private:
  Tape tape_;
  std::vector<int> row_, col_, col_start_;
  // Each partial's value in out_, -1 if zero: the tape's outputs first, then the partials
  // that fold to a constant (stored once at compilation, not evaluated).
  std::vector<std::int32_t> dy_out_, dyp_out_;
  std::vector<double> out_;
  std::size_t num_rows_ = 0;
  std::size_t num_cols_ = 0;
};

}  // namespace hcc::solver
