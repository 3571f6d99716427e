// The interval phase: F(t, y, y', p) = 0 integrated by SUNDIALS IDA.
//
// Design: the system arrives as expressions and is compiled once into a residual tape, a
// root-function tape and a Jacobian tape giving dF/dy + cj dF/dy' exactly, in CSC order.
// That one pattern serves both linear solvers: below `sparse_threshold` unknowns the entries
// are scattered into a dense SUNDIALS matrix (dense LU wins for small systems), above it they
// are copied straight into a KLU CSC matrix. SUNDIALS stays out of this header (pimpl), so
// callers do not inherit its C headers. Every SUNDIALS call is checked and a failure becomes
// an `IdaError` naming the function, the flag and the time, plus the last message IDA's
// error handler produced (the handler replaces IDA's printing to stderr). Exceptions thrown
// by callbacks (a native function, say) are caught at the C boundary, IDA is told to stop,
// and the exception is rethrown from the call that started it. A non-finite residual is
// reported to IDA as recoverable, so it retries with a smaller step.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/expr.h"

namespace hcc::solver {

/// A failed SUNDIALS call.
class IdaError : public std::runtime_error {
 public:
  /// `flag_name` is SUNDIALS' name of `flag` (e.g. "IDA_CONV_FAIL"); `detail` IDA's message.
  IdaError(std::string function, int flag, std::string flag_name, double t,
           const std::string& detail = "");
  const std::string& function() const { return function_; }
  int flag() const { return flag_; }
  const std::string& flag_name() const { return flag_name_; }
  double time() const { return t_; }

 private:
  std::string function_;
  int flag_;
  std::string flag_name_;
  double t_;
};

/// Throws `IdaError` when `flag` < 0 (an IDA function's return value); names the flag with
/// IDAGetReturnFlagName.
void check_ida(int flag, const char* function, double t, const std::string& detail = "");
/// The same for the IDALS linear-solver interface (IDAGetLinReturnFlagName).
void check_ida_ls(int flag, const char* function, double t, const std::string& detail = "");

enum class LinearSolverKind { kAuto, kDense, kSparse };

/// Options of `IntervalSolver`.
/// Which N_Vector implementation IDA works on (docs/performance.md, docs/dependencies.md).
enum class VectorKind {
  kDefault,  ///< from the environment: HCC_NVECTOR=sundials is kSundialsSerial, else kProject
  kProject,  ///< the project's serial vector (solver/fast_vector.h), optimised
  kSundialsSerial,  ///< SUNDIALS' packaged NVECTOR_SERIAL, fused operations off (its default)
};

/// The environment variable that selects the vector for VectorKind::kDefault.
inline constexpr const char* kVectorEnvVar = "HCC_NVECTOR";

/// VectorKind::kDefault resolved: kProject unless HCC_NVECTOR is "sundials"; HCC_NVECTOR
/// unset, empty or "hcc" is kProject; another value throws std::invalid_argument.
VectorKind resolve_vector_kind(VectorKind kind);

struct IdaOptions {
  double rtol = 1e-6;
  /// One absolute tolerance for every unknown, or one per unknown.
  std::vector<double> atol{1e-8};
  LinearSolverKind linear_solver = LinearSolverKind::kAuto;
  /// With kAuto, sparse KLU from this many unknowns on.
  std::size_t sparse_threshold = 64;
  long max_steps = 100000;  ///< per IDASolve call
  /// When IDA has taken max_steps with steady steps (not collapsed: kSteadyStepFraction in
  /// ida_solver.cc), `advance` calls it again instead of failing with IDA_TOO_MUCH_WORK.
  bool continue_steady_steps = true;
  double max_step = 0.0;      ///< 0: no limit
  double initial_step = 0.0;  ///< 0: IDA's estimate
  /// Leave algebraic unknowns out of the local error test (needs `differential`).
  bool suppress_algebraic = false;
  VectorKind vector = VectorKind::kDefault;
  /// Called before every residual evaluation (IDA's steps, IDACalcIC). What it throws is
  /// kept, the residual reports an unrecoverable failure, and `advance` or `calc_ic`
  /// rethrows it once IDA has returned: how a long interval is interrupted from outside
  /// without throwing through SUNDIALS. Empty: nothing is called.
  std::function<void()> interrupt_poll;
};

/// The DAE of one mode. Unknown i is `Var(i)` / `Der(i)` in the residuals.
struct DaeSystem {
  std::vector<ExprId> residuals;  ///< F_i = 0, one per unknown
  std::vector<ExprId> roots;      ///< guard functions g_k; IDA stops where one changes sign
  /// Which unknowns are differential (appear as y'). Empty: inferred from the residuals.
  std::vector<bool> differential;
};

/// How `advance` ended.
enum class StepOutcome { kReachedTout, kRoot, kStopTime };

struct StepResult {
  StepOutcome outcome = StepOutcome::kReachedTout;
  double t = 0.0;
  /// For kRoot: per root function, +1 / -1 when it crossed zero increasing / decreasing, else 0.
  std::vector<int> roots;
  /// For kRoot: found inside a step whose ends had the same signs (the crossing and back
  /// fell within one step, IntervalSolver::Impl::scan_step); IDA itself stands past `t`,
  /// so it must be restarted (`init`) to go on from there.
  bool inside_step = false;
  /// For kRoot: some root function is exactly zero at `t` (a flat stretch of a guard at
  /// its boundary, sin(x) = 1 - 1e-9 in floating point): going on without `init` makes
  /// IDA stop on that zero again and fail (IDA_ILL_INPUT, "root found at and very near
  /// t"); a restart there treats it as a root function starting at zero.
  bool on_zero = false;
};

/// Counters from IDA since the last `init`.
struct IdaStats {
  long steps = 0;
  long residual_evals = 0;
  long jacobian_evals = 0;
  long error_test_failures = 0;
  long nonlinear_conv_failures = 0;
  long root_evals = 0;
};

/// `IntervalSolver::project` solves a dense n x n system per iteration: beyond this size it
/// declines (the reduced systems of mechanisms are far smaller).
inline constexpr std::size_t kMaxProjectionSize = 400;
/// Newton iterations of `IntervalSolver::project`: it starts a local error away from the
/// solution and converges quadratically, so two or three are enough.
inline constexpr int kProjectionIterations = 4;

/// Which initial values `calc_ic` may change.
enum class CalcIcMode {
  kAlgebraicAndDerivatives,  ///< given differential y, compute algebraic y and all y'
  kStates,                   ///< given y', compute all y
};

/// Integrates one `DaeSystem` over intervals, with root finding and stop times.
class IntervalSolver {
 public:
  /// Compiles the system (residual, Jacobian and root tapes) and chooses the linear solver.
  /// `num_params` is the size of the parameter vector the expressions read.
  IntervalSolver(ExprPool& pool, const DaeSystem& system, const IdaOptions& options,
                 std::size_t num_params = 0);
  ~IntervalSolver();
  IntervalSolver(const IntervalSolver&) = delete;
  IntervalSolver& operator=(const IntervalSolver&) = delete;

