// Damped Newton iteration for one block of coupled equations.
//
// Design: blocks come out of the BLT order, so they are small (a handful to a few dozen
// unknowns) and dense Eigen LU with full pivoting is both the simplest and the most robust
// choice; it also tells singular from merely ill-conditioned. The Jacobian is exact (a
// compiled tape of symbolic partials), so there is no finite-difference step to tune.
// Globalisation is a backtracking line search on ||F||_2 (step halving with an Armijo test).
// Convergence is declared when the residual is tiny (max |F_i| <= ftol) or when a full
// Newton step is within the scaled tolerance |dx_i| <= rtol |x_i| + atol (near a regular
// root, Newton's quadratic convergence makes the remaining error far smaller than that
// step). KINSOL would add little for blocks of this size and would cost a second set of
// callbacks; it is not used.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "solver/expr.h"
#include "solver/tape.h"

namespace hcc::solver {

/// Tolerances and limits of `NewtonBlock`.
struct NewtonOptions {
  double rtol = 1e-10;  ///< relative step tolerance
  double atol = 1e-12;  ///< absolute step tolerance
  double ftol = 1e-12;  ///< residual tolerance on max |F_i|
  int max_iterations = 50;
  int max_halvings = 30;  ///< line-search halvings per iteration
};

/// Why a Newton solve stopped without a root.
enum class NewtonFailure {
  kNone,
  kSingularJacobian,  ///< the Jacobian is (numerically) singular at the iterate
  kNoConvergence,     ///< iteration limit reached
  kLineSearch,        ///< no step length reduced the residual
  kNonFinite,         ///< a residual or Jacobian entry is NaN or infinite
};
std::string_view to_string(NewtonFailure f);

/// Outcome of a solve. `worst_residual` is the position (in the block's equation list) of the
/// largest |F_i| at the last iterate (or of the first non-finite one), -1 if none.
struct NewtonResult {
  NewtonFailure failure = NewtonFailure::kNone;
  int iterations = 0;
  int worst_residual = -1;
  double max_residual = 0.0;
  bool ok() const { return failure == NewtonFailure::kNone; }
  /// e.g. "singular Jacobian after 3 iterations (largest residual |F[1]| = 2.5)".
  std::string message() const;
};

/// Newton on F(y) = 0 for the unknowns `unknowns` (Var slots) of the equations; every other
/// slot is an input read from the same arrays.
class NewtonBlock {
 public:
  NewtonBlock(ExprPool& pool, std::span<const ExprId> equations, std::span<const int> unknowns,
              const NewtonOptions& options = {});

  /// Solves in place: the unknowns' entries of `y` are the initial guess and receive the
  /// result (the last iterate on failure).
  NewtonResult solve(double* y, const double* yp, const double* params, double t);

  std::size_t size() const { return unknowns_.size(); }
  std::span<const int> unknowns() const { return unknowns_; }

 private:
  bool eval_residual(double* y, const double* yp, const double* params, double t,
                     std::vector<double>& f);

  NewtonOptions options_;
  std::vector<int> unknowns_;
  Tape residual_;
  JacobianTape jacobian_;
  std::vector<double> f_, f_trial_, x_, dx_, jac_values_, dense_;
};

}  // namespace hcc::solver
