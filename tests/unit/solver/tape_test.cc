// Tapes against direct graph evaluation (bitwise equal: both use the same scalar kernels in the
// same order), and Jacobian tapes against the symbolic derivative, entry by entry; random
// expression DAGs against a recursive evaluation written here, and against finite
// differences; the register allocator's edge cases and the fused instructions.
#include "solver/tape.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include <gtest/gtest.h>

#include "solver/derivative.h"

namespace hcc::solver {
namespace {

TEST(TapeTest, MatchesDirectEvaluationAndSharesSubexpressions) {
  ExprPool p;
  int sq =
      p.register_function(NativeFunction{"sq", 1, [](const double* a) { return a[0] * a[0]; },
                                         [](const double* a, double* g) { g[0] = 2.0 * a[0]; }});
  ExprId x = p.var(0), y = p.var(1), v = p.der(1);
  ExprId shared = p.unary(Op::kSin, p.mul(x, y));
  std::vector<ExprId> outs{
      p.add(shared, p.mul(p.param(0), v)),
      p.mul(shared, p.unary(Op::kExp, p.time())),
      p.select(p.binary(Op::kLt, x, y), p.call(sq, std::vector<ExprId>{x}), p.powi(y, -2)),
      p.constant(42.0),
      x,
      p.call_gradient(sq, 0, std::vector<ExprId>{p.add(x, y)}),
  };
  Tape tape = Tape::compile(p, outs);
  EXPECT_EQ(tape.num_outputs(), outs.size());
  EXPECT_EQ(tape.max_var_slot(), 1);
  EXPECT_EQ(tape.max_der_slot(), 1);
  EXPECT_EQ(tape.max_param_slot(), 0);
  // sin(x*y) appears in two outputs but is one instruction.
  std::size_t nodes = topological_order(p, outs).size();
  EXPECT_LE(tape.num_instructions(), nodes);

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<double> out(outs.size());
  for (int trial = 0; trial < 500; ++trial) {
    const double yv[] = {u(rng), u(rng)};
    const double ypv[] = {0.0, u(rng)};
    const double params[] = {u(rng)};
    double t = u(rng);
    tape.evaluate(yv, ypv, params, t, out.data());
    for (std::size_t k = 0; k < outs.size(); ++k) {
      double ref = evaluate(p, outs[k], EvalPoint{yv, ypv, params, t});
      ASSERT_EQ(out[k], ref) << "output " << k << " trial " << trial;
    }
  }
}

TEST(TapeTest, EmptyTapeIsValid) {
  ExprPool p;
  Tape tape = Tape::compile(p, {});
  tape.evaluate(nullptr, nullptr, nullptr, 0.0, nullptr);
  EXPECT_EQ(tape.num_outputs(), 0u);
}

TEST(JacobianTapeTest, PatternAndValuesMatchSymbolicPartials) {
  ExprPool p;
  ExprId y0 = p.var(0), y1 = p.var(1), y2 = p.var(2);
  // F0 = y0' + 0.04 y0 - 1e4 y1 y2, F1 = y1' - 3e7 y1^2, F2 = y0 + y1 + y2 - 1.
  std::vector<ExprId> rows{
      p.sub(p.add(p.der(0), p.mul(p.constant(0.04), y0)), p.mul(p.constant(1e4), p.mul(y1, y2))),
      p.sub(p.der(1), p.mul(p.constant(3e7), p.powi(y1, 2))),
      p.sub(p.add(p.add(y0, y1), y2), p.one()),
  };
  std::vector<int> unknowns{0, 1, 2};
  JacobianTape jac = JacobianTape::compile(p, rows, unknowns, /*with_derivatives=*/true);
  // Column 0: rows 0, 2; column 1: rows 0, 1, 2; column 2: rows 0, 2.
  EXPECT_EQ(std::vector<int>(jac.entry_rows().begin(), jac.entry_rows().end()),
            (std::vector<int>{0, 2, 0, 1, 2, 0, 2}));
  EXPECT_EQ(std::vector<int>(jac.column_starts().begin(), jac.column_starts().end()),
            (std::vector<int>{0, 2, 5, 7}));
  const double y[] = {0.9, 2e-5, 0.1};
  const double yp[] = {0.0, 0.0, 0.0};
  const double cj = 12.5;
  std::vector<double> values(jac.nnz());
  jac.evaluate(y, yp, nullptr, 0.0, cj, values.data());
  for (std::size_t k = 0; k < jac.nnz(); ++k) {
    ExprId row = rows[static_cast<std::size_t>(jac.entry_rows()[k])];
    int col = jac.entry_cols()[k];
    double ref = evaluate(p, differentiate(p, row, Slot::var(col)), EvalPoint{y, yp}) +
                 cj * evaluate(p, differentiate(p, row, Slot::der(col)), EvalPoint{y, yp});
    EXPECT_DOUBLE_EQ(values[k], ref) << "entry " << k;
  }
  EXPECT_DOUBLE_EQ(values[0], 0.04 + cj);            // dF0/dy0 + cj dF0/dy0'
  EXPECT_DOUBLE_EQ(values[2], -1e4 * 0.1);           // dF0/dy1
  EXPECT_DOUBLE_EQ(values[3], cj - 2 * 3e7 * 2e-5);  // dF1/dy1 + cj

  // Restricted to unknowns {2, 0} without derivative slots (a point-phase block).
  std::vector<int> block{2, 0};
  JacobianTape sub = JacobianTape::compile(p, std::span(rows).subspan(0, 1), block, false);
  ASSERT_EQ(sub.nnz(), 2u);
  std::vector<double> sv(2);
  sub.evaluate(y, yp, nullptr, 0.0, 0.0, sv.data());
  EXPECT_DOUBLE_EQ(sv[0], -1e4 * 2e-5);  // column 0 is y2
  EXPECT_DOUBLE_EQ(sv[1], 0.04);
}

// --- Random expression DAGs -------------------------------------------------------------

struct Point {
  std::vector<double> y, yp, params;
  double t = 0.0;
};

// A straightforward recursive evaluation of the graph, independent of ops.h and of the
// tape (only the documented semantics: comparisons 0/1, select on c != 0, min/max keep the
// first operand unless the second is strictly smaller/greater, x^n for the exponents the
// generator uses written out).
double reference(const ExprPool& p, ExprId e, const Point& at,
                 std::unordered_map<std::int32_t, double>& memo) {
  if (auto it = memo.find(e.index); it != memo.end()) return it->second;
  const Node& n = p.node(e);
  auto r = [&](std::int32_t id) { return reference(p, ExprId{id}, at, memo); };
  double v = 0.0;
  switch (n.op) {
    case Op::kConst:
      v = n.value;
      break;
    case Op::kVar:
      v = at.y[static_cast<std::size_t>(n.aux)];
      break;
    case Op::kDer:
      v = at.yp[static_cast<std::size_t>(n.aux)];
      break;
    case Op::kParam:
      v = at.params[static_cast<std::size_t>(n.aux)];
      break;
    case Op::kTime:
      v = at.t;
      break;
    case Op::kNeg:
      v = -r(n.a);
      break;
    case Op::kSin:
      v = std::sin(r(n.a));
      break;
    case Op::kCos:
      v = std::cos(r(n.a));
      break;
    case Op::kTanh:
      v = std::tanh(r(n.a));
      break;
    case Op::kExp:
      v = std::exp(r(n.a));
      break;
    case Op::kSqrt:
      v = std::sqrt(r(n.a));
      break;
    case Op::kAbs:
      v = std::fabs(r(n.a));
      break;
    case Op::kPowInt: {
      const double x = r(n.a);
      if (n.aux == 2)
        v = x * x;
      else if (n.aux == 3)
        v = x * (x * x);
      else if (n.aux == -1)
        v = 1.0 / x;
      else if (n.aux == -2)
        v = 1.0 / (x * x);
      else
        ADD_FAILURE() << "exponent " << n.aux << " not generated";
      break;
    }
    case Op::kAdd:
      v = r(n.a) + r(n.b);
      break;
    case Op::kSub:
      v = r(n.a) - r(n.b);
      break;
    case Op::kMul:
      v = r(n.a) * r(n.b);
      break;
    case Op::kDiv:
      v = r(n.a) / r(n.b);
      break;
    case Op::kHypot:
      v = std::hypot(r(n.a), r(n.b));
      break;
    case Op::kMin: {
      double a = r(n.a), b = r(n.b);
      v = b < a ? b : a;
      break;
    }
    case Op::kMax: {
      double a = r(n.a), b = r(n.b);
      v = b > a ? b : a;
      break;
    }
    case Op::kLt:
      v = r(n.a) < r(n.b) ? 1.0 : 0.0;
      break;
    case Op::kGe:
      v = r(n.a) >= r(n.b) ? 1.0 : 0.0;
      break;
    case Op::kSelect:
      v = r(n.c) != 0.0 ? r(n.a) : r(n.b);
      break;
    case Op::kCall:
    case Op::kCallGrad: {
      std::vector<double> args;
      for (std::int32_t a : p.call_args(e)) args.push_back(r(a));
      const NativeFunction& f = p.function(n.aux);
      if (n.op == Op::kCall) {
        v = f.value(args.data());
      } else {
        std::vector<double> g(args.size());
        f.gradient(args.data(), g.data());
        v = g[static_cast<std::size_t>(n.c)];
      }
      break;
    }
    default:
      ADD_FAILURE() << "op " << op_name(n.op) << " not generated";
  }
  memo.emplace(e.index, v);
  return v;
}

double reference(const ExprPool& p, ExprId e, const Point& at) {
  std::unordered_map<std::int32_t, double> memo;
  // The nodes below e first, lowest index first (a node's operands are made before it):
  // each call then recurses one level, so a 10,000-term sum does not overflow the stack
  // (under AddressSanitizer's larger frames it did).
  std::vector<std::int32_t> below, stack{e.index};
  std::unordered_set<std::int32_t> seen{e.index};
  while (!stack.empty()) {
    std::int32_t i = stack.back();
    stack.pop_back();
    below.push_back(i);
    const Node& n = p.node(ExprId{i});
    std::vector<std::int32_t> kids;
    if (n.op == Op::kCall || n.op == Op::kCallGrad) {
      for (std::int32_t a : p.call_args(ExprId{i})) kids.push_back(a);
    } else if (n.op != Op::kConst && n.op != Op::kVar && n.op != Op::kDer && n.op != Op::kParam &&
               n.op != Op::kTime) {
      for (std::int32_t k : {n.a, n.b, n.c}) {
        if (k >= 0) kids.push_back(k);
      }
    }
    for (std::int32_t k : kids) {
      if (seen.insert(k).second) stack.push_back(k);
    }
  }
  std::sort(below.begin(), below.end());
  for (std::int32_t i : below) reference(p, ExprId{i}, at, memo);
  return memo.at(e.index);
}

bool same_bits(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) ||
         std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// f(a, b) = a b + sin a, with its gradient.
int register_native(ExprPool& p) {
  return p.register_function(
      NativeFunction{"f2", 2, [](const double* a) { return a[0] * a[1] + std::sin(a[0]); },
                     [](const double* a, double* g) {
                       g[0] = a[1] + std::cos(a[0]);
                       g[1] = a[0];
                     }});
}

// A random DAG over y[0..3], y'[0..2], p[0..1], t and constants; each node picks operands
// among all earlier nodes (heavy sharing), biased towards the latest (depth). `smooth`
// keeps to differentiable operations with bounded values (for the Jacobian tests).
std::vector<ExprId> random_dag(ExprPool& p, std::mt19937& rng, int ops, bool smooth, int native) {
  std::vector<ExprId> nodes;
  for (int i = 0; i < 4; ++i) nodes.push_back(p.var(i));
  for (int i = 0; i < 3; ++i) nodes.push_back(p.der(i));
  if (!smooth) {
    nodes.push_back(p.param(0));
    nodes.push_back(p.param(1));
    nodes.push_back(p.time());
    nodes.push_back(p.zero());
    nodes.push_back(p.one());
  }
  std::uniform_real_distribution<double> cv(-3.0, 3.0);
  nodes.push_back(p.constant(cv(rng)));
  nodes.push_back(p.constant(2.0));
  auto pick = [&]() {
    std::size_t n = nodes.size();
    std::uniform_int_distribution<std::size_t> recent(n > 6 ? n - 6 : 0, n - 1), any(0, n - 1);
    return nodes[(rng() % 3 == 0) ? any(rng) : recent(rng)];
  };
  const int kinds = smooth ? 11 : 21;
  // In smooth DAGs a product's second factor goes through tanh, so that values and higher
  // derivatives stay moderate (finite differences stay accurate).
  auto factor = [&](ExprId e) { return smooth ? p.unary(Op::kTanh, e) : e; };
  for (int k = 0; k < ops; ++k) {
    ExprId a = pick(), b = pick();
    ExprId e;
    switch (std::uniform_int_distribution<int>(0, kinds - 1)(rng)) {
      case 0:
      case 1:
        e = p.add(a, b);
        break;
      case 2:
      case 3:
        e = p.sub(a, b);
        break;
      case 4:
      case 5:
        e = p.mul(a, factor(b));
        break;
      case 6:
        e = p.neg(a);
        break;
      case 7:
        e = p.add(a, p.mul(b, factor(pick())));
        break;  // fused patterns, on purpose
      case 8:
        e = p.sub(p.neg(a), p.mul(b, factor(pick())));
        break;
      case 9:
        e = smooth ? p.unary(Op::kSin, a) : p.div(a, b);
        break;
      case 10:
        e = smooth ? p.div(a, p.add(p.constant(2.0), p.mul(b, b))) : p.unary(Op::kExp, a);
        break;
      case 11:
        e = p.unary(Op::kSqrt, a);
        break;
      case 12:
        e = p.unary(Op::kAbs, a);
        break;
      case 13:
        e = p.unary(Op::kCos, a);
        break;
      case 14:
        e = p.powi(a, std::array{-2, -1, 2, 3}[rng() % 4]);
        break;
      case 15:
        e = p.binary(Op::kMin, a, b);
        break;
      case 16:
        e = p.binary(Op::kMax, a, b);
        break;
      case 17:
        e = p.select(p.binary(Op::kLt, a, b), pick(), pick());
        break;
      case 18:
        e = p.binary(Op::kGe, a, b);
        break;
      case 19:
        e = p.call(native, std::vector<ExprId>{a, b});
        break;
      default:
        e = p.call_gradient(native, static_cast<int>(rng() % 2), std::vector<ExprId>{a, b});
    }
    nodes.push_back(e);
  }
  return nodes;
}

Point random_point(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Point at;
  for (int i = 0; i < 4; ++i) at.y.push_back(u(rng));
  for (int i = 0; i < 3; ++i) at.yp.push_back(u(rng));
  for (int i = 0; i < 2; ++i) at.params.push_back(u(rng));
  at.t = u(rng);
  return at;
}

TEST(TapeRandomTest, BitIdenticalToRecursiveEvaluation) {
  std::mt19937 rng(20261215);
  for (int dag = 0; dag < 300; ++dag) {
    ExprPool p;
    const int native = register_native(p);
    std::vector<ExprId> nodes = random_dag(p, rng, 10 + dag % 60, false, native);
    // Outputs: the last node, then random ones (leaves, constants and repeats included).
    std::vector<ExprId> outs{nodes.back()};
    const std::size_t extra = rng() % 8;
    for (std::size_t k = 0; k < extra; ++k) outs.push_back(nodes[rng() % nodes.size()]);
    Tape tape = Tape::compile(p, outs);
    ASSERT_EQ(tape.num_outputs(), outs.size());
    std::vector<double> out(outs.size());
    for (int trial = 0; trial < 10; ++trial) {
      Point at = random_point(rng, trial % 2 == 0 ? 3.0 : 0.5);
      tape.evaluate(at.y.data(), at.yp.data(), at.params.data(), at.t, out.data());
      for (std::size_t k = 0; k < outs.size(); ++k) {
        const double ref = reference(p, outs[k], at);
        ASSERT_TRUE(same_bits(out[k], ref))
            << "dag " << dag << " output " << k << ": tape " << out[k] << ", reference " << ref
            << " for " << p.to_string(outs[k]);
      }
    }
  }
}

TEST(TapeRandomTest, JacobianMatchesSymbolicPartialsAndFiniteDifferences) {
  std::mt19937 rng(77);
  for (int dag = 0; dag < 100; ++dag) {
    ExprPool p;
    std::vector<ExprId> nodes = random_dag(p, rng, 15 + dag % 40, true, -1);
    std::vector<ExprId> rows;
    for (int i = 0; i < 4; ++i) rows.push_back(nodes[nodes.size() - 1 - rng() % 8]);
    std::vector<int> unknowns{0, 1, 2, 3};
    JacobianTape jac = JacobianTape::compile(p, rows, unknowns, /*with_derivatives=*/true);
    Point at = random_point(rng, 1.5);
    const double cj = 0.75;
    std::vector<double> values(jac.nnz());
    jac.evaluate(at.y.data(), at.yp.data(), nullptr, 0.0, cj, values.data());
    std::vector<std::vector<bool>> seen(rows.size(), std::vector<bool>(unknowns.size(), false));
    for (std::size_t k = 0; k < jac.nnz(); ++k) {
      const auto i = static_cast<std::size_t>(jac.entry_rows()[k]);
      const int j = jac.entry_cols()[k];
      seen[i][static_cast<std::size_t>(j)] = true;
      // The symbolic partials, evaluated directly: the same value bit for bit.
      ExprId da = differentiate(p, rows[i], Slot::var(j));
      ExprId db = differentiate(p, rows[i], Slot::der(j));
      double sym = da == p.zero() ? 0.0 : reference(p, da, at);
      if (db != p.zero()) sym += cj * reference(p, db, at);
      ASSERT_TRUE(same_bits(values[k], sym)) << "dag " << dag << " entry " << k;
      // Central differences along (e_j, cj e_j) of the residual's recursive evaluation.
      const double h = 1e-6;
      Point plus = at, minus = at;
      plus.y[static_cast<std::size_t>(j)] += h;
      minus.y[static_cast<std::size_t>(j)] -= h;
      if (j < 3) {
        plus.yp[static_cast<std::size_t>(j)] += cj * h;
        minus.yp[static_cast<std::size_t>(j)] -= cj * h;
      }
      const double fd = (reference(p, rows[i], plus) - reference(p, rows[i], minus)) / (2 * h);
      EXPECT_NEAR(values[k], fd, 1e-5 * (1.0 + std::fabs(fd))) << "dag " << dag << " entry " << k;
    }
    // Entries left out of the pattern have zero partials.
    for (std::size_t i = 0; i < rows.size(); ++i) {
      for (int j = 0; j < 4; ++j) {
        if (seen[i][static_cast<std::size_t>(j)]) continue;
        EXPECT_EQ(differentiate(p, rows[i], Slot::var(j)), p.zero());
        EXPECT_EQ(differentiate(p, rows[i], Slot::der(j)), p.zero());
      }
    }
  }
}

// --- Register reuse and fused instructions ------------------------------------------------

std::vector<double> run(Tape& tape, const Point& at) {
  std::vector<double> out(tape.num_outputs());
  tape.evaluate(at.y.data(), at.yp.data(), at.params.data(), at.t, out.data());
  return out;
}

void expect_reference(const ExprPool& p, Tape& tape, const std::vector<ExprId>& outs,
                      const Point& at) {
  std::vector<double> out = run(tape, at);
  for (std::size_t k = 0; k < outs.size(); ++k) {
    EXPECT_TRUE(same_bits(out[k], reference(p, outs[k], at)))
        << "output " << k << ": " << out[k] << " for " << p.to_string(outs[k]);
  }
}

TEST(TapeRegistersTest, OutputReadByLaterOperationsLeavesAndRepeats) {
  ExprPool p;
  ExprId x = p.var(0), y = p.var(1);
  ExprId s = p.unary(Op::kSin, p.mul(x, y));  // an output, then read by two later outputs
  ExprId u = p.add(s, p.constant(1.5));
  ExprId w = p.mul(s, u);
  std::vector<ExprId> outs{s, u, w, x, p.constant(-4.0), s, p.time(), w};
  Tape tape = Tape::compile(p, outs);
  Point at{{0.3, -1.7}, {}, {}, 2.5};
  std::vector<double> out = run(tape, at);
  EXPECT_EQ(out[0], std::sin(0.3 * -1.7));
  EXPECT_EQ(out[1], std::sin(0.3 * -1.7) + 1.5);
  EXPECT_EQ(out[2], std::sin(0.3 * -1.7) * (std::sin(0.3 * -1.7) + 1.5));
  EXPECT_EQ(out[3], 0.3);
  EXPECT_EQ(out[4], -4.0);
  EXPECT_EQ(out[5], out[0]);
  EXPECT_EQ(out[6], 2.5);
  EXPECT_EQ(out[7], out[2]);
  // x*y is the only intermediate: one register.
  EXPECT_EQ(tape.num_registers(), 1u);
  // A second evaluation at another point (registers and outputs overwritten, not stale).
  Point other{{-2.0, 0.25}, {}, {}, -1.0};
  expect_reference(p, tape, outs, other);
}

TEST(TapeRegistersTest, OperandReadTwiceIsFreedOnce) {
  // t = sin(x) dies in hypot(t, t) (an instruction of its own, not folded). Were its
  // register freed twice, it would be on the free list twice, and sin(y) and cos(y), live at
  // once in the second output, would both get it.
  ExprPool p;
  ExprId x = p.var(0), y = p.var(1);
  ExprId t = p.unary(Op::kSin, x);
  std::vector<ExprId> outs{
      p.unary(Op::kExp, p.binary(Op::kHypot, t, t)),
      p.add(p.unary(Op::kSin, y), p.unary(Op::kCos, y)),
  };
  Tape tape = Tape::compile(p, outs);
  for (double xv : {0.7, -2.1}) {
    const double yv = 1.3 - xv;
    std::vector<double> out = run(tape, Point{{xv, yv}, {}, {}, 0.0});
    EXPECT_EQ(out[0], std::exp(std::hypot(std::sin(xv), std::sin(xv))));
    EXPECT_EQ(out[1], std::sin(yv) + std::cos(yv));
  }
}

TEST(TapeRegistersTest, LongSumNeedsFewRegistersAndLongLiveRangesSurvive) {
  // sum_i sin(y_i) over 10,000 terms, plus a value computed first and read only at the end.
  ExprPool p;
  constexpr int kTerms = 10000;
  ExprId early = p.unary(Op::kExp, p.var(0));
  ExprId sum = p.zero();
  for (int i = 0; i < kTerms; ++i) sum = p.add(sum, p.unary(Op::kSin, p.var(i)));
  ExprId last = p.mul(sum, early);
  std::vector<ExprId> outs{last};
  Tape tape = Tape::compile(p, outs);
  EXPECT_LE(tape.num_registers(), 4u);  // one register per node would be about 20,000
  Point at;
  for (int i = 0; i < kTerms; ++i) at.y.push_back(0.001 * static_cast<double>(i) - 3.0);
  expect_reference(p, tape, outs, at);
}

TEST(TapeRegistersTest, HeavySharing) {
  // A Fibonacci-like ladder: each node reads the two before it and the first node, and
  // every fifth node is an output.
  ExprPool p;
  std::vector<ExprId> n{p.var(0), p.var(1)};
  for (std::size_t i = 2; i < 200; ++i) {
    ExprId e = i % 3 == 0 ? p.mul(n[i - 1], p.constant(0.5)) : p.sub(n[i - 1], n[i - 2]);
    n.push_back(p.add(p.unary(Op::kSin, e), p.mul(n[0], n[i - 2])));
  }
  std::vector<ExprId> outs;
  for (std::size_t i = 0; i < n.size(); i += 5) outs.push_back(n[i]);
  Tape tape = Tape::compile(p, outs);
  expect_reference(p, tape, outs, Point{{0.3, 0.9}, {}, {}, 0.0});
  expect_reference(p, tape, outs, Point{{-1.1, 0.2}, {}, {}, 0.0});
}

TEST(TapeFusionTest, PatternsAreOneInstructionAndBitIdentical) {
  ExprPool p;
  ExprId a = p.param(0), b = p.param(1), c = p.param(2);
  struct Case {
    ExprId e;
    std::size_t instructions;
  };
  const std::vector<Case> cases{
      {p.add(p.mul(a, b), c), 1},                   // a * b + c
      {p.add(c, p.mul(a, b)), 1},                   // c + a * b
      {p.sub(p.mul(a, b), c), 1},                   // a * b - c
      {p.sub(c, p.mul(a, b)), 1},                   // c - a * b
      {p.add(p.div(a, b), c), 1},                   // a / b + c
      {p.add(c, p.div(a, b)), 1},                   // c + a / b
      {p.sub(p.div(a, b), c), 1},                   // a / b - c
      {p.sub(c, p.div(a, b)), 1},                   // c - a / b
      {p.add(p.mul(a, b), p.mul(c, p.var(0))), 1},  // a * b + c * y0
      {p.sub(p.mul(a, b), p.mul(c, p.var(0))), 1},  // a * b - c * y0
      {p.add(c, p.neg(p.unary(Op::kSin, a))), 2},   // c + (-sin a): sin, then c - sin a
      {p.add(p.neg(p.unary(Op::kSin, a)), c), 2},   // (-sin a) + c
      {p.sub(c, p.neg(p.unary(Op::kSin, a))), 2},   // c - (-sin a)
      {p.mul(p.constant(3.0), p.var(0)), 1},        // a constant times a load
  };
  // Chosen so that a fused multiply-add would differ: a b = 1 - 2^-60 rounds to 1, so
  // a b - 1 is 0 when the product is rounded first and -2^-60 under contraction.
  Point at{{0.25}, {}, {1.0 + std::ldexp(1.0, -30), 1.0 - std::ldexp(1.0, -30), -1.0}, 0.0};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    std::vector<ExprId> outs{cases[k].e};
    Tape tape = Tape::compile(p, outs);
    EXPECT_EQ(tape.num_instructions(), cases[k].instructions) << p.to_string(cases[k].e);
    expect_reference(p, tape, outs, at);
  }
  Tape fused = Tape::compile(p, std::vector<ExprId>{p.add(p.mul(a, b), c)});
  EXPECT_EQ(run(fused, at)[0], 0.0);  // not std::fma(a, b, c), which is -2^-60
  EXPECT_NE(std::fma(at.params[0], at.params[1], at.params[2]), 0.0);
}

TEST(TapeFusionTest, SharedProductIsComputedOnce) {
  // m = a * b has two readers: not folded into either (it would be computed twice).
  ExprPool p;
  ExprId a = p.param(0), b = p.param(1);
  ExprId m = p.mul(a, b);
  std::vector<ExprId> outs{p.add(m, p.var(0)), p.sub(p.var(1), m)};
  Tape tape = Tape::compile(p, outs);
  EXPECT_EQ(tape.num_instructions(), 3u);
  expect_reference(p, tape, outs, Point{{0.5, -0.25}, {}, {1.5, 3.0}, 0.0});
  // A product that is itself an output is not folded either.
  std::vector<ExprId> outs2{m, p.add(m, p.var(0))};
  Tape tape2 = Tape::compile(p, outs2);
  EXPECT_EQ(tape2.num_instructions(), 2u);
  expect_reference(p, tape2, outs2, Point{{0.5, -0.25}, {}, {1.5, 3.0}, 0.0});
}

}  // namespace
}  // namespace hcc::solver