  std::size_t size() const;
  bool is_sparse() const;
  /// kProject or kSundialsSerial: the vector IDA works on.
  VectorKind vector_kind() const;
  std::size_t jacobian_nnz() const;
  /// The differential flags in use (given or inferred).
  const std::vector<bool>& differential() const;

  /// Parameter values read by the expressions (copied; takes effect at the next evaluation).
  void set_params(std::span<const double> params);

  /// Starts (or restarts, after a discrete change) integration at t0 from (y0, yp0).
  /// The first call creates IDA's memory (IDAInit); later ones use IDAReInit. Clears any
  /// stop time.
  void init(double t0, std::span<const double> y0, std::span<const double> yp0);
  /// Same as `init`; the name reads better after a point phase.
  void reinit(double t0, std::span<const double> y0, std::span<const double> yp0) {
    init(t0, y0, yp0);
  }
  /// Makes the current (y, y') consistent (IDACalcIC) using `tout1` as the direction and
  /// scale of the first step; the corrected values are then `y()` and `yp()`.
  void calc_ic(double tout1, CalcIcMode mode = CalcIcMode::kAlgebraicAndDerivatives);

  /// A known event time: `advance` will not step past it (IDASetStopTime).
  void set_stop_time(double tstop);

  /// Integrates towards `tout` and returns at `tout` (interpolated, IDA_NORMAL), at a root, or
  /// at the stop time, whichever comes first. Afterwards `t()`, `y()`, `yp()` are there.
  StepResult advance(double tout);

  /// The k-th derivative of the interpolating polynomial at `t`, which must lie in the last
  /// step taken (IDAGetDky). k = 0 is the solution.
  void dense_output(double t, int k, std::span<double> out) const;

  double t() const;
  std::span<const double> y() const;
  std::span<const double> yp() const;
  IdaStats stats() const;
  /// How far IDA has integrated internally (IDAGetCurrentTime): at or after `t()`, which
  /// may be interpolated (a root, an output time); `t()` before `init`.
  double current_time() const;
  /// The step size IDA will try next (IDAGetCurrentStep); 0 before `init`.
  double current_step() const;
  /// Makes the current (y, y') (after `advance`: interpolated at tout, a root or the stop
  /// time) satisfy F = 0 again by Newton with the exact Jacobian, changing only the values
  /// of the algebraic unknowns and the derivatives of the differential ones (IDACalcIC's
  /// partition), so the states keep IDA's values. For a system run with
  /// `suppress_algebraic`, whose algebraic unknowns IDA's polynomial does not keep accurate
  /// between steps. IDA's own history is not touched. Returns false, leaving (y, y') as they
  /// were, when the system has more than kMaxProjectionSize unknowns (not supported yet:
  /// a sparse projection) or Newton does not reduce the residual.
  bool project();

  /// |local error estimate| x error weight per unknown after the last step (or failure):
  /// above 1 means IDA cannot meet the tolerances there. Empty before the first step.
  std::vector<double> weighted_local_errors() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hcc::solver
