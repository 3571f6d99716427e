#include "solver/expr.h"

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace hcc::solver {
namespace {

TEST(ExprPoolTest, HashConsingSharesEqualNodes) {
  ExprPool p;
  ExprId a = p.add(p.var(0), p.unary(Op::kSin, p.var(1)));
  ExprId b = p.add(p.unary(Op::kSin, p.var(1)), p.var(0));  // commutative order
  EXPECT_EQ(a, b);
  std::size_t before = p.size();
  EXPECT_EQ(p.mul(p.var(0), p.time()), p.mul(p.time(), p.var(0)));
  p.mul(p.var(0), p.time());
  EXPECT_EQ(p.size(), before + 2);  // the time leaf and one product
  EXPECT_NE(p.sub(p.var(0), p.var(1)), p.sub(p.var(1), p.var(0)));
}

TEST(ExprPoolTest, FoldsConstantsAndIdentities) {
  ExprPool p;
  ExprId x = p.var(3);
  EXPECT_EQ(p.add(x, p.zero()), x);
  EXPECT_EQ(p.add(p.zero(), x), x);
  EXPECT_EQ(p.mul(x, p.one()), x);
  EXPECT_EQ(p.mul(p.zero(), x), p.zero());
  EXPECT_EQ(p.sub(x, x), p.zero());
  EXPECT_EQ(p.div(x, x), p.one());
  EXPECT_EQ(p.neg(p.neg(x)), x);
  EXPECT_EQ(p.powi(x, 1), x);
  EXPECT_EQ(p.powi(x, 0), p.one());
  EXPECT_EQ(*p.constant_value(p.mul(p.constant(3.0), p.constant(4.0))), 12.0);
  EXPECT_EQ(*p.constant_value(p.unary(Op::kSqrt, p.constant(16.0))), 4.0);
  EXPECT_EQ(*p.constant_value(p.binary(Op::kLt, p.constant(1.0), p.constant(2.0))), 1.0);
  EXPECT_EQ(p.select(p.one(), x, p.time()), x);
  EXPECT_EQ(p.select(p.zero(), x, p.time()), p.time());
  EXPECT_EQ(p.select(p.var(0), x, x), x);
  // pow with a constant integer exponent takes the integer fast path.
  EXPECT_EQ(p.node(p.pow(x, p.constant(3.0))).op, Op::kPowInt);
  EXPECT_EQ(p.node(p.pow(x, p.constant(2.5))).op, Op::kPow);
}

TEST(ExprPoolTest, EvaluatesEveryOperator) {
  ExprPool p;
  const double y[] = {0.3, -1.7, 2.0};
  const double yp[] = {5.0};
  const double params[] = {0.25};
  EvalPoint at{y, yp, params, 1.5};
  ExprId x0 = p.var(0), x1 = p.var(1), x2 = p.var(2);
  auto ev = [&](ExprId e) { return evaluate(p, e, at); };
  EXPECT_DOUBLE_EQ(ev(p.add(x0, x1)), 0.3 - 1.7);
  EXPECT_DOUBLE_EQ(ev(p.div(x1, x2)), -0.85);
  EXPECT_DOUBLE_EQ(ev(p.pow(x2, p.constant(0.5))), std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(ev(p.pow(x2, p.param(0))), std::pow(2.0, 0.25));
  EXPECT_DOUBLE_EQ(ev(p.powi(x1, -3)), std::pow(-1.7, -3));
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kAtan2, x1, x0)), std::atan2(-1.7, 0.3));
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kHypot, x1, x2)), std::hypot(-1.7, 2.0));
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kMin, x1, x2)), -1.7);
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kMax, x1, x2)), 2.0);
  EXPECT_DOUBLE_EQ(ev(p.unary(Op::kFloor, x1)), -2.0);
  EXPECT_DOUBLE_EQ(ev(p.unary(Op::kCeil, x1)), -1.0);
  EXPECT_DOUBLE_EQ(ev(p.unary(Op::kSign, x1)), -1.0);
  EXPECT_DOUBLE_EQ(ev(p.unary(Op::kAbs, x1)), 1.7);
  EXPECT_DOUBLE_EQ(ev(p.unary(Op::kLog10, x2)), std::log10(2.0));
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kLe, x0, x2)), 1.0);
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kGt, x0, x2)), 0.0);
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kAnd, x0, p.binary(Op::kEq, x2, p.constant(2.0)))), 1.0);
  EXPECT_DOUBLE_EQ(ev(p.binary(Op::kOr, p.zero(), p.unary(Op::kNot, x0))), 0.0);
  EXPECT_DOUBLE_EQ(ev(p.select(p.binary(Op::kLt, x1, x0), p.der(0), p.time())), 5.0);
  EXPECT_DOUBLE_EQ(ev(p.mul(p.time(), p.param(0))), 0.375);
}

