// IntervalSolver against analytic solutions and the published SUNDIALS idaRoberts_dns output.
#include "solver/ida_solver.h"

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace hcc::solver {
namespace {

// Robertson's kinetics as a DAE (SUNDIALS examples/ida/serial/idaRoberts_dns.c):
//   y1' = -0.04 y1 + 1e4 y2 y3, y2' = 0.04 y1 - 1e4 y2 y3 - 3e7 y2^2, 0 = y1 + y2 + y3 - 1,
// roots g0 = y1 - 1e-4, g1 = y3 - 0.01.
DaeSystem robertson(ExprPool& p) {
  ExprId y1 = p.var(0), y2 = p.var(1), y3 = p.var(2);
  ExprId r1 = p.add(p.mul(p.constant(-0.04), y1), p.mul(p.constant(1e4), p.mul(y2, y3)));
  DaeSystem s;
  s.residuals = {
      p.sub(p.der(0), r1),
      p.sub(p.der(1), p.sub(p.neg(r1), p.mul(p.constant(3e7), p.powi(y2, 2)))),
      p.sub(p.add(p.add(y1, y2), y3), p.one()),
  };
  s.roots = {p.sub(y1, p.constant(1e-4)), p.sub(y3, p.constant(0.01))};
  return s;
}

IdaOptions robertson_options(LinearSolverKind kind) {
  IdaOptions o;
  o.rtol = 1e-4;
  o.atol = {1e-8, 1e-14, 1e-6};  // as in the original idaRoberts_dns example
  o.linear_solver = kind;
  return o;
}

void expect_rel(double value, double ref, double rel, const char* what) {
  EXPECT_NEAR(value, ref, rel * std::fabs(ref)) << what;
}

TEST(IdaSolverTest, ExponentialDecay) {
  // y' = -y, y(0) = 1: y = exp(-t). rtol 1e-8, atol 1e-12; global error checked to 1e-6
  // relative (IDA's local control typically gives a global error of order 10 rtol).
  ExprPool p;
  DaeSystem s;
  s.residuals = {p.add(p.der(0), p.var(0))};
  IdaOptions o;
  o.rtol = 1e-8;
  o.atol = {1e-12};
  IntervalSolver ida(p, s, o);
  EXPECT_FALSE(ida.is_sparse());
  std::vector<double> y0{1.0}, yp0{-1.0};
  ida.init(0.0, y0, yp0);
  for (double t : {0.1, 0.5, 1.0, 2.0, 5.0}) {
    StepResult r = ida.advance(t);
    ASSERT_EQ(r.outcome, StepOutcome::kReachedTout);
    EXPECT_DOUBLE_EQ(r.t, t);
    expect_rel(ida.y()[0], std::exp(-t), 1e-6, "y");
    expect_rel(ida.yp()[0], -std::exp(-t), 1e-5, "y'");
  }
  // Dense output inside the last step.
  IdaStats st = ida.stats();
  EXPECT_GT(st.steps, 10);
  EXPECT_GT(st.residual_evals, st.steps);
  EXPECT_GT(st.jacobian_evals, 0);
  std::vector<double> mid(1);
  ida.dense_output(4.99, 0, mid);
  expect_rel(mid[0], std::exp(-4.99), 1e-6, "dense output");
  ida.dense_output(5.0, 1, mid);
  expect_rel(mid[0], -std::exp(-5.0), 1e-5, "dense output derivative");
}

TEST(IdaSolverTest, ProjectRestoresTheAlgebraicEquationsKeepingTheStates) {
  // x' = -x, z = x^3 (algebraic), with z out of the error test (suppress_algebraic): after
  // each advance `project` makes (y, y') satisfy both equations again, changing z and x'
  // only. Checked against x = exp(-t), z = exp(-3t).
  ExprPool p;
  DaeSystem s;
  s.residuals = {p.add(p.der(0), p.var(0)), p.sub(p.var(1), p.powi(p.var(0), 3))};
  IdaOptions o;
  o.rtol = 1e-6;
  o.atol = {1e-10};
  o.suppress_algebraic = true;
  IntervalSolver ida(p, s, o);
  std::vector<double> y0{1.0, 1.0}, yp0{-1.0, 0.0};
  ida.init(0.0, y0, yp0);
  for (double t : {0.3, 1.1, 2.7}) {
    ASSERT_EQ(ida.advance(t).outcome, StepOutcome::kReachedTout);
    const double x = ida.y()[0];
    const double before = ida.y()[1] - x * x * x;
    const bool changed = ida.project();
    EXPECT_TRUE(changed || std::abs(before) <= 1e-15);
    EXPECT_EQ(ida.y()[0], x) << "the state is IDA's";
    EXPECT_NEAR(ida.y()[1], x * x * x, 1e-15 * (1 + x * x * x)) << "z = x^3 again";
    EXPECT_NEAR(ida.yp()[0], -x, 1e-15) << "x' = -x again";
    expect_rel(ida.y()[0], std::exp(-t), 1e-4, "x");
    expect_rel(ida.y()[1], std::exp(-3 * t), 1e-4, "z");
  }
}

// Published values (idaRoberts_dns.out, atol 1e-8 1e-14 1e-6): y(0.4) = (9.8517e-01,
// 3.3864e-05, 1.4796e-02), first root y3 = 0.01 at t = 2.6403e-01, y1 = 1e-4 at 2.0793e+07,
// y(4e10) = (5.1091e-08, 2.0437e-13, 1). The newer example (atol 1e-8 1e-6 1e-6) prints
// 1.4794e-02, 2.6402e-01, 2.0788e+07 and y1(4e10) = 4.8641e-08: at t = 4e10, y1 and y2 are
// below their absolute tolerances, so only ~10% agreement is meaningful there.
void run_robertson(LinearSolverKind kind) {
  ExprPool p;
  IntervalSolver ida(p, robertson(p), robertson_options(kind));
  EXPECT_EQ(ida.is_sparse(), kind == LinearSolverKind::kSparse);
  EXPECT_EQ(ida.differential(), (std::vector<bool>{true, true, false}));
  std::vector<double> y0{1.0, 0.0, 0.0}, yp0{-0.04, 0.04, 0.0};
  ida.init(0.0, y0, yp0);
  std::vector<std::pair<int, double>> roots;  // (which, t)
  double tout = 0.4;
  bool checked_04 = false;
  while (tout <= 4.1e10) {
    StepResult r = ida.advance(tout);
    if (r.outcome == StepOutcome::kRoot) {
      for (std::size_t k = 0; k < r.roots.size(); ++k) {
        if (r.roots[k] != 0) roots.emplace_back(static_cast<int>(k), r.t);
      }
      continue;
    }
    if (tout == 0.4) {
      expect_rel(ida.y()[0], 9.8517e-01, 1e-3, "y1(0.4)");
      expect_rel(ida.y()[1], 3.3864e-05, 1e-3, "y2(0.4)");
      expect_rel(ida.y()[2], 1.4794e-02, 1e-3, "y3(0.4)");
      checked_04 = true;
    }
    tout *= 10.0;
  }
  EXPECT_TRUE(checked_04);
  EXPECT_DOUBLE_EQ(ida.t(), 4e10);
  expect_rel(ida.y()[0], 5.1091e-08, 0.1, "y1(4e10)");
  expect_rel(ida.y()[1], 2.0437e-13, 0.1, "y2(4e10)");
  EXPECT_NEAR(ida.y()[2], 1.0, 1e-6) << "y3(4e10)";
  EXPECT_NEAR(ida.y()[0] + ida.y()[1] + ida.y()[2], 1.0, 1e-12) << "conservation";
  ASSERT_EQ(roots.size(), 2u);
  EXPECT_EQ(roots[0].first, 1);  // y3 = 0.01 first, rising
  expect_rel(roots[0].second, 2.6403e-01, 1e-3, "root y3 = 0.01");
  EXPECT_EQ(roots[1].first, 0);  // then y1 = 1e-4, falling
  expect_rel(roots[1].second, 2.0793e+07, 1e-3, "root y1 = 1e-4");
  IdaStats st = ida.stats();
  EXPECT_GT(st.steps, 100);
  EXPECT_GT(st.jacobian_evals, 10);
  EXPECT_GT(st.root_evals, st.steps);
}

TEST(IdaSolverTest, RobertsonDense) { run_robertson(LinearSolverKind::kDense); }
TEST(IdaSolverTest, RobertsonSparseKlu) { run_robertson(LinearSolverKind::kSparse); }

TEST(IdaSolverTest, ConsistentInitialConditions) {
  // Robertson with a wrong algebraic value and zero derivatives: IDACalcIC (YA_YDP_INIT)
  // restores y3 = 1 - y1 - y2 = 0 and y' = (-0.04, 0.04, 0).
  ExprPool p;
  IntervalSolver ida(p, robertson(p), robertson_options(LinearSolverKind::kDense));
  std::vector<double> y0{1.0, 0.0, 0.3}, yp0{0.0, 0.0, 0.0};
  ida.init(0.0, y0, yp0);
  ida.calc_ic(0.4);
  EXPECT_NEAR(ida.y()[0], 1.0, 1e-12);
  EXPECT_NEAR(ida.y()[1], 0.0, 1e-12);
  EXPECT_NEAR(ida.y()[2], 0.0, 1e-10);
  EXPECT_NEAR(ida.yp()[0], -0.04, 1e-10);
  EXPECT_NEAR(ida.yp()[1], 0.04, 1e-10);
  StepResult r = ida.advance(0.4);
  EXPECT_EQ(r.outcome, StepOutcome::kRoot);  // y3 reaches 0.01 first
  expect_rel(r.t, 2.6403e-01, 1e-3, "root after calc_ic");
}

// n masses in a row between two walls, springs k, dampers c, unit masses:
//   x_i' = v_i, v_i' = k (x_{i-1} - 2 x_i + x_{i+1}) - c v_i (x_0 = x_{n+1} = 0).
DaeSystem spring_chain(ExprPool& p, int n) {
  DaeSystem s;
  ExprId k = p.param(0), c = p.param(1);
  auto x = [&](int i) { return i < 0 || i >= n ? p.zero() : p.var(i); };
  auto v = [&](int i) { return p.var(n + i); };
  for (int i = 0; i < n; ++i) s.residuals.push_back(p.sub(p.der(i), v(i)));
  for (int i = 0; i < n; ++i) {
    ExprId lap = p.sub(p.add(x(i - 1), x(i + 1)), p.mul(p.constant(2.0), x(i)));
    s.residuals.push_back(p.sub(p.der(n + i), p.sub(p.mul(k, lap), p.mul(c, v(i)))));
  }
  return s;
}

TEST(IdaSolverTest, DenseAndKluAgreeOnSpringChain) {
  const int n = 40;
  ExprPool p;
  DaeSystem s = spring_chain(p, n);
  std::vector<double> y0(2 * n, 0.0), yp0(2 * n, 0.0);
  for (int i = 0; i < n; ++i) y0[static_cast<std::size_t>(i)] = std::sin(0.3 * (i + 1));
  const std::vector<double> params{4.0, 0.1};
  auto run = [&](LinearSolverKind kind) {
    IdaOptions o;
    o.rtol = 1e-9;
    o.atol = {1e-11};
    o.linear_solver = kind;
    IntervalSolver ida(p, s, o, params.size());
    ida.set_params(params);
    ida.init(0.0, y0, yp0);
    ida.calc_ic(0.01);  // derivatives from the states
    ida.advance(3.0);
    EXPECT_EQ(ida.is_sparse(), kind != LinearSolverKind::kDense);
    // Tridiagonal-in-blocks pattern: 2n identity-ish + n velocity + 3n-2 Laplacian entries.
    EXPECT_EQ(ida.jacobian_nnz(), static_cast<std::size_t>(2 * n + n + (3 * n - 2)));
    return std::vector<double>(ida.y().begin(), ida.y().end());
  };
  std::vector<double> dense = run(LinearSolverKind::kDense);
  std::vector<double> klu = run(LinearSolverKind::kAuto);  // 80 unknowns >= threshold 64
  double max_diff = 0.0;
  for (std::size_t i = 0; i < dense.size(); ++i) {
    max_diff = std::max(max_diff, std::fabs(dense[i] - klu[i]));
  }
  EXPECT_LT(max_diff, 1e-7) << "dense and KLU runs differ";
  double amplitude = 0.0;
  for (double d : dense) amplitude = std::max(amplitude, std::fabs(d));
  EXPECT_GT(amplitude, 0.1);  // something actually moved
}

// The project's vector (solver/fast_vector.h) against SUNDIALS' packaged serial vector on
// the spring chain with KLU: the same steps, the same states within rounding (IDA's fused
// vector operations are on only for the project's vector, so sums may be grouped apart).
TEST(IdaSolverTest, ProjectAndPackagedVectorsAgreeOnSpringChain) {
  const int n = 200;
  ExprPool p;
  DaeSystem s = spring_chain(p, n);
  std::vector<double> y0(2 * n, 0.0), yp0(2 * n, 0.0);
  for (int i = 0; i < n; ++i) y0[static_cast<std::size_t>(i)] = std::sin(0.05 * (i + 1));
  const std::vector<double> params{100.0, 0.2};
  auto run = [&](VectorKind kind, IdaStats& stats) {
    IdaOptions o;
    o.vector = kind;
    IntervalSolver ida(p, s, o, params.size());
    EXPECT_EQ(ida.vector_kind(), kind);
    EXPECT_TRUE(ida.is_sparse());
    ida.set_params(params);
    ida.init(0.0, y0, yp0);
    ida.calc_ic(0.01);
    ida.advance(2.0);
    stats = ida.stats();
    return std::vector<double>(ida.y().begin(), ida.y().end());
  };
  IdaStats own_stats, pkg_stats;
  std::vector<double> own = run(VectorKind::kProject, own_stats);
  std::vector<double> pkg = run(VectorKind::kSundialsSerial, pkg_stats);
  EXPECT_GT(own_stats.steps, 50);
  EXPECT_EQ(own_stats.steps, pkg_stats.steps);
  EXPECT_EQ(own_stats.residual_evals, pkg_stats.residual_evals);
  double max_diff = 0.0, amplitude = 0.0;
  for (std::size_t i = 0; i < own.size(); ++i) {
    max_diff = std::max(max_diff, std::fabs(own[i] - pkg[i]));
    amplitude = std::max(amplitude, std::fabs(pkg[i]));
  }
  EXPECT_GT(amplitude, 0.1);
  EXPECT_LT(max_diff, 1e-12) << "the two vectors' runs differ beyond rounding";
}

TEST(IdaSolverTest, VectorChosenByEnvironment) {
  const char* saved = std::getenv(kVectorEnvVar);
  const std::string saved_value = saved != nullptr ? saved : "";
  ::unsetenv(kVectorEnvVar);
  EXPECT_EQ(resolve_vector_kind(VectorKind::kDefault), VectorKind::kProject);
  ::setenv(kVectorEnvVar, "hcc", 1);
  EXPECT_EQ(resolve_vector_kind(VectorKind::kDefault), VectorKind::kProject);
  ::setenv(kVectorEnvVar, "sundials", 1);
  EXPECT_EQ(resolve_vector_kind(VectorKind::kDefault), VectorKind::kSundialsSerial);
  EXPECT_EQ(resolve_vector_kind(VectorKind::kProject), VectorKind::kProject);  // explicit wins
  ExprPool p;
  IntervalSolver ida(p, robertson(p), robertson_options(LinearSolverKind::kDense));
  EXPECT_EQ(ida.vector_kind(), VectorKind::kSundialsSerial);
  ::setenv(kVectorEnvVar, "fast", 1);
  EXPECT_THROW(resolve_vector_kind(VectorKind::kDefault), std::invalid_argument);
  EXPECT_EQ(resolve_vector_kind(VectorKind::kSundialsSerial), VectorKind::kSundialsSerial);
  if (saved != nullptr) {
    ::setenv(kVectorEnvVar, saved_value.c_str(), 1);
  } else {
    ::unsetenv(kVectorEnvVar);
  }
}

TEST(IdaSolverTest, FallingBallRootAndReinit) {
  // y' = v, v' = -g from y = h, v = 0: impact at sqrt(2 h / g) with v = -sqrt(2 g h). After a
  // bounce v+ = -e v-, the next impact is 2 e sqrt(2 h / g) later.
  const double h = 10.0, g = 9.81, e = 0.7;
  ExprPool p;
  DaeSystem s;
  s.residuals = {p.sub(p.der(0), p.var(1)), p.add(p.der(1), p.param(0))};
  s.roots = {p.var(0)};
  IdaOptions o;
  o.rtol = 1e-10;
  o.atol = {1e-12};
  IntervalSolver ida(p, s, o, 1);
  ida.set_params(std::vector<double>{g});
  ida.init(0.0, std::vector<double>{h, 0.0}, std::vector<double>{0.0, -g});
  StepResult r = ida.advance(10.0);
  ASSERT_EQ(r.outcome, StepOutcome::kRoot);
  ASSERT_EQ(r.roots, std::vector<int>{-1});
  const double t1 = std::sqrt(2.0 * h / g);
  EXPECT_NEAR(r.t, t1, 1e-9 * t1);
  EXPECT_NEAR(ida.y()[1], -std::sqrt(2.0 * g * h), 1e-7);
  double v1 = ida.y()[1];
  ida.reinit(r.t, std::vector<double>{0.0, -e * v1}, std::vector<double>{-e * v1, -g});
  r = ida.advance(10.0);
  ASSERT_EQ(r.outcome, StepOutcome::kRoot);
  EXPECT_EQ(r.roots, std::vector<int>{-1});
  EXPECT_NEAR(r.t, t1 + 2.0 * e * std::sqrt(2.0 * h / g), 1e-8);
}

TEST(IdaSolverTest, RootInsideOneStepIsFound) {
  // y' = 1 from 0 and the root function (y - 5)^2 - 0.01: negative only for 4.9 < t < 5.1.
  // Nothing limits IDA's steps (y is exact at any step), so they span the window, whose ends
  // are both positive; the step's scan finds the first crossing, at 4.9, decreasing, and
  // says that IDA stands past it. Beside it y - 50 crosses once, at 50: IDA's own root.
  ExprPool p;
  DaeSystem s;
  s.residuals = {p.sub(p.der(0), p.one())};
  ExprId d = p.sub(p.var(0), p.constant(5.0));
  s.roots = {p.sub(p.mul(d, d), p.constant(0.01)), p.sub(p.var(0), p.constant(50.0))};
  IntervalSolver ida(p, s, IdaOptions{});
  ida.init(0.0, std::vector<double>{0.0}, std::vector<double>{1.0});
  StepResult r = ida.advance(100.0);
  ASSERT_EQ(r.outcome, StepOutcome::kRoot);
  EXPECT_TRUE(r.inside_step);
  EXPECT_EQ(r.roots, (std::vector<int>{-1, 0}));
  EXPECT_NEAR(r.t, 4.9, 1e-10);
  EXPECT_NEAR(ida.y()[0], 4.9, 1e-10);
  EXPECT_GT(ida.current_time(), r.t);
  // Restarted past the window: the next root is IDA's own, y = 50.
  ida.reinit(5.2, std::vector<double>{5.2}, std::vector<double>{1.0});
  r = ida.advance(100.0);
  ASSERT_EQ(r.outcome, StepOutcome::kRoot);
  EXPECT_FALSE(r.inside_step);
  EXPECT_EQ(r.roots, (std::vector<int>{0, 1}));
  EXPECT_NEAR(r.t, 50.0, 1e-8);
}

TEST(IdaSolverTest, RootTouchingZeroWithoutCrossingIsNoRoot) {
  // (y - 5)^2 touches zero at t = 5 and stays >= 0: no sign change, no root.
  ExprPool p;
  DaeSystem s;
  s.residuals = {p.sub(p.der(0), p.one())};
  ExprId d = p.sub(p.var(0), p.constant(5.0));
  s.roots = {p.mul(d, d)};
  IntervalSolver ida(p, s, IdaOptions{});
  ida.init(0.0, std::vector<double>{0.0}, std::vector<double>{1.0});
  StepResult r = ida.advance(100.0);
  EXPECT_EQ(r.outcome, StepOutcome::kReachedTout);
  EXPECT_NEAR(ida.y()[0], 100.0, 1e-9);
}

TEST(IdaSolverTest, StopTimeForKnownEvents) {
  ExprPool p;
  DaeSystem s;
  s.residuals = {p.sub(p.der(0), p.one())};  // y' = 1
  IntervalSolver ida(p, s, IdaOptions{});
  ida.init(0.0, std::vector<double>{0.0}, std::vector<double>{1.0});
  ida.set_stop_time(0.75);
  StepResult r = ida.advance(2.0);
  EXPECT_EQ(r.outcome, StepOutcome::kStopTime);
  EXPECT_DOUBLE_EQ(r.t, 0.75);
  EXPECT_NEAR(ida.y()[0], 0.75, 1e-12);
  // After the event the runtime reinitialises; the old stop time no longer applies.
  ida.reinit(0.75, std::vector<double>{10.0}, std::vector<double>{1.0});
  r = ida.advance(2.0);
  EXPECT_EQ(r.outcome, StepOutcome::kReachedTout);
  EXPECT_NEAR(ida.y()[0], 11.25, 1e-9);
}

// IDA's limit of steps per call is no limit on an output step while its steps are steady:
// Robertson to 4e10 with 20 steps per call reaches it (conservation y1 + y2 + y3 = 1), and
// with the continuation off stops early (below).
TEST(IdaSolverTest, SteadyStepsGoOnPastTheStepLimit) {
  ExprPool p;
  IdaOptions o = robertson_options(LinearSolverKind::kDense);
  o.max_steps = 20;
  IntervalSolver ida(p, robertson(p), o);
  ida.init(0.0, std::vector<double>{1.0, 0.0, 0.0}, std::vector<double>{-0.04, 0.04, 0.0});
  // (The system's root functions stop it on the way.)
  for (int k = 0; k < 10 && ida.t() < 4e10; ++k) ida.advance(4e10);
  EXPECT_DOUBLE_EQ(ida.t(), 4e10);
  auto y = ida.y();
  EXPECT_NEAR(y[0] + y[1] + y[2], 1.0, 1e-6);
  EXPECT_GT(ida.stats().steps, 20);
}

TEST(IdaSolverTest, ErrorsNameFunctionFlagAndTime) {
  ExprPool p;
  IdaOptions o = robertson_options(LinearSolverKind::kDense);
  o.max_steps = 20;
  o.continue_steady_steps = false;
  IntervalSolver ida(p, robertson(p), o);
  ida.init(0.0, std::vector<double>{1.0, 0.0, 0.0}, std::vector<double>{-0.04, 0.04, 0.0});
  try {
    ida.advance(4e10);
    FAIL() << "expected IdaError";
  } catch (const IdaError& err) {
    EXPECT_EQ(err.function(), "IDASolve");
    EXPECT_EQ(err.flag_name(), "IDA_TOO_MUCH_WORK");
    EXPECT_GT(err.time(), 0.0);
    std::string what = err.what();
    EXPECT_NE(what.find("IDASolve failed at t = "), std::string::npos) << what;
    EXPECT_NE(what.find("IDA_TOO_MUCH_WORK"), std::string::npos) << what;
  }
  // An invalid tolerance is caught at the first IDA call that sees it.
  IdaOptions bad;
  bad.rtol = -1.0;
  IntervalSolver ida2(p, robertson(p), bad);
  try {
    ida2.init(0.0, std::vector<double>{1.0, 0.0, 0.0}, std::vector<double>{-0.04, 0.04, 0.0});
    FAIL() << "expected IdaError";
  } catch (const IdaError& err) {
    EXPECT_EQ(err.function(), "IDASStolerances");
    EXPECT_EQ(err.flag_name(), "IDA_ILL_INPUT");
  }
  EXPECT_NE(std::string(IdaError("IDASolve", -4, "IDA_CONV_FAIL", 1.5).what())
                .find("IDASolve failed at t = 1.5 with IDA_CONV_FAIL"),
            std::string::npos);
}

TEST(IdaSolverTest, CallbackExceptionsPropagate) {
  ExprPool p;
  int boom =
      p.register_function(NativeFunction{"boom", 1,
                                         [](const double* a) -> double {
                                           if (a[0] > 0.5)
                                             throw std::runtime_error("terrain lookup out of map");
                                           return 0.0;
                                         },
                                         [](const double*, double* g) { g[0] = 0.0; }});
  DaeSystem s;
  s.residuals = {p.sub(p.der(0), p.add(p.one(), p.call(boom, std::vector<ExprId>{p.var(0)})))};
  IntervalSolver ida(p, s, IdaOptions{});
  ida.init(0.0, std::vector<double>{0.0}, std::vector<double>{1.0});
  EXPECT_THROW(
      {
        try {
          ida.advance(1.0);
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "terrain lookup out of map");
          throw;
        }
      },
      std::runtime_error);
}

}  // namespace
}  // namespace hcc::solver
