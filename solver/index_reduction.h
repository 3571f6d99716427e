// Index reduction by dummy derivatives: a DAE of any structural index as an index-1 DAE that
// keeps every original constraint (no drift).
//
// Design: three stages, each usable alone. (1) Pantelides' algorithm (solver/pantelides.h)
// says how often each equation must be differentiated. (2) The equations are differentiated
// symbolically (solver/derivative.h, `time_derivative`) in a *working* representation where
// every derivative order of an unknown is its own variable: working variable w is `Var(w)`,
// and d/dt Var(w) is Var(next order of w). (3) The dummy-derivative method of S. E. Mattsson
// and G. Söderlind ("Index reduction in differential-algebraic equations using dummy
// derivatives", SIAM J. Sci. Comput. 14(3), 1993) chooses, level by level from the highest
// differentiated equations down, which derivatives become algebraic unknowns ("dummy
// derivatives"): at level j, h_j are the equations of that level that are derivatives of
// others and z_j the candidate derivatives (level 1: each unknown's highest derivative of
// order >= 1; level j+1: the derivatives one order below the dummies of level j); |h_j|
// columns of the Jacobian dh_j/dz_j forming a nonsingular matrix M_j are chosen by QR with
// column pivoting (Eigen) at the current point, and those derivatives are dummies. M-S pick
// columns block by block of the BLT form; choosing among all columns at once is equivalent
// for nonsingularity and simpler (a cost for very large systems, noted in the docs). The
// index-1 system is then the original equations AND all their derivatives, with the dummies
// as algebraic unknowns: the constraints stay in the system, so the solution cannot drift
// off them. Which derivatives are dummies depends on the point (a pendulum cannot use y as
// its state where the rod is horizontal): `quality` measures how well the current choice
// is conditioned, and the runtime re-selects (and restarts IDA at the same point, which is
// consistent for the new system too) when `should_reselect` says so.
//
// Slots of the reduced system: the input slots keep their numbers (so y[i] is still input
// unknown i); new slots (higher derivatives, dummies) follow. For each input unknown x with
// highest order c in the reduced system and lowest dummy order d (c + 1 when none), the
// orders below d are x, x', ... as Var slots linked by Der(x^(k)) - Var(x^(k+1)) = 0, except
// that a non-dummy highest order is Der(slot of order c - 1) itself; dummy orders are
// algebraic Var slots (so x^(d-1) is algebraic too: its derivative is a dummy).
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "solver/expr.h"
#include "solver/higher_derivatives.h"
#include "solver/ida_solver.h"
#include "solver/pantelides.h"
#include "solver/tape.h"

namespace hcc::solver {

/// `should_reselect` asks for new dummies when the current choice's growth factor (see
/// SelectionQuality) exceeds this multiple of a fresh choice's. A fresh QR choice has growth
/// near 1; 4 keeps a selection until a clearly better one exists, so states do not flip back
/// and forth (each flip restarts IDA) while M_j stays far from singular (its pivots stay
/// within a factor 4 of the best available).
inline constexpr double kReselectGrowth = 4.0;

/// A DAE F(t, y, y') = 0 before reduction. Unknown slots 0 .. num_slots-1 are `Var` / `Der`
/// in the residuals; a slot s with derivative_of[s] = x >= 0 *is* x' (a lowered higher
/// derivative, see DerivativeSlots) and needs no equation saying so. There must be one
/// residual per slot whose derivative_of is -1.
struct DaeInput {
  std::vector<ExprId> residuals;
  std::size_t num_slots = 0;
  /// Empty, or one entry per slot (-1: an unknown of its own).
  std::vector<int> derivative_of;
};

/// The dummy derivatives chosen at one point: `levels[j]` holds the working variables chosen
/// at level j + 1 (see the file comment).
struct DummySelection {
  std::vector<std::vector<int>> levels;
  /// All of them, ascending.
  std::vector<int> all() const;
  friend bool operator==(const DummySelection&, const DummySelection&) = default;
};

/// How well a selection is conditioned at a point (maxima over the levels).
struct SelectionQuality {
  /// max |(M_j^{-1} H_j)_{ik}|: 1 when every candidate column is best expressed by the
  /// chosen ones; large when a column outside the choice dominates (the chosen matrix is
  /// becoming singular, e.g. y as the state of a pendulum near horizontal). Infinite when M_j
  /// is singular.
  double growth = 1.0;
  /// The 2-norm condition number of M_j (infinite when singular).
  double condition = 1.0;
};

/// One residual of the reduced system: equation `original` differentiated `order` times, or
/// (original = -1) the link saying slot of `link` is the derivative of `link.order - 1`.
struct ReducedEquation {
  int original = -1;
  int order = 0;
  VarRef link{};
};

/// Where a working variable's value lives in the reduced system: y[slot], or yp[slot] when
/// `derivative` (a non-dummy highest derivative is Der of the slot below it).
struct Location {
  int slot = -1;
  bool derivative = false;
};

/// The index-1 system for one selection of dummy derivatives.
struct ReducedDae {
  /// Residuals and differential flags (roots empty: rewrite guards with `rewrite`).
  DaeSystem system;
  std::vector<ReducedEquation> equations;  ///< per residual
  std::vector<VarRef> slot_variable;       ///< per slot: which derivative Var(slot) holds
  std::vector<Location> location;          ///< per working variable
  std::vector<VarRef> dummies;             ///< the dummy derivatives (algebraic unknowns)
  std::vector<VarRef> states;              ///< the differential slots' variables

