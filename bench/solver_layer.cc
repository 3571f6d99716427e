// The solver layer alone on the benchmark problems: each problem is built as expressions in
// an ExprPool and integrated by hcc::solver::IntervalSolver (compiled residual, root and
// Jacobian tapes + IDA), with the tolerances and the linear solver kind of the hand-written
// baselines in bench/baseline. This is the floor of what `hcc run` can reach (the engine adds
// parsing, instantiation, point phases and output), so it separates "tapes vs hand-written
// C" from "engine overhead". Prints the same RESULT lines as the baselines, plus the time to
// build and compile the system (compile_s, once, outside the timed runs).
//
// usage: solver_layer [--repeat R] [--quiet] CASE...   CASE: robertson, robertson_atol1e-8,
//        bouncing_ball, spring_chain_N_dense, spring_chain_N_sparse (e.g. spring_chain_1000_sparse)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "solver/expr.h"
#include "solver/ida_solver.h"

namespace {

using hcc::solver::DaeSystem;
using hcc::solver::ExprId;
using hcc::solver::ExprPool;
using hcc::solver::IdaOptions;
using hcc::solver::IdaStats;
using hcc::solver::IntervalSolver;
using hcc::solver::LinearSolverKind;
using hcc::solver::StepOutcome;
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

struct Totals {
  long steps = 0, res_evals = 0, jac_evals = 0, root_evals = 0, err_test_fails = 0,
       nonlin_conv_fails = 0;
  void add(const IdaStats& s) {
    steps += s.steps;
    res_evals += s.residual_evals;
    jac_evals += s.jacobian_evals;
    root_evals += s.root_evals;
    err_test_fails += s.error_test_failures;
    nonlin_conv_fails += s.nonlinear_conv_failures;
  }
};

void print_result(const std::string& name, std::vector<double> times, const Totals& s,
                  double compile_s, const std::string& extra) {
  std::sort(times.begin(), times.end());
  std::printf(
      "RESULT case=%s layer=solver reps=%zu best_s=%.6e median_s=%.6e steps=%ld res_evals=%ld "
      "jac_evals=%ld root_evals=%ld err_test_fails=%ld nonlin_conv_fails=%ld compile_s=%.6e "
      "%s\n",
      name.c_str(), times.size(), times.front(), times[times.size() / 2], s.steps, s.res_evals,
      s.jac_evals, s.root_evals, s.err_test_fails, s.nonlin_conv_fails, compile_s, extra.c_str());
}

// ---- Robertson (as bench/baseline/robertson.cc) ----
void robertson(int repeat, bool quiet, bool scalar_atol) {
  const auto c0 = Clock::now();
  ExprPool p;
  auto k = [&](double v) { return p.constant(v); };
  ExprId y0 = p.var(0), y1 = p.var(1), y2 = p.var(2);
  ExprId rate = p.add(p.mul(k(-0.04), y0), p.mul(k(1.0e4), p.mul(y1, y2)));
  DaeSystem sys;
  sys.residuals = {p.sub(rate, p.der(0)),
                   p.sub(p.sub(p.neg(rate), p.mul(k(3.0e7), p.mul(y1, y1))), p.der(1)),
                   p.sub(p.add(p.add(y0, y1), y2), k(1.0))};
  sys.roots = {p.sub(y0, k(0.0001)), p.sub(y2, k(0.01))};
  IdaOptions opt;
  opt.rtol = 1e-4;
  opt.atol = scalar_atol ? std::vector<double>{1e-8} : std::vector<double>{1e-8, 1e-6, 1e-6};
  opt.linear_solver = LinearSolverKind::kDense;
  IntervalSolver probe(p, sys, opt);
  const double compile_s = seconds(c0, Clock::now());

  std::vector<double> times;
  Totals tot;
  std::vector<double> yend(3);
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    IntervalSolver s(p, sys, opt);  // a fresh solver per run, like the baseline's IDACreate
    const double yi[3] = {1.0, 0.0, 0.0}, ypi[3] = {-0.04, 0.04, 0.0};
    s.init(0.0, yi, ypi);
    double tout = 0.4;
    for (int iout = 0; iout < 12;) {
      auto res = s.advance(tout);
      if (res.outcome == StepOutcome::kReachedTout) {
        ++iout;
        tout *= 10.0;
      }
    }
    times.push_back(seconds(t0, Clock::now()));
    tot = Totals{};
    tot.add(s.stats());
    std::copy(s.y().begin(), s.y().end(), yend.begin());
  }
  const char* name = scalar_atol ? "robertson_atol1e-8" : "robertson";
  if (!quiet) {
    std::printf("%s: y(4e10) = (%.10e, %.10e, %.10e)\n", name, yend[0], yend[1], yend[2]);
  }
  print_result(name, times, tot, compile_s, "");
}

