// The bouncing ball over many bounces, hand-written against IDA.
//   F0 = y' - v = 0,  F1 = v' + g = 0;  root y = 0 (falling only);  reset v := -e v
// h0 = 10 m, e = 0.9, g = 9.81 m/s^2; rtol 1e-6, atol 1e-8 (the engine's defaults); dense
// LU with the analytic Jacobian [[cj, -1], [0, cj]]. At each impact IDA stops at the root,
// the velocity is reset and IDA is restarted with IDAReInit (y keeps its left limit, as the
// engine's continuous variables do).
//
// Stopping rule (fixed, so the HybridCC run can use the same --until): the bounces continue
// until the first rebound speed below 1e-3 m/s (at most 200 bounces); with e = 0.9 that is
// bounce 91. The run ends at the apex after that bounce, T_end = t_91 + v_91 / g, computed
// analytically (27.1271594 s). IDA counters are reset by IDAReInit, so the reported steps and
// evaluations are sums over the 92 segments.
//
// Check: impact k happens at t_k = T (1 + 2e + 2e^2 + ... + 2e^(k-1)), T = sqrt(2 h0 / g).
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>

#include "bench_common.h"

namespace {

constexpr double kH0 = 10.0, kE = 0.9, kG = 9.81;
constexpr double kMinRebound = 1e-3;
constexpr int kMaxBounces = 200;

int res(double, N_Vector yy, N_Vector yp, N_Vector rr, void*) {
  const double* y = N_VGetArrayPointer(yy);
  const double* yd = N_VGetArrayPointer(yp);
  double* r = N_VGetArrayPointer(rr);
  r[0] = yd[0] - y[1];
  r[1] = yd[1] + kG;
  return 0;
}

int root(double, N_Vector yy, N_Vector, double* g, void*) {
  g[0] = N_VGetArrayPointer(yy)[0];
  return 0;
}

int jac(double, double cj, N_Vector, N_Vector, N_Vector, SUNMatrix J, void*, N_Vector, N_Vector,
        N_Vector) {
  double* c0 = SUNDenseMatrix_Column(J, 0);
  double* c1 = SUNDenseMatrix_Column(J, 1);
  c0[0] = cj;
  c0[1] = 0.0;
  c1[0] = -1.0;
  c1[1] = cj;
  return 0;
}

/// The analytic impact times and the end time, from the stopping rule.
struct Plan {
  std::vector<double> impacts;
  double t_end = 0;
};

Plan plan() {
  Plan p;
  const double T = std::sqrt(2.0 * kH0 / kG);
  double v = std::sqrt(2.0 * kG * kH0), t = T;
  for (int k = 1;; ++k) {
    p.impacts.push_back(t);
    v *= kE;
    if (v < kMinRebound || k == kMaxBounces) break;
    t += 2.0 * v / kG;
  }
  p.t_end = t + v / kG;
  return p;
}

struct Outcome {
  bench::Stats stats;
  std::vector<double> impacts;
  double t = 0, y = 0, v = 0;
};

Outcome solve(double t_end) {
  bench::IdaRun run(2);
  double* y = run.yv();
  double* yp = run.ypv();
  y[0] = kH0;
  y[1] = 0.0;
  yp[0] = 0.0;
  yp[1] = -kG;
  bench::check(IDAInit(run.mem, res, 0.0, run.y, run.yp), "IDAInit");
  bench::check(IDASStolerances(run.mem, 1e-6, 1e-8), "IDASStolerances");
  bench::check(IDARootInit(run.mem, 1, root), "IDARootInit");
  int direction = -1;
  bench::check(IDASetRootDirection(run.mem, &direction), "IDASetRootDirection");
  run.A = bench::check_ptr(SUNDenseMatrix(2, 2, run.ctx), "SUNDenseMatrix");
  run.LS = bench::check_ptr(SUNLinSol_Dense(run.y, run.A, run.ctx), "SUNLinSol_Dense");
  bench::check(IDASetLinearSolver(run.mem, run.LS, run.A), "IDASetLinearSolver");
  bench::check(IDASetJacFn(run.mem, jac), "IDASetJacFn");
  bench::check(IDASetStopTime(run.mem, t_end), "IDASetStopTime");

  Outcome out;
  double t = 0.0;
  for (;;) {
    const int flag =
        bench::check(IDASolve(run.mem, t_end, &t, run.y, run.yp, IDA_NORMAL), "IDASolve");
    if (flag != IDA_ROOT_RETURN) break;  // IDA_TSTOP_RETURN or IDA_SUCCESS at t_end
    out.impacts.push_back(t);
    out.stats.add_from(run.mem);  // IDAReInit resets the counters
    y[1] = -kE * y[1];
    yp[0] = y[1];
    yp[1] = -kG;
    bench::check(IDAReInit(run.mem, t, run.y, run.yp), "IDAReInit");
    bench::check(IDASetStopTime(run.mem, t_end), "IDASetStopTime");
    if (static_cast<int>(out.impacts.size()) > kMaxBounces) break;
  }
  out.stats.add_from(run.mem);
  out.t = t;
  out.y = y[0];
  out.v = y[1];
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  return bench::guarded_main([&] {
    const bench::Options opt = bench::parse_options(argc, argv, "");
    const Plan p = plan();
    Outcome last;
    const auto times = bench::time_runs(opt.repeat, [&](bool) { last = solve(p.t_end); });
    double max_err = 0.0;
    const bool same_count = last.impacts.size() == p.impacts.size();
    for (std::size_t k = 0; k < std::min(last.impacts.size(), p.impacts.size()); ++k) {
      max_err = std::max(max_err, std::fabs(last.impacts[k] - p.impacts[k]));
    }
    const bool ok = same_count && max_err < 1e-6;
    if (!opt.quiet) {
      std::printf("h0 = %g, e = %g, g = %g; end time %.10f (apex after bounce %zu)\n", kH0, kE, kG,
                  p.t_end, p.impacts.size());
      std::printf("%6s %18s %18s %10s\n", "bounce", "t (IDA)", "t (analytic)", "error");
      for (std::size_t k = 0; k < last.impacts.size(); ++k) {
        if (k < 5 || k + 3 > last.impacts.size() || (k + 1) % 20 == 0) {
          const double a = k < p.impacts.size() ? p.impacts[k] : NAN;
          std::printf("%6zu %18.12f %18.12f %10.2e\n", k + 1, last.impacts[k], a,
                      last.impacts[k] - a);
        }
      }
      std::printf("bounces %zu (analytic %zu), max |t_k - t_k,analytic| = %.3e (%s)\n",
                  last.impacts.size(), p.impacts.size(), max_err, ok ? "pass" : "FAIL");
      std::printf("final t = %.10f  y = %.6e  v = %.6e\n", last.t, last.y, last.v);
    }
    char extra[96];
    std::snprintf(extra, sizeof extra, "bounces=%zu max_impact_err=%.3g", last.impacts.size(),
                  max_err);
    bench::print_result("bouncing_ball", times, last.stats, extra);
    return ok ? 0 : 1;
  });
}