  std::size_t size() const { return slot_variable.size(); }
  /// Values of the working variables -> (y, yp) of the reduced system (sizes size()). yp of a
  /// slot is the value of its next order where the system has one, else 0.
  void to_point(std::span<const double> values, std::span<double> y, std::span<double> yp) const;
  /// (y, yp) of the reduced system -> values of the working variables.
  void from_point(std::span<const double> y, std::span<const double> yp,
                  std::span<double> values) const;
  /// An expression over the input slots (a guard, an output) over the reduced slots. Throws
  /// std::invalid_argument when it reads a derivative the reduced system does not have.
  ExprId rewrite(ExprPool& pool, ExprId input_expr) const;

  // For the conversions: working variable of each slot and of each input slot, and the next
  // order of each working variable (-1 at the top).
  std::vector<int> slot_working;
  std::vector<int> input_variable;
  std::vector<int> next_variable;
};

/// Stages (1) and (2) for one DAE, and stage (3) at any point. Keeps a reference to the pool;
/// not thread-safe (it evaluates through its own tapes).
class IndexReduction {
 public:
  /// Runs Pantelides and differentiates. Throws IndexReductionError (structurally singular,
  /// too many differentiations; its unknowns are input slots of base unknowns, but the
  /// message numbers them among the base unknowns only), std::runtime_error (a native
  /// function without a second derivative), std::invalid_argument (malformed input).
  IndexReduction(ExprPool& pool, const DaeInput& input);

  const PantelidesResult& structure() const { return structure_; }
  /// False when no equation is differentiated: `build` then returns the input (plus the links
  /// of lowered higher derivatives) unchanged.
  bool reduced() const { return structure_.reduced(); }

  /// Working variables: slot numbers of the input first (variable s is input slot s), then
  /// the higher derivatives the reduction adds. `unknown` is an input slot with no
  /// derivative_of (a "base" unknown).
  std::span<const VarRef> variables() const { return variables_; }
  /// Index of a working variable, -1 if the reduced system has no such derivative.
  int variable(VarRef v) const;
  /// Working equations: originals 0 .. n-1 (in input order), then their derivatives by
  /// increasing order; (original, order) of each.
  std::span<const ReducedEquation> equations() const { return equation_refs_; }
  /// The working equations as expressions over the working variables (Var(w)); for tests and
  /// diagnostics.
  std::span<const ExprId> working_residuals() const { return working_; }

  /// Working values from a point of the input system (y, yp over the input slots); orders
  /// the input does not hold (x'' of an x with no slot for x') are 0.
  std::vector<double> values_from_input(std::span<const double> y,
                                        std::span<const double> yp) const;

  /// Stage (3): dummy derivatives at `values` (one per working variable). Throws
  /// IndexReductionError naming the equations when the differentiated equations are singular
  /// in their highest derivatives at this point (no choice works).
  DummySelection select(std::span<const double> values, std::span<const double> params,
                        double t) const;
  /// Conditioning of `selection` at a point.
  SelectionQuality quality(const DummySelection& selection, std::span<const double> values,
                           std::span<const double> params, double t) const;
  /// `quality(...).growth` alone, without the condition number (an SVD per level): what a
  /// caller checking every few steps needs.
  double growth(const DummySelection& selection, std::span<const double> values,
                std::span<const double> params, double t) const;
  /// True when a fresh selection at this point is clearly better (kReselectGrowth); then
  /// `select` gives it.
  bool should_reselect(const DummySelection& selection, std::span<const double> values,
                       std::span<const double> params, double t) const;

  /// The index-1 system for `selection` (any selection `select` returned).
  ReducedDae build(const DummySelection& selection) const;

 private:
  SelectionQuality measure(const DummySelection& selection, std::span<const double> values,
                           std::span<const double> params, double t, bool with_condition) const;
  struct Level {
    std::vector<int> rows;                  // working equations h_j
    std::vector<int> candidates;            // working variables that may be chosen at this level
    std::vector<int> entry_row, entry_col;  // nonzero partials (indices into rows/candidates)
    mutable Tape tape;                      // their values, in entry order
  };
  // d h_j / d z_j at a point, rows x chosen candidate columns (dense, row-major).
  std::vector<double> jacobian(const Level& level, std::span<const int> cols,
                               std::span<const double> values, std::span<const double> params,
                               double t) const;
  std::vector<int> candidates_at(std::size_t j, const DummySelection& selection) const;

  ExprPool& pool_;
  DaeInput input_;
  PantelidesResult structure_;
  std::vector<int> base_;                 // input slot -> compact base index
  std::vector<int> base_slot_;            // compact base index -> input slot
  std::vector<VarRef> variables_;         // (base input slot, order)
  std::vector<std::vector<int>> var_of_;  // per base: working variable of each order
  std::vector<ExprId> working_;
  std::vector<ReducedEquation> equation_refs_;
  std::vector<std::vector<int>> equation_of_;  // per original equation: working eq per order
  std::vector<Level> levels_;
};

}  // namespace hcc::solver
