#include "solver/ida_solver.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <functional>
#include <limits>
#include <string_view>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>
#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <Eigen/Dense>

#include "solver/domain_error.h"
#include "solver/fast_vector.h"
#include "solver/tape.h"

namespace hcc::solver {
namespace {

// IDAGetReturnFlagName and IDAGetLinReturnFlagName return a malloc'ed string.
std::string take_name(char* name) {
  std::string s = name != nullptr ? name : "UNKNOWN";
  std::free(name);
  return s;
}

std::string with_detail(const std::string& detail) {
  return detail.empty() ? std::string() : ": " + detail;
}

double* data(N_Vector v) { return N_VGetArrayPointer(v); }

template <typename T>
T* require(T* p, const char* function, double t) {
  if (p == nullptr) throw IdaError(function, 0, "NULL (out of memory or bad input)", t);
  return p;
}

}  // namespace

VectorKind resolve_vector_kind(VectorKind kind) {
  if (kind != VectorKind::kDefault) return kind;
  const char* env = std::getenv(kVectorEnvVar);
  const std::string_view value = env != nullptr ? env : "";
  if (value.empty() || value == "hcc") return VectorKind::kProject;
  if (value == "sundials") return VectorKind::kSundialsSerial;
  throw std::invalid_argument(fmt::format(
      "{}={}: unknown vector (expected 'hcc', the default, or 'sundials')", kVectorEnvVar, value));
}

IdaError::IdaError(std::string function, int flag, std::string flag_name, double t,
                   const std::string& detail)
    : std::runtime_error(fmt::format("{} failed at t = {:.10g} with {}{}", function, t, flag_name,
                                     with_detail(detail))),
      function_(std::move(function)),
      flag_(flag),
      flag_name_(std::move(flag_name)),
      t_(t) {}

void check_ida(int flag, const char* function, double t, const std::string& detail) {
  if (flag < 0) throw IdaError(function, flag, take_name(IDAGetReturnFlagName(flag)), t, detail);
}

void check_ida_ls(int flag, const char* function, double t, const std::string& detail) {
  if (flag < 0) {
    throw IdaError(function, flag, take_name(IDAGetLinReturnFlagName(flag)), t, detail);
  }
}

struct IntervalSolver::Impl {
  std::size_t n = 0;
  std::vector<bool> differential;
  IdaOptions options;
  Tape residual;
  Tape roots;
  std::size_t num_roots = 0;
  JacobianTape jacobian;
  bool sparse = false;
  VectorKind vector = VectorKind::kProject;
  std::vector<double> params;
  std::vector<double> jac_values;

  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector yy = nullptr;
  N_Vector yp = nullptr;
  N_Vector work = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linsol = nullptr;
  double t = 0.0;
  double tout = 0.0;  // what the running `advance` asked for
  bool stop_time_set = false;
  // The roots scanned inside each step (scan_step): IDA compares a root function's signs
  // at the ends of a step only, so a guard true for less than a step (a narrow window, a
  // peak just above a threshold) is never seen.
  struct Scan {
    double t = 0.0;                      // scanned up to here
    bool valid = false;                  // g and rate at t are known
    std::vector<double> g, rate;         // the root functions and their rates of change at t
    std::vector<double> ga, gb, rb, gx;  // scratch
    N_Vector y = nullptr, yp = nullptr;
    bool found = false;  // a crossing inside a step: at `at`, directions in `dirs`
    double at = 0.0;
    std::vector<int> dirs;
  } scan;
  std::exception_ptr pending;  // exception thrown inside a callback
  // A DomainError in a trial step's residual or Jacobian: recoverable (IDA retries with a
  // smaller step); its message is added if IDA gives up.
  std::string domain_message;
  std::string last_message;  // from IDA's error handler

  ~Impl() {
    if (mem != nullptr) IDAFree(&mem);
    if (linsol != nullptr) SUNLinSolFree(linsol);
    if (matrix != nullptr) SUNMatDestroy(matrix);
    if (work != nullptr) N_VDestroy(work);
    if (scan.y != nullptr) N_VDestroy(scan.y);
    if (scan.yp != nullptr) N_VDestroy(scan.yp);
    if (yp != nullptr) N_VDestroy(yp);
    if (yy != nullptr) N_VDestroy(yy);
    if (ctx != nullptr) SUNContext_Free(&ctx);
  }

  // A SUNDIALS failure, or an exception from one of our callbacks that caused it.
  void check(int flag, const char* function) {
    if (pending) {
      std::exception_ptr e = std::exchange(pending, nullptr);
      std::rethrow_exception(e);
    }
    std::string detail = std::exchange(last_message, {});
    if (flag < 0 && !domain_message.empty()) {
      detail += (detail.empty() ? "" : "; ") +
                fmt::format("the last trial step failed: {}", domain_message);
    }
    if (flag >= 0) domain_message.clear();
    check_ida(flag, function, t, detail);
  }

  void setup(double t0);

