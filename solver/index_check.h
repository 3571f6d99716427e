// Structural index detection for the DAE of a mode.
//
// Design: IDA integrates index-1 (and ODE-like) systems only. A DAE F(t, y, y') = 0 is
// structurally of index at most 1 when the matrix [dF/dy'_d | dF/dy_a] (differential unknowns
// through their derivative, algebraic unknowns through their value) is structurally
// nonsingular: a perfect matching of equations to those columns. This is the same matching
// machinery as the BLT analysis, so the failure report is the same Dulmage-Mendelsohn one:
// the equations with nothing left to determine (typically a position constraint whose
// unknowns are all differential) and the unknowns nothing determines (typically a Lagrange
// multiplier). Index reduction (Pantelides, dummy derivatives) is not implemented; the
// report says so, so a model author can restate the constraint (a position constraint at
// acceleration level).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "solver/expr.h"

namespace hcc::solver {

/// Result of `check_structural_index`.
struct IndexReport {
  bool index_at_most_one = true;
  /// When not: the equations and unknowns (both 0-based) involved.
  std::vector<int> equations;
  std::vector<int> variables;
  /// Empty when fine; otherwise a sentence naming them by index (callers with names should
  /// build their own from the vectors).
  std::string message;
};

/// From incidence: `vars[e]` / `ders[e]` are the unknowns equation e reads as y / y'.
/// `differential[i]`: unknown i is differential; empty means "appears as y' somewhere".
IndexReport check_structural_index(std::size_t num_unknowns, std::span<const std::vector<int>> vars,
                                   std::span<const std::vector<int>> ders,
                                   std::vector<bool> differential = {});

/// The same from residual expressions (unknown i is Var(i) / Der(i)).
IndexReport check_structural_index(const ExprPool& pool, std::span<const ExprId> residuals,
                                   std::vector<bool> differential = {});

}  // namespace hcc::solver
