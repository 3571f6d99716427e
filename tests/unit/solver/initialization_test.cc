// The initial point from fixed values and guesses (solver/initialization.h), on systems
// whose consistent points are known in closed form: a circle x^2 + y^2 = 1 with its
// derivative x x' + y y' = 0 (working variables x, y, x', y'; 2 degrees of freedom).
#include "solver/initialization.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace hcc::solver {
namespace {

// Working variables: 0 = x, 1 = y, 2 = x', 3 = y'.
struct Circle {
  ExprPool p;
  std::vector<ExprId> eqs;
  Circle() {
    ExprId x = p.var(0), y = p.var(1), xd = p.var(2), yd = p.var(3);
    eqs.push_back(p.sub(p.add(p.powi(x, 2), p.powi(y, 2)), p.one()));
    eqs.push_back(p.add(p.mul(x, xd), p.mul(y, yd)));
  }
  InitialPoint solve(const std::vector<StartValue>& starts) {
    std::vector<double> w(4, 0.0);
    return solve_initial_point(p, eqs, 4, starts, w, {}, 0.0);
  }
};

TEST(InitialPointTest, ConsistentOverSpecificationIsAcceptedAndReported) {
  Circle c;
  const double x = 0.6, y = -0.8, xd = 0.4, yd = 0.3;  // on the circle, tangent
  InitialPoint r = c.solve({{0, x, true}, {1, y, true}, {2, xd, true}, {3, yd, true}});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.degrees_of_freedom, 2);
  EXPECT_EQ(r.redundant, (std::vector<int>{1, 3}));
  EXPECT_TRUE(r.guesses_used.empty());
  EXPECT_NEAR(r.values[1], y, 1e-14);
  EXPECT_NEAR(r.values[3], yd, 1e-14);
}

TEST(InitialPointTest, InconsistentFixedValueNamesWhatItConflictsWith) {
  Circle c;
  // y' = 1 with x = 0.6, y = -0.8, x' = 0.4: the derivative gives y' = 0.6 * 0.4 / 0.8.
  InitialPoint r = c.solve({{0, 0.6, true}, {1, -0.8, true}, {2, 0.4, true}, {3, 1.0, true}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.conflict, 3);
  EXPECT_NEAR(r.implied, 0.3, 1e-12);
  EXPECT_EQ(r.conflict_starts, (std::vector<int>{0, 2}));  // x and x' (y follows from x)
  EXPECT_EQ(r.conflict_equations, (std::vector<int>{0, 1}));
}

TEST(InitialPointTest, GuessesFillTheDegreesOfFreedomAndPickTheRoot) {
  Circle c;
  // x fixed; y only a guess (solved on its side of the circle); x' a guess used as a value
  // (nothing fixes the velocity); y' a guess solved from the derivative.
  InitialPoint r = c.solve({{0, 0.6, true}, {1, 1.0, false}, {2, 0.4, false}, {3, 0.0, false}});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.guesses_used, (std::vector<int>{2}));
  EXPECT_NEAR(r.values[1], 0.8, 1e-12);
  EXPECT_NEAR(r.values[2], 0.4, 1e-15);
  EXPECT_NEAR(r.values[3], -0.6 * 0.4 / 0.8, 1e-12);
  InitialPoint lower =
      c.solve({{0, 0.6, true}, {1, -1.0, false}, {2, 0.4, false}, {3, 0.0, false}});
  ASSERT_TRUE(lower.ok());
  EXPECT_NEAR(lower.values[1], -0.8, 1e-12);
}

TEST(InitialPointTest, AFixedValueWhereTheConstraintIsFlatIsTheRedundantOne) {
  Circle c;
  // At y = 0 the circle fixes x (= +-1), so x is redundant and y is imposed.
  InitialPoint r = c.solve({{1, 0.0, true}, {0, 1.0, true}, {3, 0.5, true}});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.redundant, (std::vector<int>{1}));
  EXPECT_NEAR(r.values[2], 0.0, 1e-14);  // x x' = 0 at x = 1
}

}  // namespace
}  // namespace hcc::solver
