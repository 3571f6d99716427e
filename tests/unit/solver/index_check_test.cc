// Structural index: index-1 systems pass, the Cartesian pendulum (index 3) is reported with
// its constraint equation and its multiplier.
#include "solver/index_check.h"

#include <vector>

#include <gtest/gtest.h>

namespace hcc::solver {
namespace {

TEST(IndexCheckTest, RobertsonIsIndexOne) {
  // y1' = f1(y), y2' = f2(y), 0 = y1 + y2 + y3 - 1.
  std::vector<std::vector<int>> vars{{0, 1, 2}, {0, 1, 2}, {0, 1, 2}};
  std::vector<std::vector<int>> ders{{0}, {1}, {}};
  IndexReport r = check_structural_index(3, vars, ders);
  EXPECT_TRUE(r.index_at_most_one) << r.message;
  EXPECT_TRUE(r.message.empty());
}

TEST(IndexCheckTest, CartesianPendulumIsReported) {
  // Unknowns x, y, u, v, lambda (0..4):
  //   e0: x' = u, e1: y' = v, e2: u' = -lambda x, e3: v' = -lambda y - g, e4: x^2 + y^2 = L^2.
  ExprPool p;
  ExprId x = p.var(0), y = p.var(1), u = p.var(2), v = p.var(3), lam = p.var(4);
  std::vector<ExprId> f{
      p.sub(p.der(0), u),
      p.sub(p.der(1), v),
      p.add(p.der(2), p.mul(lam, x)),
      p.add(p.add(p.der(3), p.mul(lam, y)), p.constant(9.81)),
      p.sub(p.add(p.powi(x, 2), p.powi(y, 2)), p.one()),
  };
  IndexReport r = check_structural_index(p, f);
  EXPECT_FALSE(r.index_at_most_one);
  // The position constraint determines nothing at index 1; the multiplier is left over, and
  // with it (by alternating paths) the velocities whose equations it shares.
  EXPECT_EQ(r.equations, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(r.variables, (std::vector<int>{2, 3, 4}));
  EXPECT_NE(r.message.find("index reduction is not supported yet"), std::string::npos);
  EXPECT_NE(r.message.find("equations 4"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("unknowns 2, 3, 4"), std::string::npos) << r.message;

  // Stated at velocity level (x u + y v = 0) it is index 2: still reported.
  f[4] = p.add(p.mul(x, u), p.mul(y, v));
  EXPECT_FALSE(check_structural_index(p, f).index_at_most_one);
  // At acceleration level (u^2 + v^2 + x u' + y v' = 0) it is index 1.
  f[4] = p.add(p.add(p.powi(u, 2), p.powi(v, 2)), p.add(p.mul(x, p.der(2)), p.mul(y, p.der(3))));
  EXPECT_TRUE(check_structural_index(p, f).index_at_most_one);
}

TEST(IndexCheckTest, ExplicitFlagsOverrideInference) {
  // 0 = y0 - t with y0 declared differential: nothing determines y0'.
  std::vector<std::vector<int>> vars{{0}};
  std::vector<std::vector<int>> ders{{}};
  EXPECT_TRUE(check_structural_index(1, vars, ders).index_at_most_one);
  IndexReport r = check_structural_index(1, vars, ders, {true});
  EXPECT_FALSE(r.index_at_most_one);
  EXPECT_EQ(r.equations, std::vector<int>{0});
  EXPECT_EQ(r.variables, std::vector<int>{0});
}

}  // namespace
}  // namespace hcc::solver
