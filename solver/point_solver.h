// Solving the equations of one instant (a point phase) in BLT order.
//
// Design: the structure is analysed once at construction (so a mode's point system is
// compiled once and reused): a structurally singular system is rejected right there with a
// `StructureError` naming the over- and under-determined equations and unknowns. Each block
// is then prepared for the cheapest correct method: a 1x1 block whose equation is linear in
// its unknown (the derivative does not mention it) is an explicit assignment
// x = -F(x=0) / (dF/dx), exact in one evaluation; every other block gets a damped Newton
// (`NewtonBlock`, 1-D Newton for nonlinear scalars). Blocks are solved in order, each seeing
// the values of the earlier ones, and the first failure stops the solve and is reported with
// the block's equations and unknowns, so the caller can name them.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "solver/expr.h"
#include "solver/newton.h"
#include "solver/structure.h"
#include "solver/tape.h"

namespace hcc::solver {

/// Outcome of `PointSolver::solve`.
struct PointSolveResult {
  int failed_block = -1;       ///< index in BLT order, -1 on success
  std::vector<int> equations;  ///< equations of the failed block (indices as given)
  std::vector<int> unknowns;   ///< Var slots of the failed block
  NewtonResult newton;         ///< details of the failure
  bool ok() const { return failed_block < 0; }
  /// e.g. "block 2 (equations 3, 4; unknowns y[5], y[6]): singular Jacobian after ...".
  std::string message() const;
};

/// Solves `equations` (residuals, = 0) for the Var slots `unknowns`.
class PointSolver {
 public:
  /// Throws `StructureError` when the system is not well-determined; the error's result
  /// numbers equations as in `equations` and unknowns as positions in `unknowns`.
  PointSolver(ExprPool& pool, std::vector<ExprId> equations, std::vector<int> unknowns,
              const NewtonOptions& options = {});
  ~PointSolver();
  PointSolver(PointSolver&&) noexcept;
  PointSolver& operator=(PointSolver&&) noexcept;

  /// Solves in place: `y` holds the known slots and the initial guesses of the unknowns (used
  /// by Newton blocks only) and receives the solution.
  PointSolveResult solve(double* y, const double* yp, const double* params, double t);

  /// The structure, with unknowns numbered by position in the constructor's list.
  const StructureResult& structure() const { return structure_; }
  std::size_t num_blocks() const;
  /// True when block `b` is an explicit assignment (1x1, linear).
  bool is_explicit(std::size_t b) const;

 private:
  struct Step;
  std::vector<int> unknowns_;
  StructureResult structure_;
  std::vector<std::unique_ptr<Step>> steps_;
};

}  // namespace hcc::solver
