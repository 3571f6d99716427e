// An N-mass spring chain between two fixed walls, hand-written against IDA.
//   x_i' = v_i
//   m v_i' = k (x_{i-1} - 2 x_i + x_{i+1}) - c v_i,   x_{-1} = x_N = 0 (the walls)
// m = 1 kg, k = 100 N/m, c = 0.2 N s/m. Initial state: a pluck, v = 0 and the triangle
// x_i = A min(s / a, (N + 1 - s) / (N + 1 - a)) with s = i + 1, a = (N + 1) / 3, A = 0.1 m.
// Unknowns are ordered x_0..x_{N-1}, v_0..v_{N-1} (the order of `var x[N], v[N]`). The
// residual is F_i = x_i' - v_i, F_{N+i} = m v_i' - k (...) + c v_i; the analytic Jacobian
// dF/dy + cj dF/dy' has 6N - 2 entries. Dense LU by default for N < 1000 and KLU at
// N = 1000 (override with --dense / --sparse). rtol 1e-6, atol 1e-8, to t = 10 s with
// output at t = 1, 2, ..., 10.
//
// Check: the energy E = m/2 sum v_i^2 + k/2 sum (x_i - x_{i-1})^2 obeys dE/dt = -c sum v_i^2,
// so it must not increase between outputs; with this uniform damping every mode's energy
// decays about like exp(-c t / m) (exactly so on average for the underdamped modes).
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <cmath>

#include "bench_common.h"