  static int residual_fn(double tt, N_Vector y, N_Vector ypv, N_Vector rr, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      if (self->options.interrupt_poll) self->options.interrupt_poll();
      double* r = data(rr);
      self->residual.evaluate(data(y), data(ypv), self->params.data(), tt, r);
      for (std::size_t i = 0; i < self->n; ++i) {
        if (!std::isfinite(r[i])) return 1;  // recoverable: IDA retries with a smaller step
      }
      return 0;
    } catch (const DomainError& e) {
      self->domain_message = e.what();
      return 1;
    } catch (...) {
      self->pending = std::current_exception();
      return -1;
    }
  }

  bool scan_step(double tt, const double* y, const double* yp, const double* g);
  // The root functions at ts inside the last step, on IDA's interpolating polynomial
  // (IDAGetDky into the scan's vectors); false when IDA cannot give it.
  bool roots_on_polynomial(double ts, double* out);

  static int root_fn(double tt, N_Vector y, N_Vector ypv, double* gout, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      self->roots.evaluate(data(y), data(ypv), self->params.data(), tt, gout);
      // A crossing inside the step ends the integration here (IDA_RTFUNC_FAIL, which
      // `advance` turns into a root at the crossing).
      if (self->scan_step(tt, data(y), data(ypv), gout)) return 1;
      return 0;
    } catch (...) {
      self->pending = std::current_exception();
      return -1;
    }
  }

  static int jacobian_fn(double tt, double cj, N_Vector y, N_Vector ypv, N_Vector /*rr*/,
                         SUNMatrix jac, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    try {
      std::vector<double>& v = self->jac_values;
      self->jacobian.evaluate(data(y), data(ypv), self->params.data(), tt, cj, v.data());
      auto rows = self->jacobian.entry_rows();
      if (self->sparse) {
        sunindextype* colptr = SUNSparseMatrix_IndexPointers(jac);
        sunindextype* rowval = SUNSparseMatrix_IndexValues(jac);
        double* values = SUNSparseMatrix_Data(jac);
        auto starts = self->jacobian.column_starts();
        for (std::size_t j = 0; j < starts.size(); ++j) colptr[j] = starts[j];
        for (std::size_t k = 0; k < v.size(); ++k) {
          rowval[k] = rows[k];
          values[k] = v[k];
        }
      } else {
        SUNMatZero(jac);
        double* values = SUNDenseMatrix_Data(jac);  // column-major, leading dimension n
        auto cols = self->jacobian.entry_cols();
        for (std::size_t k = 0; k < v.size(); ++k) {
          values[static_cast<std::size_t>(cols[k]) * self->n + static_cast<std::size_t>(rows[k])] =
              v[k];
        }
      }
      return 0;
    } catch (const DomainError& e) {
      self->domain_message = e.what();
      return 1;
    } catch (...) {
      self->pending = std::current_exception();
      return -1;
    }
  }

  static void error_handler(int /*code*/, const char* module, const char* function, char* msg,
                            void* user) {
    auto* self = static_cast<Impl*>(user);
    self->last_message = fmt::format("[{} {}] {}", module, function, msg);
  }
};

IntervalSolver::IntervalSolver(ExprPool& pool, const DaeSystem& system, const IdaOptions& options,
                               std::size_t num_params)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.n = system.residuals.size();
  m.options = options;
  if (m.n == 0) throw std::runtime_error("not supported yet: a DAE with no unknowns");
  if (options.atol.size() != 1 && options.atol.size() != m.n) {
    throw std::invalid_argument(fmt::format("IdaOptions: {} absolute tolerances for {} unknowns",
                                            options.atol.size(), m.n));
  }
  m.differential = system.differential;
  if (m.differential.empty()) {
    m.differential.assign(m.n, false);
    for (ExprId r : system.residuals) {
      for (int d : incidence(pool, r).ders) {
        if (static_cast<std::size_t>(d) < m.n) m.differential[static_cast<std::size_t>(d)] = true;
      }
    }
  }
  if (m.differential.size() != m.n) {
    throw std::invalid_argument("DaeSystem: differential flags do not match the unknowns");
  }
  m.residual = Tape::compile(pool, system.residuals);
  if (m.residual.max_var_slot() >= static_cast<int>(m.n) ||
      m.residual.max_der_slot() >= static_cast<int>(m.n)) {
    throw std::invalid_argument("DaeSystem: a residual reads a slot beyond its unknowns");
  }
  m.roots = Tape::compile(pool, system.roots);
  m.num_roots = system.roots.size();
  if (m.roots.max_var_slot() >= static_cast<int>(m.n) ||
      m.roots.max_der_slot() >= static_cast<int>(m.n)) {
    throw std::invalid_argument("DaeSystem: a root function reads a slot beyond the unknowns");
  }
  int max_param = std::max(m.residual.max_param_slot(), m.roots.max_param_slot());
  std::vector<int> unknowns(m.n);
  for (std::size_t i = 0; i < m.n; ++i) unknowns[i] = static_cast<int>(i);
  m.jacobian = JacobianTape::compile(pool, system.residuals, unknowns, /*with_derivatives=*/true);
  max_param = std::max(max_param, static_cast<int>(num_params) - 1);
  m.params.assign(static_cast<std::size_t>(max_param + 1), 0.0);
  m.jac_values.assign(m.jacobian.nnz(), 0.0);
  m.sparse = options.linear_solver == LinearSolverKind::kSparse ||
             (options.linear_solver == LinearSolverKind::kAuto && m.n >= options.sparse_threshold);

  m.vector = resolve_vector_kind(options.vector);

  check_ida(SUNContext_Create(nullptr, &m.ctx), "SUNContext_Create", 0.0);
  const auto len = static_cast<sunindextype>(m.n);
  // IDA clones every other vector it needs from yy, so this choice covers them all.
  const bool own = m.vector == VectorKind::kProject;
  const char* maker = own ? "new_fast_vector" : "N_VNew_Serial";
  auto make = [&] { return own ? new_fast_vector(len, m.ctx) : N_VNew_Serial(len, m.ctx); };
  m.yy = require(make(), maker, 0.0);
  m.yp = require(make(), maker, 0.0);
  m.work = require(make(), maker, 0.0);
  N_VConst(0.0, m.yy);
  N_VConst(0.0, m.yp);
  if (m.sparse) {
    auto nnz = static_cast<sunindextype>(std::max<std::size_t>(m.jacobian.nnz(), 1));
    m.matrix = require(SUNSparseMatrix(len, len, nnz, CSC_MAT, m.ctx), "SUNSparseMatrix", 0.0);
    m.linsol = require(SUNLinSol_KLU(m.yy, m.matrix, m.ctx), "SUNLinSol_KLU", 0.0);
  } else {
    m.matrix = require(SUNDenseMatrix(len, len, m.ctx), "SUNDenseMatrix", 0.0);
    m.linsol = require(SUNLinSol_Dense(m.yy, m.matrix, m.ctx), "SUNLinSol_Dense", 0.0);
  }
}

