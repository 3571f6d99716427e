// Robertson's chemical kinetics DAE, hand-written against IDA exactly as SUNDIALS'
// examples/ida/serial/idaRoberts_dns.c (6.x):
//   y1' = -0.04 y1 + 1e4 y2 y3
//   y2' =  0.04 y1 - 1e4 y2 y3 - 3e7 y2^2
//   0   =  y1 + y2 + y3 - 1
// y(0) = (1, 0, 0), y'(0) = (-0.04, 0.04, 0); rtol 1e-4, atol (1e-8, 1e-6, 1e-6) (the
// tolerances of the 6.x example and of its published output idaRoberts_dns.out); dense LU
// with the analytic Jacobian; output at t = 0.4 * 10^k, k = 0..11 (to 4e10); root
// functions y1 - 1e-4 and y3 - 0.01. The final state is compared with the example's
// reference solution (computed with rtol 1e-8, atol 1e-14) in the same weighted RMS norm.
// With --scalar-atol every atol is 1e-8 (case robertson_atol1e-8), the variant a single
// `hcc run --atol` value can reproduce.
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>

#include "bench_common.h"

namespace {

constexpr sunindextype kNeq = 3;
constexpr int kNout = 12;

int resrob(double, N_Vector yy, N_Vector yp, N_Vector rr, void*) {
  const double* y = N_VGetArrayPointer(yy);
  const double* yd = N_VGetArrayPointer(yp);
  double* r = N_VGetArrayPointer(rr);
  r[0] = -0.04 * y[0] + 1.0e4 * y[1] * y[2];
  r[1] = -r[0] - 3.0e7 * y[1] * y[1] - yd[1];
  r[0] -= yd[0];
  r[2] = y[0] + y[1] + y[2] - 1.0;
  return 0;
}

int grob(double, N_Vector yy, N_Vector, double* gout, void*) {
  const double* y = N_VGetArrayPointer(yy);
  gout[0] = y[0] - 0.0001;
  gout[1] = y[2] - 0.01;
  return 0;
}

int jacrob(double, double cj, N_Vector yy, N_Vector, N_Vector, SUNMatrix J, void*, N_Vector,
           N_Vector, N_Vector) {
  const double* y = N_VGetArrayPointer(yy);
  double* c0 = SUNDenseMatrix_Column(J, 0);
  double* c1 = SUNDenseMatrix_Column(J, 1);
  double* c2 = SUNDenseMatrix_Column(J, 2);
  c0[0] = -0.04 - cj;
  c0[1] = 0.04;
  c0[2] = 1.0;
  c1[0] = 1.0e4 * y[2];
  c1[1] = -1.0e4 * y[2] - 6.0e7 * y[1] - cj;
  c1[2] = 1.0;
  c2[0] = 1.0e4 * y[1];
  c2[1] = -1.0e4 * y[1];
  c2[2] = 1.0;
  return 0;
}

struct Outcome {
  bench::Stats stats;
  double y[3] = {0, 0, 0};
  double t = 0;
};

Outcome solve(bool print, bool scalar_atol) {
  bench::IdaRun run(kNeq);
  double* y = run.yv();
  double* yp = run.ypv();
  y[0] = 1.0;
  y[1] = 0.0;
  y[2] = 0.0;
  yp[0] = -0.04;
  yp[1] = 0.04;
  yp[2] = 0.0;
  double* at = N_VGetArrayPointer(run.atol);
  at[0] = 1.0e-8;
  at[1] = scalar_atol ? 1.0e-8 : 1.0e-6;
  at[2] = scalar_atol ? 1.0e-8 : 1.0e-6;
  const double rtol = 1.0e-4;

  bench::check(IDAInit(run.mem, resrob, 0.0, run.y, run.yp), "IDAInit");
  bench::check(IDASVtolerances(run.mem, rtol, run.atol), "IDASVtolerances");
  bench::check(IDARootInit(run.mem, 2, grob), "IDARootInit");
  run.A = bench::check_ptr(SUNDenseMatrix(kNeq, kNeq, run.ctx), "SUNDenseMatrix");
  run.LS = bench::check_ptr(SUNLinSol_Dense(run.y, run.A, run.ctx), "SUNLinSol_Dense");
  bench::check(IDASetLinearSolver(run.mem, run.LS, run.A), "IDASetLinearSolver");
  bench::check(IDASetJacFn(run.mem, jacrob), "IDASetJacFn");

  if (print) std::printf("%-11s %12s %12s %12s | %4s\n", "t", "y1", "y2", "y3", "nst");
  Outcome out;
  double tout = 0.4, tret = 0.0;
  for (int iout = 0; iout < kNout;) {
    const int flag =
        bench::check(IDASolve(run.mem, tout, &tret, run.y, run.yp, IDA_NORMAL), "IDASolve");
    if (print) {
      long nst = 0;
      bench::check(IDAGetNumSteps(run.mem, &nst), "IDAGetNumSteps");
      std::printf("%-11.4e %12.4e %12.4e %12.4e | %4ld\n", tret, y[0], y[1], y[2], nst);
    }
    if (flag == IDA_ROOT_RETURN) {
      int roots[2] = {0, 0};
      bench::check(IDAGetRootInfo(run.mem, roots), "IDAGetRootInfo");
      if (print) std::printf("    rootsfound[] = %3d %3d\n", roots[0], roots[1]);
    } else if (flag == IDA_SUCCESS) {
      ++iout;
      tout *= 10.0;
    }
  }
  out.stats.add_from(run.mem);
  out.t = tret;
  for (int i = 0; i < 3; ++i) out.y[i] = y[i];
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  // --scalar-atol: atol 1e-8 for every unknown (what a single `hcc run --atol 1e-8` gives).
  bool scalar_atol = false;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--scalar-atol") == 0) {
      scalar_atol = true;
    } else {
      rest.push_back(argv[i]);
    }
  }
  return bench::guarded_main([&] {
    const bench::Options opt =
        bench::parse_options(static_cast<int>(rest.size()), rest.data(), "[--scalar-atol]");
    Outcome last;
    const auto times = bench::time_runs(
        opt.repeat, [&](bool first) { last = solve(first && !opt.quiet, scalar_atol); });
    // The example's reference solution at 4e10 and its acceptance test (WRMS error < 1 with
    // weights rtol |ref| + 10 atol).
    const double ref[3] = {5.2083474251394888e-08, 2.0833390772616859e-13, 9.9999994791631752e-01};
    const double atol[3] = {1e-8, scalar_atol ? 1e-8 : 1e-6, scalar_atol ? 1e-8 : 1e-6};
    double sum = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double w = 1e-4 * std::fabs(ref[i]) + 10.0 * atol[i];
      sum += std::pow((last.y[i] - ref[i]) / w, 2);
    }
    const double err = std::sqrt(sum / 3.0);
    if (!opt.quiet) {
      std::printf("final t = %.4e  y = (%.10e, %.10e, %.10e)\n", last.t, last.y[0], last.y[1],
                  last.y[2]);
      std::printf("reference  y = (%.10e, %.10e, %.10e)  wrms error = %.3g (%s)\n", ref[0], ref[1],
                  ref[2], err, err < 1.0 ? "pass" : "FAIL");
    }
    char extra[64];
    std::snprintf(extra, sizeof extra, "wrms_err=%.3g", err);
    bench::print_result(scalar_atol ? "robertson_atol1e-8" : "robertson", times, last.stats, extra);
    return err < 1.0 ? 0 : 1;
  });
}