TEST(ExprPoolTest, NativeFunctionsAndIncidence) {
  ExprPool p;
  int h = p.register_function(
      NativeFunction{"height", 2, [](const double* a) { return a[0] * a[0] + 3.0 * a[1]; },
                     [](const double* a, double* g) {
                       g[0] = 2.0 * a[0];
                       g[1] = 3.0;
                     }});
  EXPECT_EQ(p.find_function("height"), h);
  EXPECT_FALSE(p.find_function("nope").has_value());
  EXPECT_THROW(
      p.register_function(NativeFunction{"height", 1, [](const double*) { return 0.0; }, nullptr}),
      std::invalid_argument);
  std::vector<ExprId> args{p.var(4), p.der(2)};
  ExprId e = p.add(p.call(h, args), p.param(1));
  EXPECT_EQ(p.call(h, args), p.call(h, args));
  EXPECT_THROW(p.call(h, std::vector<ExprId>{p.var(0)}), std::invalid_argument);
  const double y[] = {0, 0, 0, 0, 2.0};
  const double yp[] = {0, 0, 1.0};
  const double params[] = {0, 10.0};
  EXPECT_DOUBLE_EQ(evaluate(p, e, EvalPoint{y, yp, params, 0.0}), 4.0 + 3.0 + 10.0);
  Incidence inc = incidence(p, p.add(e, p.mul(p.var(1), p.time())));
  EXPECT_EQ(inc.vars, (std::vector<int>{1, 4}));
  EXPECT_EQ(inc.ders, (std::vector<int>{2}));
  EXPECT_EQ(inc.params, (std::vector<int>{1}));
  EXPECT_TRUE(inc.time);
  EXPECT_EQ(p.to_string(e), "(p[1] + height(y[4], y'[2]))");  // operands in canonical order
}

TEST(ExprPoolTest, DeepChainsDoNotRecurse) {
  ExprPool p;
  ExprId sum = p.zero();
  for (int i = 0; i < 200000; ++i) sum = p.add(sum, p.mul(p.constant(1.0 + i % 7), p.var(0)));
  const double y[] = {0.5};
  double expected = 0.0;
  for (int i = 0; i < 200000; ++i) expected += (1.0 + i % 7) * 0.5;
  EXPECT_NEAR(evaluate(p, sum, EvalPoint{y}), expected, 1e-9 * expected);
}

TEST(ExprPoolTest, HashConsingAgreesWithAnOrderedMapAcrossIndexGrowth) {
  // Hundreds of thousands of random nodes (the index grows many times): a node is new
  // exactly when an independent std::map of (op, operands, aux, value) has not seen it.
  ExprPool p;
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> slot(0, 3000);
  std::map<std::tuple<int, int, int>, ExprId> products;  // (var a, var b) -> a * b
  std::vector<ExprId> made;
  for (int k = 0; k < 300000; ++k) {
    int a = slot(rng), b = slot(rng);
    if (a == b) continue;
    ExprId e = p.mul(p.var(a), p.var(b));
    auto key = std::make_tuple(std::min(a, b), std::max(a, b), 0);
    auto [it, fresh] = products.emplace(key, e);
    if (!fresh) {
      ASSERT_EQ(it->second, e) << "x" << a << " * x" << b << " not shared";
    }
  }
  // Every distinct product and its two leaves, plus the pool's own 0 and 1.
  std::set<int> leaves;
  for (const auto& [key, e] : products) {
    leaves.insert(std::get<0>(key));
    leaves.insert(std::get<1>(key));
  }
  EXPECT_EQ(p.size(), products.size() + leaves.size() + 2);
  for (const auto& [key, e] : products) {
    EXPECT_EQ(p.mul(p.var(std::get<1>(key)), p.var(std::get<0>(key))), e);
  }
}

TEST(ExprPoolTest, ConstantsAreSharedByTheirBitsAndLeavesBySlot) {
  ExprPool p;
  EXPECT_EQ(p.constant(0.0), p.zero());
  EXPECT_NE(p.constant(-0.0), p.zero());  // -0 is its own constant (1/-0 = -inf)
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(p.constant(nan), p.constant(nan));
  EXPECT_EQ(p.var(7), p.var(7));
  EXPECT_NE(p.var(7), p.der(7));
  EXPECT_NE(p.var(7), p.param(7));
  // A slot far beyond the pool's size is interned as usual (no table of that size).
  const int far = 2000000000;
  EXPECT_EQ(p.var(far), p.var(far));
  EXPECT_EQ(p.node(p.var(far)).aux, far);
  EXPECT_THROW(p.var(-1), std::invalid_argument);
}

}  // namespace
}  // namespace hcc::solver