IntervalSolver::~IntervalSolver() = default;

namespace {

// The rate of a root function along the solution is taken over this fraction of the step
// (a forward difference in the direction of y'): enough for the cubic below, far above
// rounding for any step IDA takes.
constexpr double kScanRateStep = 1e-6;
// The value at an extremum of the cubic model is checked against the solution's when it
// comes within this fraction of the way from the ends' values to zero: the model is a
// guide, the crossing is judged on IDA's own interpolated solution.
constexpr double kScanMargin = 0.5;
// Levels of thirds a step's scan goes down where the cubic does not resolve a root function
// (at most 3^3 = 27 parts of a step, each two evaluations and two for the rates).
constexpr int kScanDepth = 3;
// Points across a step at which a root function that changes sign over it is sampled, to
// see whether it crossed more than once (only in a step where some root crosses).
constexpr int kScanSamples = 8;
// Golden-section steps that find the solution's own turn near the cubic's, where the cubic
// comes near zero: the bracket shrinks to 0.618^60 ~ 3e-13 of a third of the part.
constexpr int kScanGolden = 60;
// The times a step's searches remember the root functions at (then they start afresh).
constexpr std::size_t kScanRemembered = 4096;
// Bisection to IDA's own root tolerance (IDA's ttol: 100 units of rounding of t and h).
constexpr double kScanTimeRounding = 100.0 * std::numeric_limits<double>::epsilon();
// IDA stops after max_steps steps in one call (IDA_TOO_MUCH_WORK). When its last step was
// at least this long relative to 1 + |t|, it was making steady progress over a long output
// step (an oscillator over --dt 10000) and the call goes on; a singularity or a very fast
// change drives the step far below this (1e-11 and less as r = 1 / (x - 0.5) blows up),
// and then the failure is reported. Each further call advances at least max_steps times
// this: the run cannot stall.
constexpr double kSteadyStepFraction = 1e-9;
constexpr int kScanBisections = 200;

// The cubic over u in [0, 1] with values g0, g1 and slopes (per unit u) d0, d1 at the ends.
double hermite(double g0, double d0, double g1, double d1, double u) {
  double u2 = u * u, u3 = u2 * u;
  return (2 * u3 - 3 * u2 + 1) * g0 + (u3 - 2 * u2 + u) * d0 + (-2 * u3 + 3 * u2) * g1 +
         (u3 - u2) * d1;
}

// Where that cubic has its extrema inside (0, 1).
std::vector<double> hermite_extrema(double g0, double d0, double g1, double d1) {
  double A = 6 * g0 + 3 * d0 - 6 * g1 + 3 * d1, B = -6 * g0 - 4 * d0 + 6 * g1 - 2 * d1, C = d0;
  std::vector<double> u;
  auto keep = [&](double x) {
    if (x > 0.0 && x < 1.0) u.push_back(x);
  };
  if (A == 0.0) {
    if (B != 0.0) keep(-C / B);
    return u;
  }
  double disc = B * B - 4 * A * C;
  if (disc < 0.0) return u;
  double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
  if (q != 0.0) keep(C / q);
  keep(q / A);
  return u;
}

int sign_of(double v) { return (v > 0.0) - (v < 0.0); }

}  // namespace