// ---- bouncing ball (as bench/baseline/bouncing_ball.cc) ----
void bouncing_ball(int repeat, bool quiet) {
  const double h0 = 10.0, e = 0.9, g = 9.81, t_end = 27.127159380540988;
  const auto c0 = Clock::now();
  ExprPool p;
  DaeSystem sys;
  sys.residuals = {p.sub(p.der(0), p.var(1)), p.add(p.der(1), p.constant(g))};
  sys.roots = {p.var(0)};
  IdaOptions opt;  // rtol 1e-6, atol 1e-8
  opt.linear_solver = LinearSolverKind::kDense;
  IntervalSolver probe(p, sys, opt);
  const double compile_s = seconds(c0, Clock::now());

  std::vector<double> times;
  Totals tot;
  int bounces = 0;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    IntervalSolver s(p, sys, opt);
    tot = Totals{};
    bounces = 0;
    const double yi[2] = {h0, 0.0}, ypi[2] = {0.0, -g};
    s.init(0.0, yi, ypi);
    s.set_stop_time(t_end);
    for (;;) {
      auto res = s.advance(t_end);
      if (res.outcome != StepOutcome::kRoot) break;
      if (res.roots[0] > 0) continue;  // rising through y = 0: no reset (IDA has no direction here)
      ++bounces;
      tot.add(s.stats());
      const double v = -e * s.y()[1];
      const double yn[2] = {s.y()[0], v}, ypn[2] = {v, -g};
      s.reinit(res.t, yn, ypn);
      s.set_stop_time(t_end);
    }
    tot.add(s.stats());
    times.push_back(seconds(t0, Clock::now()));
  }
  if (!quiet) std::printf("bouncing_ball: %d bounces\n", bounces);
  print_result("bouncing_ball", times, tot, compile_s, "bounces=" + std::to_string(bounces));
}

// ---- spring chain (as bench/baseline/spring_chain.cc) ----
void spring_chain(int n, bool sparse, int repeat, bool quiet) {
  const double m = 1.0, k = 100.0, c = 0.2, amp = 0.1;
  const auto c0 = Clock::now();
  ExprPool p;
  DaeSystem sys;
  sys.residuals.resize(static_cast<std::size_t>(2 * n));
  for (int i = 0; i < n; ++i) {
    ExprId x = p.var(i), v = p.var(n + i);
    ExprId left = i > 0 ? p.var(i - 1) : p.zero();
    ExprId right = i + 1 < n ? p.var(i + 1) : p.zero();
    ExprId lap = p.add(p.sub(left, p.mul(p.constant(2.0), x)), right);
    sys.residuals[static_cast<std::size_t>(i)] = p.sub(p.der(i), v);
    sys.residuals[static_cast<std::size_t>(n + i)] =
        p.add(p.sub(p.mul(p.constant(m), p.der(n + i)), p.mul(p.constant(k), lap)),
              p.mul(p.constant(c), v));
  }
  IdaOptions opt;  // rtol 1e-6, atol 1e-8
  opt.linear_solver = sparse ? LinearSolverKind::kSparse : LinearSolverKind::kDense;
  IntervalSolver probe(p, sys, opt);
  const double compile_s = seconds(c0, Clock::now());

  const auto un = static_cast<std::size_t>(n);
  std::vector<double> y0(2 * un, 0.0), yp0(2 * un, 0.0);
  const double a = (n + 1) / 3.0;
  for (std::size_t i = 0; i < un; ++i) {
    const double s = static_cast<double>(i + 1);
    y0[i] = amp * std::min(s / a, (n + 1 - s) / (n + 1 - a));
  }
  for (std::size_t i = 0; i < un; ++i) {
    const double left = i > 0 ? y0[i - 1] : 0.0, right = i + 1 < un ? y0[i + 1] : 0.0;
    yp0[un + i] = k * (left - 2.0 * y0[i] + right) / m;
  }
  std::vector<double> times;
  Totals tot;
  double xmid = 0.0;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    IntervalSolver s(p, sys, opt);
    s.init(0.0, y0, yp0);
    for (int t = 1; t <= 10; ++t) s.advance(static_cast<double>(t));
    times.push_back(seconds(t0, Clock::now()));
    tot = Totals{};
    tot.add(s.stats());
    xmid = s.y()[un / 2];
  }
  const std::string name = "spring_chain_" + std::to_string(n) + (sparse ? "_sparse" : "_dense");
  if (!quiet) std::printf("%s: x[N/2](10) = %.10e\n", name.c_str(), xmid);
  print_result(name, times, tot, compile_s, "");
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 5;
  bool quiet = false;
  std::vector<std::string> cases;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--repeat" || a == "-r") && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--quiet" || a == "-q") {
      quiet = true;
    } else {
      cases.push_back(a);
    }
  }
  if (cases.empty()) {
    cases = {"robertson",
             "robertson_atol1e-8",
             "bouncing_ball",
             "spring_chain_10_dense",
             "spring_chain_100_dense",
             "spring_chain_100_sparse",
             "spring_chain_1000_sparse"};
  }
  try {
    for (const std::string& c : cases) {
      if (c == "robertson" || c == "robertson_atol1e-8") {
        robertson(repeat, quiet, c != "robertson");
      } else if (c == "bouncing_ball") {
        bouncing_ball(repeat, quiet);
      } else if (c.rfind("spring_chain_", 0) == 0) {
        const std::string rest = c.substr(13);
        const std::size_t us = rest.find('_');
        const int n = std::atoi(rest.substr(0, us).c_str());
        const bool sparse = us != std::string::npos && rest.substr(us + 1) == "sparse";
        if (n < 2) throw std::invalid_argument("bad case " + c);
        spring_chain(n, sparse, repeat, quiet);
      } else {
        std::fprintf(stderr, "unknown case %s\n", c.c_str());
        return 64;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 70;
  }
  return 0;
}