namespace {

constexpr double kM = 1.0, kK = 100.0, kC = 0.2, kAmp = 0.1;
constexpr double kTEnd = 10.0;

struct Chain {
  sunindextype n;  // masses
};

int res(double, N_Vector yy, N_Vector yp, N_Vector rr, void* data) {
  const sunindextype n = static_cast<Chain*>(data)->n;
  const double* x = N_VGetArrayPointer(yy);
  const double* v = x + n;
  const double* xd = N_VGetArrayPointer(yp);
  const double* vd = xd + n;
  double* r = N_VGetArrayPointer(rr);
  for (sunindextype i = 0; i < n; ++i) {
    const double left = i > 0 ? x[i - 1] : 0.0;
    const double right = i + 1 < n ? x[i + 1] : 0.0;
    r[i] = xd[i] - v[i];
    r[n + i] = kM * vd[i] - kK * (left - 2.0 * x[i] + right) + kC * v[i];
  }
  return 0;
}

int jac_dense(double, double cj, N_Vector, N_Vector, N_Vector, SUNMatrix J, void* data, N_Vector,
              N_Vector, N_Vector) {
  const sunindextype n = static_cast<Chain*>(data)->n;
  // IDA zeroes the matrix before calling the Jacobian function; set the nonzeros.
  for (sunindextype j = 0; j < n; ++j) {
    double* cx = SUNDenseMatrix_Column(J, j);
    cx[j] = cj;
    if (j > 0) cx[n + j - 1] = -kK;
    cx[n + j] = 2.0 * kK;
    if (j + 1 < n) cx[n + j + 1] = -kK;
    double* cv = SUNDenseMatrix_Column(J, n + j);
    cv[j] = -1.0;
    cv[n + j] = kC + cj * kM;
  }
  return 0;
}

int jac_sparse(double, double cj, N_Vector, N_Vector, N_Vector, SUNMatrix J, void* data, N_Vector,
               N_Vector, N_Vector) {
  const sunindextype n = static_cast<Chain*>(data)->n;
  sunindextype* colptr = SUNSparseMatrix_IndexPointers(J);
  sunindextype* rowval = SUNSparseMatrix_IndexValues(J);
  double* val = SUNSparseMatrix_Data(J);
  sunindextype k = 0;
  auto put = [&](sunindextype row, double value) {
    rowval[k] = row;
    val[k] = value;
    ++k;
  };
  for (sunindextype j = 0; j < n; ++j) {  // column x_j
    colptr[j] = k;
    put(j, cj);
    if (j > 0) put(n + j - 1, -kK);
    put(n + j, 2.0 * kK);
    if (j + 1 < n) put(n + j + 1, -kK);
  }
  for (sunindextype j = 0; j < n; ++j) {  // column v_j
    colptr[n + j] = k;
    put(j, -1.0);
    put(n + j, kC + cj * kM);
  }
  colptr[2 * n] = k;
  return 0;
}

double energy(const double* y, sunindextype n) {
  double e = 0.0, prev = 0.0;
  for (sunindextype i = 0; i < n; ++i) {
    e += 0.5 * kM * y[n + i] * y[n + i] + 0.5 * kK * (y[i] - prev) * (y[i] - prev);
    prev = y[i];
  }
  return e + 0.5 * kK * prev * prev;  // the spring to the right wall
}

struct Outcome {
  bench::Stats stats;
  std::vector<double> energy;  // at t = 0, 1, ..., 10
  double x_first = 0, x_mid = 0, x_last = 0;
};

Outcome solve(sunindextype n, bool sparse) {
  Chain chain{n};
  bench::IdaRun run(2 * n);
  double* y = run.yv();
  double* yp = run.ypv();
  const double a = static_cast<double>(n + 1) / 3.0;
  for (sunindextype i = 0; i < n; ++i) {
    const double s = static_cast<double>(i + 1);
    y[i] =
        kAmp * std::min(s / a, (static_cast<double>(n + 1) - s) / (static_cast<double>(n + 1) - a));
    y[n + i] = 0.0;
  }
  for (sunindextype i = 0; i < n; ++i) {  // consistent y': x' = v, v' = force / m
    const double left = i > 0 ? y[i - 1] : 0.0;
    const double right = i + 1 < n ? y[i + 1] : 0.0;
    yp[i] = y[n + i];
    yp[n + i] = (kK * (left - 2.0 * y[i] + right) - kC * y[n + i]) / kM;
  }
  bench::check(IDAInit(run.mem, res, 0.0, run.y, run.yp), "IDAInit");
  bench::check(IDASetUserData(run.mem, &chain), "IDASetUserData");
  bench::check(IDASStolerances(run.mem, 1e-6, 1e-8), "IDASStolerances");
  if (sparse) {
    run.A = bench::check_ptr(SUNSparseMatrix(2 * n, 2 * n, 6 * n - 2, CSC_MAT, run.ctx),
                             "SUNSparseMatrix");
    run.LS = bench::check_ptr(SUNLinSol_KLU(run.y, run.A, run.ctx), "SUNLinSol_KLU");
    bench::check(IDASetLinearSolver(run.mem, run.LS, run.A), "IDASetLinearSolver");
    bench::check(IDASetJacFn(run.mem, jac_sparse), "IDASetJacFn");
  } else {
    run.A = bench::check_ptr(SUNDenseMatrix(2 * n, 2 * n, run.ctx), "SUNDenseMatrix");
    run.LS = bench::check_ptr(SUNLinSol_Dense(run.y, run.A, run.ctx), "SUNLinSol_Dense");
    bench::check(IDASetLinearSolver(run.mem, run.LS, run.A), "IDASetLinearSolver");
    bench::check(IDASetJacFn(run.mem, jac_dense), "IDASetJacFn");
  }

  Outcome out;
  out.energy.push_back(energy(y, n));
  double t = 0.0;
  for (int k = 1; k <= static_cast<int>(kTEnd); ++k) {
    bench::check(IDASolve(run.mem, static_cast<double>(k), &t, run.y, run.yp, IDA_NORMAL),
                 "IDASolve");
    out.energy.push_back(energy(y, n));
  }
  out.stats.add_from(run.mem);
  out.x_first = y[0];
  out.x_mid = y[n / 2];
  out.x_last = y[n - 1];
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  // --dense / --sparse are taken out before the shared parser sees the rest.
  int mode = 0;  // 0 auto, 1 dense, 2 sparse
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--dense") {
      mode = 1;
    } else if (a == "--sparse") {
      mode = 2;
    } else {
      rest.push_back(argv[i]);
    }
  }
  return bench::guarded_main([&] {
    const bench::Options opt =
        bench::parse_options(static_cast<int>(rest.size()), rest.data(), "N [--dense|--sparse]");
    const sunindextype n = opt.positional.empty() ? 10 : opt.positional.front();
    if (n < 2) throw std::invalid_argument("N must be at least 2");
    const bool sparse = mode == 2 || (mode == 0 && n >= 1000);
    Outcome last;
    const auto times = bench::time_runs(opt.repeat, [&](bool) { last = solve(n, sparse); });
    bool monotone = true;
    for (std::size_t k = 1; k < last.energy.size(); ++k) {
      if (last.energy[k] > last.energy[k - 1] * (1.0 + 1e-9)) monotone = false;
    }
    const double ratio = last.energy.back() / last.energy.front();
    if (!opt.quiet) {
      std::printf("N = %ld masses (%ld unknowns), %s; m = %g, k = %g, c = %g\n",
                  static_cast<long>(n), static_cast<long>(2 * n),
                  sparse ? "sparse KLU" : "dense LU", kM, kK, kC);
      std::printf("%4s %16s %12s %12s\n", "t", "E", "E/E0", "exp(-ct/m)");
      for (std::size_t k = 0; k < last.energy.size(); ++k) {
        std::printf("%4zu %16.10e %12.6f %12.6f\n", k, last.energy[k],
                    last.energy[k] / last.energy.front(),
                    std::exp(-kC * static_cast<double>(k) / kM));
      }
      std::printf("x[0](10) = %.10e  x[N/2](10) = %.10e  x[N-1](10) = %.10e\n", last.x_first,
                  last.x_mid, last.x_last);
      std::printf("energy non-increasing: %s\n", monotone ? "pass" : "FAIL");
    }
    char name[48], extra[96];
    std::snprintf(name, sizeof name, "spring_chain_%ld_%s", static_cast<long>(n),
                  sparse ? "sparse" : "dense");
    std::snprintf(extra, sizeof extra, "energy_ratio=%.6f", ratio);
    bench::print_result(name, times, last.stats, extra);
    return monotone ? 0 : 1;
  });
}