bool IntervalSolver::Impl::roots_on_polynomial(double ts, double* out) {
  if (scan.y == nullptr) {
    scan.y = N_VClone(yy);
    scan.yp = N_VClone(yy);
  }
  if (scan.y == nullptr || scan.yp == nullptr || IDAGetDky(mem, ts, 0, scan.y) != IDA_SUCCESS ||
      IDAGetDky(mem, ts, 1, scan.yp) != IDA_SUCCESS)
    return false;
  roots.evaluate(data(scan.y), data(scan.yp), params.data(), ts, out);
  return true;
}

bool IntervalSolver::Impl::scan_step(double tt, const double* y, const double* ypv,
                                     const double* g) {
  if (num_roots == 0 || mem == nullptr) return false;
  sunrealtype tn = 0.0, hused = 0.0;
  if (IDAGetCurrentTime(mem, &tn) != IDA_SUCCESS || IDAGetLastStep(mem, &hused) != IDA_SUCCESS)
    return false;
  // Only IDA's check of a step just taken: at its end, or at the output time inside it
  // (IDARcheck3); its searches between (IDARootfind) lie before, its checks at the start
  // of a call (IDARcheck2) at the scanned end.
  if (!(tt == tn || tt == tout) || !(tt > scan.t) || !(hused > 0.0)) return false;
  const double a = std::max({scan.t, t, tn - hused});
  const double h = tt - a;
  if (!(h > 0.0)) return false;
  const std::size_t R = num_roots;
  for (auto* v : {&scan.g, &scan.rate, &scan.ga, &scan.gb, &scan.rb, &scan.gx}) v->resize(R);
  auto g_at = [&](double ts, std::vector<double>& out) {
    return roots_on_polynomial(ts, out.data());
  };
  // Their rates at (ts, yv, ypv), whose values are g0.
  auto rate_at = [&](double ts, const double* yv, const double* ypv0, const double* g0,
                     std::vector<double>& out) {
    const double eps = kScanRateStep * h;
    double* shifted = data(scan.y);
    for (std::size_t i = 0; i < n; ++i) shifted[i] = yv[i] + eps * ypv0[i];
    if (!(ts + eps > ts)) {
      std::fill(out.begin(), out.end(), 0.0);
      return;
    }
    roots.evaluate(shifted, ypv0, params.data(), ts + eps, out.data());
    for (std::size_t k = 0; k < R; ++k) out[k] = (out[k] - g0[k]) / eps;
  };
  std::vector<double>& ga = scan.ga;
  std::vector<double> ra(R);
  if (scan.valid && a == scan.t) {
    ga = scan.g;
    ra = scan.rate;
  } else {
    if (!g_at(a, ga)) return false;
    std::vector<double> ya(data(scan.y), data(scan.y) + n), ypa(data(scan.yp), data(scan.yp) + n);
    rate_at(a, ya.data(), ypa.data(), ga.data(), ra);
  }
  std::copy(g, g + R, scan.gb.begin());
  rate_at(tt, y, ypv, g, scan.rb);
  const std::vector<double>& gb = scan.gb;
  const std::vector<double>& rb = scan.rb;
  // The first time in (lo, hi] where root k has left the sign it has at lo (bisection on
  // the solution; its sign at hi differs).
  // The searches of several roots often visit the same times (guards on one function with
  // different thresholds share their turns and brackets): their values, remembered for
  // this step, cost one evaluation of all the root functions each.
  std::unordered_map<double, std::vector<double>> seen;
  auto g_seen = [&](double ts) -> const std::vector<double>* {
    if (auto it = seen.find(ts); it != seen.end()) return &it->second;
    std::vector<double> v(R);
    if (!g_at(ts, v)) return nullptr;
    if (seen.size() >= kScanRemembered) seen.clear();
    return &seen.emplace(ts, std::move(v)).first->second;
  };
  auto first_crossing = [&](std::size_t k, double lo, double hi) {
    const double tol = kScanTimeRounding * (std::abs(tt) + h);
    const int s0 = sign_of(ga[k]);
    for (int i = 0; i < kScanBisections && hi - lo > tol; ++i) {
      double mid = 0.5 * (lo + hi);
      const std::vector<double>* gm = g_seen(mid);
      if (gm == nullptr) break;
      if (sign_of((*gm)[k]) != -s0) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return hi;
  };
  // The candidates: the same sign at both ends (a change of sign is IDA's own root).
  std::vector<std::size_t> cand;
  for (std::size_t k = 0; k < R; ++k) {
    if (ga[k] * gb[k] > 0.0) cand.push_back(k);
  }
  constexpr double kNone = std::numeric_limits<double>::infinity();
  // The first crossing of a candidate in (lo, hi], whose ends have their sign at a, from
  // the values at a third and two thirds of the way and the cubic through the ends'
  // values and rates (where it turns back, the solution may have crossed and come back).
  // Where that cubic misses the values between by more than kScanMargin of their distance
  // to zero, the part does not resolve the root function (it oscillates within it): its
  // thirds are searched in turn, down to kScanDepth levels.
  using Values = std::vector<double>;
  std::function<double(double, const Values&, const Values&, double, const Values&, const Values&,
                       int)>
      search = [&](double lo, const Values& glo, const Values& rlo, double hi, const Values& ghi,
                   const Values& rhi, int depth) -> double {
    const double w = hi - lo;
    const double t1 = lo + w / 3.0, t2 = lo + 2.0 * w / 3.0;
    Values g1(R), g2(R);
    if (!g_at(t1, g1) || !g_at(t2, g2)) return kNone;
    double found = kNone;
    bool unresolved = false;
    for (std::size_t k : cand) {
      const int s0 = sign_of(ga[k]);
      const double d0 = w * rlo[k], d1 = w * rhi[k];
      double bracket = kNone;
      if (sign_of(g1[k]) == -s0) {
        bracket = t1;
      } else if (sign_of(g2[k]) == -s0) {
        bracket = t2;
      } else if (sign_of(ghi[k]) == -s0) {
        bracket = hi;
      } else {
        for (double u : hermite_extrema(glo[k], d0, ghi[k], d1)) {
          const double te = lo + u * w;
          if (te >= bracket) continue;
          double p = hermite(glo[k], d0, ghi[k], d1, u);
          if (s0 * p >= kScanMargin * std::min(std::abs(glo[k]), std::abs(ghi[k]))) continue;
          if (!g_at(te, scan.gx)) continue;
          if (sign_of(scan.gx[k]) == -s0) {
            bracket = te;
            continue;
          }
          // The cubic places the turn only roughly: the solution's own turn nearby, by
          // golden-section search (a peak 1e-9 above its threshold is true for 9e-5 s).
          double x0 = std::max(lo, te - 0.25 * w), x3 = std::min(hi, te + 0.25 * w);
          const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
          double x1 = x3 - phi * (x3 - x0), x2 = x0 + phi * (x3 - x0);
          auto toward = [&](double ts) {  // how near g comes to the other side
            const Values* gv = g_seen(ts);
            return gv != nullptr ? -s0 * (*gv)[k] : -std::numeric_limits<double>::max();
          };
          double f1 = toward(x1), f2 = toward(x2);
          for (int i = 0; i < kScanGolden && bracket == kNone; ++i) {
            if (f1 > 0.0) bracket = x1;
            if (f2 > 0.0 && x2 < bracket) bracket = x2;
            if (f1 >= f2) {
              x3 = x2;
              x2 = x1;
              f2 = f1;
              x1 = x3 - phi * (x3 - x0);
              f1 = toward(x1);
            } else {
              x0 = x1;
              x1 = x2;
              f1 = f2;
              x2 = x0 + phi * (x3 - x0);
              f2 = toward(x2);
            }
          }
        }
      }
      if (bracket < kNone) {
        found = std::min(found, first_crossing(k, lo, bracket));
        continue;
      }
      const double near = kScanMargin * std::min({std::abs(glo[k]), std::abs(g1[k]),
                                                  std::abs(g2[k]), std::abs(ghi[k])});
      unresolved = unresolved ||
                   std::abs(g1[k] - hermite(glo[k], d0, ghi[k], d1, 1.0 / 3.0)) > near ||
                   std::abs(g2[k] - hermite(glo[k], d0, ghi[k], d1, 2.0 / 3.0)) > near;
    }
    // A bracket may hold several crossings (down, up, down within a third): bisection finds
    // one of them. Its thirds, searched in turn, find the first.
    if (depth >= kScanDepth || (found == kNone && !unresolved)) return found;
    Values r1(R), r2(R);
    if (!g_at(t1, scan.gx)) return kNone;
    rate_at(t1, data(scan.y), data(scan.yp), g1.data(), r1);
    if (!g_at(t2, scan.gx)) return kNone;
    rate_at(t2, data(scan.y), data(scan.yp), g2.data(), r2);
    double c = search(lo, glo, rlo, t1, g1, r1, depth + 1);
    if (c < kNone) return c;
    c = search(t1, g1, r1, t2, g2, r2, depth + 1);
    if (c < kNone) return c;
    c = search(t2, g2, r2, hi, ghi, rhi, depth + 1);
    return c < kNone ? c : found;
  };
  double hidden = cand.empty() ? kNone : search(a, ga, ra, tt, gb, rb, 0);
  // A root whose signs at the ends differ is IDA's, whose search finds a crossing, not
  // always the first: one that crosses three times in the step (a guard true for a moment,
  // then false again, before it turns true) was found at its last crossing and the two
  // before it lost. Such a root is sampled across the step; when its sign alternates more
  // than once, its first crossing is this scan's.
  double single = kNone;  // the earliest crossing of a root seen to cross once (IDA's)
  std::vector<Values> across;
  for (std::size_t k = 0; k < R; ++k) {
    if (ga[k] == 0.0 || sign_of(ga[k]) == sign_of(gb[k])) continue;
    if (across.empty()) {
      across.assign(kScanSamples, Values(R));
      for (int i = 0; i < kScanSamples; ++i) {
        if (!g_at(a + h * (i + 1) / (kScanSamples + 1), across[static_cast<std::size_t>(i)]))
          return false;
      }
    }
    int now = sign_of(ga[k]), changes = 0;
    double lo = a, hi = tt;
    for (int i = 0; i <= kScanSamples; ++i) {
      const double ti = i < kScanSamples ? a + h * (i + 1) / (kScanSamples + 1) : tt;
      const int si = sign_of(i < kScanSamples ? across[static_cast<std::size_t>(i)][k] : gb[k]);
      if (si == -now) {  // a strict change of sign (zero is no side)
        if (changes++ == 0) hi = ti;
        now = si;
      }
      if (changes == 0 && si == now) lo = ti;
    }
    const double c = first_crossing(k, lo, hi);
    if (changes >= 2) {
      hidden = std::min(hidden, c);
    } else {
      single = std::min(single, c);
    }
  }
  if (std::isinf(hidden)) {
    bool changes = false;
    for (std::size_t k = 0; k < R; ++k) changes = changes || sign_of(ga[k]) != sign_of(gb[k]);
    if (!changes) {  // nothing in the step: scanned
      scan.t = tt;
      scan.g = gb;
      scan.rate = rb;
      scan.valid = true;
    }
    return false;
  }
  // IDA's own roots come first when they are not later.
  if (single <= hidden) return false;
  if (!g_at(hidden, scan.gx)) return false;
  scan.found = true;
  scan.at = hidden;
  scan.dirs.assign(R, 0);
  for (std::size_t k = 0; k < R; ++k) {
    if (ga[k] != 0.0 && sign_of(scan.gx[k]) != sign_of(ga[k])) scan.dirs[k] = ga[k] < 0.0 ? 1 : -1;
  }
  return true;
}

void IntervalSolver::Impl::setup(double t0) {
  mem = require(IDACreate(ctx), "IDACreate", t0);
  check(IDASetErrHandlerFn(mem, &Impl::error_handler, this), "IDASetErrHandlerFn");
  check(IDAInit(mem, &Impl::residual_fn, t0, yy, yp), "IDAInit");
  check(IDASetUserData(mem, this), "IDASetUserData");
  if (options.atol.size() == 1) {
    check(IDASStolerances(mem, options.rtol, options.atol[0]), "IDASStolerances");
  } else {
    std::copy(options.atol.begin(), options.atol.end(), data(work));
    check(IDASVtolerances(mem, options.rtol, work), "IDASVtolerances");
  }
  check_ida_ls(IDASetLinearSolver(mem, linsol, matrix), "IDASetLinearSolver", t0);
  check_ida_ls(IDASetJacFn(mem, &Impl::jacobian_fn), "IDASetJacFn", t0);
  check(IDASetMaxNumSteps(mem, options.max_steps), "IDASetMaxNumSteps");
  if (options.max_step > 0.0) check(IDASetMaxStep(mem, options.max_step), "IDASetMaxStep");
  if (options.initial_step > 0.0)
    check(IDASetInitStep(mem, options.initial_step), "IDASetInitStep");
  double* id = data(work);
  for (std::size_t i = 0; i < n; ++i) id[i] = differential[i] ? 1.0 : 0.0;
  check(IDASetId(mem, work), "IDASetId");
  if (options.suppress_algebraic) check(IDASetSuppressAlg(mem, SUNTRUE), "IDASetSuppressAlg");
  if (num_roots > 0) {
    check(IDARootInit(mem, static_cast<int>(num_roots), &Impl::root_fn), "IDARootInit");
    // A guard that is exactly zero at the start of an interval is normal after an event.
    check(IDASetNoInactiveRootWarn(mem), "IDASetNoInactiveRootWarn");
  }
}

std::size_t IntervalSolver::size() const { return impl_->n; }
bool IntervalSolver::is_sparse() const { return impl_->sparse; }
VectorKind IntervalSolver::vector_kind() const { return impl_->vector; }
std::size_t IntervalSolver::jacobian_nnz() const { return impl_->jacobian.nnz(); }
const std::vector<bool>& IntervalSolver::differential() const { return impl_->differential; }

void IntervalSolver::set_params(std::span<const double> params) {
  if (params.size() < impl_->params.size()) {
    throw std::invalid_argument(fmt::format("IntervalSolver: {} parameters given, {} read",
                                            params.size(), impl_->params.size()));
  }
  impl_->params.assign(params.begin(), params.end());
}

void IntervalSolver::init(double t0, std::span<const double> y0, std::span<const double> yp0) {
  Impl& m = *impl_;
  if (y0.size() != m.n || yp0.size() != m.n) {
    throw std::invalid_argument(
        fmt::format("IntervalSolver::init: {} unknowns, got {} values and {} derivatives", m.n,
                    y0.size(), yp0.size()));
  }
  std::copy(y0.begin(), y0.end(), data(m.yy));
  std::copy(yp0.begin(), yp0.end(), data(m.yp));
  m.t = t0;
  m.scan.t = t0;
  m.scan.valid = false;
  m.scan.found = false;
  if (m.mem == nullptr) {
    m.setup(t0);
  } else {
    m.check(IDAReInit(m.mem, t0, m.yy, m.yp), "IDAReInit");
  }
  // IDAReInit keeps a stop time set before (SUNDIALS 6.4 has no IDAClearStopTime); one far
  // beyond any horizon disables it. Integration is forward in time.
  if (m.stop_time_set) {
    m.check(IDASetStopTime(m.mem, t0 + 1e300), "IDASetStopTime");
    m.stop_time_set = false;
  }
}

void IntervalSolver::calc_ic(double tout1, CalcIcMode mode) {
  Impl& m = *impl_;
  if (m.mem == nullptr) throw std::logic_error("IntervalSolver::calc_ic before init");
  int icopt = mode == CalcIcMode::kStates ? IDA_Y_INIT : IDA_YA_YDP_INIT;
  m.check(IDACalcIC(m.mem, icopt, tout1), "IDACalcIC");
  m.check(IDAGetConsistentIC(m.mem, m.yy, m.yp), "IDAGetConsistentIC");
}

void IntervalSolver::set_stop_time(double tstop) {
  Impl& m = *impl_;
  if (m.mem == nullptr) throw std::logic_error("IntervalSolver::set_stop_time before init");
  m.check(IDASetStopTime(m.mem, tstop), "IDASetStopTime");
  m.stop_time_set = true;
}

StepResult IntervalSolver::advance(double tout) {
  Impl& m = *impl_;
  if (m.mem == nullptr) throw std::logic_error("IntervalSolver::advance before init");
  double tret = m.t;
  m.tout = tout;
  int flag = IDASolve(m.mem, tout, &tret, m.yy, m.yp, IDA_NORMAL);
  for (double hh = 0.0, tcur = 0.0; flag == IDA_TOO_MUCH_WORK && m.options.continue_steady_steps &&
                                    IDAGetLastStep(m.mem, &hh) == IDA_SUCCESS &&
                                    IDAGetCurrentTime(m.mem, &tcur) == IDA_SUCCESS &&
                                    std::abs(hh) >= kSteadyStepFraction * (1.0 + std::abs(tcur));) {
    flag = IDASolve(m.mem, tout, &tret, m.yy, m.yp, IDA_NORMAL);
  }
  if (flag == IDA_RTFUNC_FAIL && m.scan.found && !m.pending) {
    // A crossing inside the step just taken (scan_step): a root there, on IDA's
    // interpolating polynomial, as IDA gives its own.
    m.scan.found = false;
    m.last_message.clear();
    m.t = m.scan.at;
    m.check(IDAGetDky(m.mem, m.t, 0, m.yy), "IDAGetDky");
    m.check(IDAGetDky(m.mem, m.t, 1, m.yp), "IDAGetDky");
    m.scan.t = m.t;
    m.scan.valid = false;
    StepResult r;
    r.t = m.t;
    r.outcome = StepOutcome::kRoot;
    r.roots = m.scan.dirs;
    r.inside_step = true;
    return r;
  }
  if (flag < 0) {
    // Report the time IDA had reached, not the one it was asked for.
    double tcur = m.t;
    if (IDAGetCurrentTime(m.mem, &tcur) == IDA_SUCCESS) m.t = tcur;
  } else {
    m.t = tret;
  }
  m.check(flag, "IDASolve");
  StepResult r;
  r.t = tret;
  if (flag == IDA_ROOT_RETURN) {
    r.outcome = StepOutcome::kRoot;
    r.roots.assign(m.num_roots, 0);
    m.check(IDAGetRootInfo(m.mem, r.roots.data()), "IDAGetRootInfo");
    // IDA's own test when it goes on (IDARcheck2): zero at the root and at 100 units of
    // rounding of t and h past it.
    std::vector<double> g(m.num_roots);
    m.roots.evaluate(data(m.yy), data(m.yp), m.params.data(), tret, g.data());
    if (std::any_of(g.begin(), g.end(), [](double v) { return v == 0.0; })) {
      double tn = tret, hh = 0.0;
      if (IDAGetCurrentTime(m.mem, &tn) == IDA_SUCCESS &&
          IDAGetCurrentStep(m.mem, &hh) == IDA_SUCCESS) {
        const double tplus = std::min(tn, tret + kScanTimeRounding * (std::abs(tn) + std::abs(hh)));
        std::vector<double> g2(m.num_roots);
        if (m.roots_on_polynomial(tplus, g2.data())) {
          for (std::size_t k = 0; k < g.size(); ++k)
            r.on_zero = r.on_zero || (g[k] == 0.0 && g2[k] == 0.0);
        }
      }
    }
  } else if (flag == IDA_TSTOP_RETURN) {
    r.outcome = StepOutcome::kStopTime;
  }
  return r;
}

void IntervalSolver::dense_output(double t, int k, std::span<double> out) const {
  Impl& m = *impl_;
  if (m.mem == nullptr) throw std::logic_error("IntervalSolver::dense_output before init");
  if (out.size() != m.n) throw std::invalid_argument("dense_output: wrong output size");
  m.check(IDAGetDky(m.mem, t, k, m.work), "IDAGetDky");
  std::copy(data(m.work), data(m.work) + m.n, out.begin());
}

double IntervalSolver::t() const { return impl_->t; }
std::span<const double> IntervalSolver::y() const { return {data(impl_->yy), impl_->n}; }
std::span<const double> IntervalSolver::yp() const { return {data(impl_->yp), impl_->n}; }

double IntervalSolver::current_time() const {
  Impl& m = *impl_;
  if (m.mem == nullptr) return m.t;
  sunrealtype tn = m.t;
  m.check(IDAGetCurrentTime(m.mem, &tn), "IDAGetCurrentTime");
  return static_cast<double>(tn);
}

double IntervalSolver::current_step() const {
  Impl& m = *impl_;
  if (m.mem == nullptr) return 0.0;
  sunrealtype h = 0.0;
  m.check(IDAGetCurrentStep(m.mem, &h), "IDAGetCurrentStep");
  return static_cast<double>(h);
}

IdaStats IntervalSolver::stats() const {
  Impl& m = *impl_;
  IdaStats s;
  if (m.mem == nullptr) return s;
  m.check(IDAGetNumSteps(m.mem, &s.steps), "IDAGetNumSteps");
  m.check(IDAGetNumResEvals(m.mem, &s.residual_evals), "IDAGetNumResEvals");
  check_ida_ls(IDAGetNumJacEvals(m.mem, &s.jacobian_evals), "IDAGetNumJacEvals", m.t);
  m.check(IDAGetNumErrTestFails(m.mem, &s.error_test_failures), "IDAGetNumErrTestFails");
  m.check(IDAGetNumNonlinSolvConvFails(m.mem, &s.nonlinear_conv_failures),
          "IDAGetNumNonlinSolvConvFails");
  if (m.num_roots > 0) m.check(IDAGetNumGEvals(m.mem, &s.root_evals), "IDAGetNumGEvals");
  return s;
}

bool IntervalSolver::project() {
  Impl& m = *impl_;
  if (m.mem == nullptr || m.n == 0 || m.n > kMaxProjectionSize) return false;
  const auto n = static_cast<Eigen::Index>(m.n);
  double* y = data(m.yy);
  double* yp = data(m.yp);
  const std::vector<double> y0(y, y + m.n), yp0(yp, yp + m.n);
  std::vector<double> r(m.n), j0(m.jacobian.nnz()), j1(m.jacobian.nnz());
  auto rows = m.jacobian.entry_rows();
  auto cols = m.jacobian.entry_cols();
  auto residual_norm = [&] {
    m.residual.evaluate(y, yp, m.params.data(), m.t, r.data());
    double worst = 0.0;
    for (double v : r) worst = std::isfinite(v) ? std::max(worst, std::abs(v)) : INFINITY;
    return worst;
  };
  auto restore = [&] {
    std::copy(y0.begin(), y0.end(), y);
    std::copy(yp0.begin(), yp0.end(), yp);
  };
  try {
    const double start = residual_norm();
    double now = start;
    Eigen::MatrixXd a(n, n);
    Eigen::VectorXd rhs(n);
    for (int it = 0; it < kProjectionIterations && now > 0.0; ++it) {
      // Column j: dF/dy_j for an algebraic unknown, dF/dy'_j for a differential one (the
      // tape gives dF/dy + cj dF/dy': cj = 0 and cj = 1).
      m.jacobian.evaluate(y, yp, m.params.data(), m.t, 0.0, j0.data());
      m.jacobian.evaluate(y, yp, m.params.data(), m.t, 1.0, j1.data());
      a.setZero();
      for (std::size_t k = 0; k < j0.size(); ++k) {
        auto c = static_cast<std::size_t>(cols[k]);
        a(rows[k], cols[k]) = m.differential[c] ? j1[k] - j0[k] : j0[k];
      }
      for (Eigen::Index i = 0; i < n; ++i) rhs(i) = r[static_cast<std::size_t>(i)];
      Eigen::PartialPivLU<Eigen::MatrixXd> lu(a);
      Eigen::VectorXd delta = lu.solve(rhs);
      if (!delta.allFinite()) break;
      for (std::size_t i = 0; i < m.n; ++i) {
        (m.differential[i] ? yp[i] : y[i]) -= delta(static_cast<Eigen::Index>(i));
      }
      double next = residual_norm();
      if (!(next < now)) {
        // No progress (at the rounding level already, or a step too far): the previous values.
        for (std::size_t i = 0; i < m.n; ++i) {
          (m.differential[i] ? yp[i] : y[i]) += delta(static_cast<Eigen::Index>(i));
        }
        break;
      }
      now = next;
    }
    if (!(now < start)) {
      restore();
      return false;
    }
    return true;
  } catch (const DomainError&) {
    restore();  // a native off its domain near the point: keep IDA's values
    return false;
  }
}

std::vector<double> IntervalSolver::weighted_local_errors() const {
  Impl& m = *impl_;
  std::vector<double> out;
  if (m.mem == nullptr || m.n == 0) return out;
  N_Vector ele = N_VClone(m.yy), ewt = N_VClone(m.yy);
  if (IDAGetEstLocalErrors(m.mem, ele) == IDA_SUCCESS &&
      IDAGetErrWeights(m.mem, ewt) == IDA_SUCCESS) {
    const double* e = N_VGetArrayPointer(ele);
    const double* w = N_VGetArrayPointer(ewt);
    for (std::size_t i = 0; i < m.n; ++i) out.push_back(std::abs(e[i]) * w[i]);
  }
  N_VDestroy(ele);
  N_VDestroy(ewt);
  return out;
}

}  // namespace hcc::solver
