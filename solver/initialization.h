// A consistent initial point of a DAE from start values, some fixed and some only guesses
// (what Modelica tools call the initialisation problem, with `fixed = true / false`).
//
// Design: the DAE is given over *working variables* (every derivative order of an unknown
// is its own Var slot, as IndexReduction::working_residuals writes it), so its equations,
// original and differentiated, are G(w) = 0 with n unknowns and m < n equations: the
// degrees of freedom are n - rank dG/dw. Each start value asks for w_v = c. Which of them
// to impose is decided at the start point, in priority order, by the row space of the
// Jacobian: a start whose unit row is independent of the equations' rows and of the starts
// already imposed is imposed; a *fixed* start that is not (its value follows from the
// equations and the earlier fixed values: over-specification) is redundant and is checked
// after the solve; a *guess* that is not is only Newton's starting value. Guesses are
// imposed only while degrees of freedom remain (under-specification). Newton (least-squares
// steps by QR with column pivoting, Eigen; a backtracking line search on ||F||) then solves
// G(w) = 0 with the imposed starts. A redundant fixed value that the solution does not
// reproduce (within kInitialValueTolerance) is a conflict: the result names it, the
// imposed starts and the equations its value depends on (the coefficients of its unit row
// in the rows of the others), so the caller can point at the declarations.
#pragma once

#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/expr.h"

namespace hcc::solver {

/// A start row whose component outside the span of the rows before it is below this (of
/// its unit length) is dependent on them: 1e-8 is far above the rounding of the
/// orthogonalisation (1e-15 per row) and far below any physical coupling coefficient
/// relative to its row's scale.
inline constexpr double kInitialRankTolerance = 1e-8;
/// A redundant fixed value agrees with the others when |w - c| <= this * (1 + |c|): the
/// Newton solve converges far below it, and a user's hand-computed consistent values (10+
/// digits) are well within it.
inline constexpr double kInitialValueTolerance = 1e-8;
/// Newton on the initial system stops when max |F_i| is below this.
inline constexpr double kInitialResidualTolerance = 1e-12;
inline constexpr int kInitialMaxIterations = 60;

/// One start value: working variable `variable` starts at `value`.
struct StartValue {
  int variable = -1;
  double value = 0.0;
  /// A value the user fixed: imposed when independent, else checked. Not fixed: a guess,
  /// imposed only for a degree of freedom nothing else determines.
  bool fixed = false;
};

/// The outcome of `solve_initial_point`; indices into the starts given.
struct InitialPoint {
  std::vector<double> values;     ///< the consistent point (all working variables)
  int degrees_of_freedom = 0;     ///< n - rank of the equations at the start point
  std::vector<int> imposed;       ///< starts imposed, fixed ones and guesses
  std::vector<int> redundant;     ///< fixed starts that follow from the rest (checked)
  std::vector<int> guesses_used;  ///< guesses imposed (the under-specified degrees)
  std::vector<int> unpinned;      ///< variables without a start imposed to close the system
  /// A fixed start the rest contradicts (-1: none), the value the rest gives it, and what
  /// that value depends on: imposed starts and equations (indices into the equations).
  int conflict = -1;
  double implied = 0.0;
  std::vector<int> conflict_starts;
  std::vector<int> conflict_equations;
  bool ok() const { return conflict < 0; }
};

/// The Newton solve failed (singular, no convergence): the message says how.
class InitialPointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Solves G(w) = 0 (`equations` over Var slots 0 .. num_variables-1, reading `params` and
/// time `t`) from `start_point` with `starts` as described above; starts are tried in the
/// order given (fixed ones first is the caller's choice). Throws InitialPointError.
InitialPoint solve_initial_point(ExprPool& pool, std::span<const ExprId> equations,
                                 std::size_t num_variables, std::span<const StartValue> starts,
                                 std::span<const double> start_point,
                                 std::span<const double> params, double t);

}  // namespace hcc::solver
