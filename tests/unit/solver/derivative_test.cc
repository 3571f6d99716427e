// Symbolic derivatives against central finite differences at seeded random points.
// Tolerance: |d - fd| <= 1e-6 * max(1, |d|), with fd = (f(x+h) - f(x-h)) / 2h,
// h = 1e-6 * max(1, |x|) (truncation ~h^2 |f'''|, rounding ~1e-16 |f| / h).
#include "solver/derivative.h"

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace hcc::solver {
namespace {

// Three unknowns, derivatives of unknown 0, one parameter; the points stay in domains where
// every test expression is smooth.
struct Fixture {
  ExprPool p;
  ExprId x = p.var(0), y = p.var(1), z = p.var(2), xd = p.der(0), k = p.param(0);
};

double fd(const ExprPool& p, ExprId e, std::vector<double> y, std::vector<double> yp,
          const double* params, Slot s) {
  double& v = s.kind == SlotKind::kVar ? y[static_cast<std::size_t>(s.index)]
                                       : yp[static_cast<std::size_t>(s.index)];
  const double v0 = v;
  const double h = 1e-6 * std::max(1.0, std::fabs(v0));
  v = v0 + h;
  double fp = evaluate(p, e, EvalPoint{y.data(), yp.data(), params, 0.7});
  v = v0 - h;
  double fm = evaluate(p, e, EvalPoint{y.data(), yp.data(), params, 0.7});
  return (fp - fm) / (2.0 * h);
}

void check_against_fd(Fixture& f, ExprId e, const std::string& label, int points = 200) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(0.2, 1.8);
  std::uniform_real_distribution<double> sgn(-1.0, 1.0);
  const Slot slots[] = {Slot::var(0), Slot::var(1), Slot::var(2), Slot::der(0)};
  for (int trial = 0; trial < points; ++trial) {
    std::vector<double> y{u(rng) * (sgn(rng) < 0 ? -1.0 : 1.0), u(rng), u(rng)};
    std::vector<double> yp{sgn(rng) * 2.0};
    const double params[] = {u(rng)};
    for (Slot s : slots) {
      ExprId de = differentiate(f.p, e, s);
      double d = evaluate(f.p, de, EvalPoint{y.data(), yp.data(), params, 0.7});
      double ref = fd(f.p, e, y, yp, params, s);
      ASSERT_NEAR(d, ref, 1e-6 * std::max(1.0, std::fabs(d)))
          << label << " d/d" << (s.kind == SlotKind::kVar ? "y" : "y'") << s.index << " at y = ("
          << y[0] << ", " << y[1] << ", " << y[2] << "), y'0 = " << yp[0]
          << "\n  derivative: " << f.p.to_string(de);
    }
  }
}

TEST(DerivativeTest, ElementaryFunctionsMatchFiniteDifferences) {
  Fixture f;
  ExprPool& p = f.p;
  auto u = [&](Op op, ExprId a) { return p.unary(op, a); };
  auto b = [&](Op op, ExprId a, ExprId c) { return p.binary(op, a, c); };
  ExprId half = p.constant(0.5);
  const std::vector<std::pair<std::string, ExprId>> cases = {
      {"x*y+z", p.add(p.mul(f.x, f.y), f.z)},
      {"x/y - z/x", p.sub(p.div(f.x, f.y), p.div(f.z, f.x))},
      {"-x*y'", p.neg(p.mul(f.x, f.xd))},
      {"y^z", p.pow(f.y, f.z)},
      {"y^k", p.pow(f.y, f.k)},
      {"x^3 + y^-2", p.add(p.powi(f.x, 3), p.powi(f.y, -2))},
      {"sin cos tan",
       p.add(u(Op::kSin, p.mul(f.x, f.y)), p.mul(u(Op::kCos, f.z), u(Op::kTan, p.mul(half, f.x))))},
      {"asin acos atan",
       p.add(u(Op::kAsin, p.mul(half, u(Op::kSin, f.x))),
             p.add(u(Op::kAcos, p.div(f.y, p.constant(2.5))), u(Op::kAtan, p.mul(f.x, f.z))))},
      {"atan2", b(Op::kAtan2, f.x, f.y)},
      {"exp log log10", p.add(u(Op::kExp, p.mul(f.x, f.y)),
                              p.mul(u(Op::kLog, f.y), u(Op::kLog10, p.add(f.z, f.y))))},
      {"sqrt", u(Op::kSqrt, p.add(f.y, p.powi(f.x, 2)))},
      {"sinh cosh tanh", p.add(u(Op::kSinh, f.x), p.mul(u(Op::kCosh, f.y), u(Op::kTanh, f.z)))},
      {"hypot", b(Op::kHypot, f.x, p.mul(f.y, f.z))},
      {"abs", p.mul(u(Op::kAbs, f.x), f.y)},
      {"min max", p.add(b(Op::kMin, f.x, f.y), b(Op::kMax, p.mul(f.y, f.z), f.xd))},
      {"floor ceil sign",
       p.add(p.mul(u(Op::kFloor, f.x), f.y), p.mul(u(Op::kCeil, f.z), u(Op::kSign, f.x)))},
      {"select", p.select(b(Op::kLt, f.x, f.y), p.mul(f.x, f.z), u(Op::kSin, f.y))},
      {"logic",
       p.mul(b(Op::kOr, b(Op::kGe, f.x, f.z), b(Op::kAnd, b(Op::kNe, f.x, f.y), u(Op::kNot, f.xd))),
             p.add(f.x, f.y))},
      {"t and p", p.mul(p.time(), p.mul(f.k, f.x))},
  };
  for (const auto& [label, e] : cases) check_against_fd(f, e, label);
}

TEST(DerivativeTest, NativeFunctionUsesItsGradient) {
  Fixture f;
  // A smooth terrain height h(x, y) = sin(x) * cos(2 y) + 0.1 x y.
  int h = f.p.register_function(NativeFunction{
      "terrain", 2,
      [](const double* a) { return std::sin(a[0]) * std::cos(2 * a[1]) + 0.1 * a[0] * a[1]; },
      [](const double* a, double* g) {
        g[0] = std::cos(a[0]) * std::cos(2 * a[1]) + 0.1 * a[1];
        g[1] = -2.0 * std::sin(a[0]) * std::sin(2 * a[1]) + 0.1 * a[0];
      }});
  std::vector<ExprId> args{f.p.mul(f.x, f.y), f.z};
  ExprId e = f.p.mul(f.p.call(h, args), f.y);
  check_against_fd(f, e, "terrain(x*y, z) * y");
  // A second derivative through a native function is reported, not silently wrong.
  ExprId d1 = differentiate(f.p, e, Slot::var(2));
  EXPECT_THROW(differentiate(f.p, d1, Slot::var(2)), std::runtime_error);
}

TEST(DerivativeTest, RandomExpressionsMatchFiniteDifferences) {
  // Random trees over smooth operators; arguments of log/sqrt are kept positive by squaring.
  Fixture f;
  ExprPool& p = f.p;
  std::mt19937 rng(2024);
  std::function<ExprId(int)> gen = [&](int depth) -> ExprId {
    std::uniform_int_distribution<int> pick(0, depth <= 0 ? 4 : 12);
    switch (pick(rng)) {
      case 0:
        return f.x;
      case 1:
        return f.y;
      case 2:
        return f.z;
      case 3:
        return f.xd;
      case 4:
        return p.constant(std::uniform_real_distribution<double>(-2, 2)(rng));
      case 5:
        return p.add(gen(depth - 1), gen(depth - 1));
      case 6:
        return p.sub(gen(depth - 1), gen(depth - 1));
      case 7:
        return p.mul(gen(depth - 1), gen(depth - 1));
      case 8:
        return p.div(gen(depth - 1), p.add(p.constant(1.5), p.powi(gen(depth - 1), 2)));
      case 9:
        return p.unary(Op::kSin, gen(depth - 1));
      case 10:
        return p.unary(Op::kExp, p.mul(p.constant(0.3), gen(depth - 1)));
      case 11:
        return p.unary(Op::kLog, p.add(p.constant(0.5), p.powi(gen(depth - 1), 2)));
      default:
        return p.unary(Op::kSqrt, p.add(p.one(), p.powi(gen(depth - 1), 2)));
    }
  };
  for (int i = 0; i < 40; ++i) check_against_fd(f, gen(4), "random #" + std::to_string(i), 25);
}

TEST(DerivativeTest, IndependentExpressionsGiveStructuralZero) {
  ExprPool p;
  ExprId e = p.mul(p.unary(Op::kSin, p.var(0)), p.der(1));
  EXPECT_EQ(differentiate(p, e, Slot::var(1)), p.zero());
  EXPECT_EQ(differentiate(p, e, Slot::der(0)), p.zero());
  EXPECT_EQ(differentiate(p, e, Slot::der(1)), p.unary(Op::kSin, p.var(0)));
  // Linear in y0: the derivative does not mention y0.
  ExprId lin = p.add(p.mul(p.constant(3.0), p.var(0)), p.unary(Op::kCos, p.var(1)));
  EXPECT_EQ(differentiate(p, lin, Slot::var(0)), p.constant(3.0));
}

}  // namespace
}  // namespace hcc::solver
