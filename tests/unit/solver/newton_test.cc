// Newton and the point solver on systems with known roots. Tolerances: roots to 1e-12
// relative (the step test uses rtol 1e-10, and the last step is quadratic).
#include "solver/newton.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "solver/point_solver.h"

namespace hcc::solver {
namespace {

TEST(NewtonTest, SquareRootOfTwo) {
  ExprPool p;
  std::vector<ExprId> eq{p.sub(p.powi(p.var(0), 2), p.constant(2.0))};
  std::vector<int> unknowns{0};
  NewtonBlock newton(p, eq, unknowns);
  double y[] = {1.0};
  NewtonResult r = newton.solve(y, nullptr, nullptr, 0.0);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_NEAR(y[0], std::sqrt(2.0), 1e-12 * std::sqrt(2.0));
  EXPECT_LE(r.iterations, 8);
}

TEST(NewtonTest, ThreeByThreeNonlinearSystem) {
  // x^2 + y^2 + z^2 = 14, x y z = 6, exp(x - 1) + y = z; root (1, 2, 3).
  ExprPool p;
  ExprId x = p.var(0), y = p.var(1), z = p.var(2);
  std::vector<ExprId> eqs{
      p.sub(p.add(p.add(p.powi(x, 2), p.powi(y, 2)), p.powi(z, 2)), p.constant(14.0)),
      p.sub(p.mul(p.mul(x, y), z), p.constant(6.0)),
      p.sub(p.add(p.unary(Op::kExp, p.sub(x, p.one())), y), z),
  };
  std::vector<int> unknowns{0, 1, 2};
  NewtonBlock newton(p, eqs, unknowns);
  double v[] = {1.3, 1.6, 2.6};
  NewtonResult r = newton.solve(v, nullptr, nullptr, 0.0);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_NEAR(v[0], 1.0, 1e-12);
  EXPECT_NEAR(v[1], 2.0, 2e-12);
  EXPECT_NEAR(v[2], 3.0, 3e-12);
}

TEST(NewtonTest, ReportsSingularJacobian) {
  ExprPool p;
  // Two equations that only see x0 + x1: rank one everywhere.
  ExprId s = p.add(p.var(0), p.var(1));
  std::vector<ExprId> eqs{p.sub(s, p.one()), p.sub(p.mul(p.constant(2.0), s), p.constant(3.0))};
  std::vector<int> unknowns{0, 1};
  NewtonBlock newton(p, eqs, unknowns);
  double y[] = {0.0, 0.0};
  NewtonResult r = newton.solve(y, nullptr, nullptr, 0.0);
  EXPECT_EQ(r.failure, NewtonFailure::kSingularJacobian);
  EXPECT_EQ(r.worst_residual, 1);  // |2*0 - 3| > |0 - 1|
  EXPECT_NE(r.message().find("singular Jacobian"), std::string::npos);
}

TEST(NewtonTest, ReportsNoRootAndNonFinite) {
  ExprPool p;
  std::vector<int> unknowns{0};
  {
    // x^2 + 1 = 0 has no real root: the iteration cannot reduce the residual below 1.
    std::vector<ExprId> eq{p.add(p.powi(p.var(0), 2), p.one())};
    NewtonBlock newton(p, eq, unknowns);
    double y[] = {0.7};
    NewtonResult r = newton.solve(y, nullptr, nullptr, 0.0);
    EXPECT_FALSE(r.ok());
    EXPECT_TRUE(r.failure == NewtonFailure::kLineSearch ||
                r.failure == NewtonFailure::kNoConvergence ||
                r.failure == NewtonFailure::kSingularJacobian)
        << r.message();
    EXPECT_EQ(r.worst_residual, 0);
  }
  {
    std::vector<ExprId> eq{p.unary(Op::kLog, p.var(0))};
    NewtonBlock newton(p, eq, unknowns);
    double y[] = {-1.0};
    NewtonResult r = newton.solve(y, nullptr, nullptr, 0.0);
    EXPECT_EQ(r.failure, NewtonFailure::kNonFinite);
    EXPECT_EQ(r.worst_residual, 0);
  }
}

TEST(PointSolverTest, ExplicitAssignmentsAndCoupledBlocks) {
  ExprPool p;
  auto y = [&](int i) { return p.var(i); };
  auto c = [&](double v) { return p.constant(v); };
  // Unknown slots 10..14 (non-contiguous on purpose); slot 0 is a known input, p[0] = 2.
  std::vector<ExprId> eqs{
      p.sub(p.add(y(13), y(14)), y(12)),                    // e0: x13 + x14 = x12
      p.sub(y(11), p.add(p.mul(p.param(0), y(10)), c(1))),  // e1: x11 = p0 x10 + 1
      p.sub(p.powi(y(12), 3), y(11)),                       // e2: x12^3 = x11
      p.sub(y(13), p.powi(y(14), 2)),                       // e3: x13 = x14^2
      p.sub(p.mul(c(2.0), y(10)), y(0)),                    // e4: 2 x10 = x0
  };
  std::vector<int> unknowns{10, 11, 12, 13, 14};
  PointSolver solver(p, eqs, unknowns);
  ASSERT_EQ(solver.num_blocks(), 4u);
  EXPECT_TRUE(solver.is_explicit(0));   // x10
  EXPECT_TRUE(solver.is_explicit(1));   // x11
  EXPECT_FALSE(solver.is_explicit(2));  // x12: cubic, 1-D Newton
  EXPECT_FALSE(solver.is_explicit(3));  // {x13, x14}
  std::vector<double> v(15, 0.5);
  v[0] = 6.0;
  v[10] = std::nan("");  // explicit assignments do not read their own initial value
  const double params[] = {2.0};
  PointSolveResult r = solver.solve(v.data(), nullptr, params, 0.0);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_DOUBLE_EQ(v[10], 3.0);
  EXPECT_DOUBLE_EQ(v[11], 7.0);
  EXPECT_NEAR(v[12], std::cbrt(7.0), 1e-12);
  // x14^2 + x14 = cbrt(7), positive root from the guess 0.5.
  double x14 = (-1.0 + std::sqrt(1.0 + 4.0 * std::cbrt(7.0))) / 2.0;
  EXPECT_NEAR(v[14], x14, 1e-12);
  EXPECT_NEAR(v[13], x14 * x14, 1e-12);
}

TEST(PointSolverTest, StructuralErrorsNameEquationsAndUnknowns) {
  ExprPool p;
  std::vector<ExprId> eqs{p.sub(p.var(3), p.one()), p.sub(p.var(3), p.constant(2.0))};
  std::vector<int> unknowns{3, 4};
  try {
    PointSolver solver(p, eqs, unknowns);
    FAIL() << "expected StructureError";
  } catch (const StructureError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("over-determined: equations 0, 1 for unknowns {y[3]}"), std::string::npos)
        << what;
    EXPECT_NE(what.find("under-determined: unknowns {y[4]}"), std::string::npos) << what;
    EXPECT_EQ(e.result().underdetermined_variables, std::vector<int>{1});
  }
}

TEST(PointSolverTest, FailureNamesTheBlock) {
  ExprPool p;
  // x0 = 1 (fine), then x1 * 0 + x0 = 5 is linear in x1 with zero coefficient... written so it
  // is not folded away: x1 * (x0 - 1) = 5.
  std::vector<ExprId> eqs{p.sub(p.var(0), p.one()),
                          p.sub(p.mul(p.var(1), p.sub(p.var(0), p.one())), p.constant(5.0))};
  std::vector<int> unknowns{0, 1};
  PointSolver solver(p, eqs, unknowns);
  double v[] = {0.0, 0.0};
  PointSolveResult r = solver.solve(v, nullptr, nullptr, 0.0);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.failed_block, 1);
  EXPECT_EQ(r.unknowns, std::vector<int>{1});
  EXPECT_EQ(r.equations, std::vector<int>{1});
  EXPECT_EQ(r.newton.failure, NewtonFailure::kSingularJacobian);
  EXPECT_NE(r.message().find("unknowns y[1]"), std::string::npos) << r.message();
}

}  // namespace
}  // namespace hcc::solver
