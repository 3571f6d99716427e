// Compiled evaluation of many expressions at once: the hot loop of Newton and IDA.
//
// Design: a tape is the topological order of all its outputs' nodes flattened into an array
// of fixed-size instructions over one contiguous register file (one double per node). Each
// shared subexpression is a single instruction, so it is computed once per evaluation;
// constants are preloaded registers. Evaluation is a single switch over the instructions:
// no virtual calls, no recursion, no allocation (native calls gather their arguments into a
// preallocated scratch area). The trade-off is one register per node rather than a
// register allocator: memory is proportional to the tape, which stays in cache for the
// block and system sizes a mode has. A tape copies the native functions it calls, so it
// does not refer back to its pool after compilation. Evaluation mutates the register file:
// use one tape per thread.
#pragma once

#include <cstdint>
#include <span>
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
  /// the kinds of slot the tape does not read (see `max_var_slot()` and friends).
  void evaluate(const double* y, const double* yp, const double* params, double t, double* out);

  std::size_t num_outputs() const { return outputs_.size(); }
  std::size_t num_instructions() const { return code_.size(); }
  /// Largest slot read of each kind, -1 when none (callers check their buffer sizes).
  int max_var_slot() const { return max_var_; }
  int max_der_slot() const { return max_der_; }
  int max_param_slot() const { return max_param_; }

 private:
  struct Instr {
    Op op;
    std::int32_t dst, a, b, c, aux;
  };
  std::vector<Instr> code_;
  std::vector<double> regs_;
  std::vector<std::int32_t> outputs_;   // register of each output
  std::vector<std::int32_t> arg_regs_;  // native call arguments, by offset
  std::vector<NativeFunction> natives_;
  std::vector<double> scratch_args_;
  std::vector<double> scratch_grad_;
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
  std::vector<std::int32_t> dy_out_, dyp_out_;  // tape output of each partial, -1 if zero
  std::vector<double> out_;
  std::size_t num_rows_ = 0;
  std::size_t num_cols_ = 0;
};

}  // namespace hcc::solver
