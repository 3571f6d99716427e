// Tapes against direct graph evaluation (bitwise equal: both use the same scalar kernels in the
// same order), and Jacobian tapes against the symbolic derivative, entry by entry.
#include "solver/tape.h"

#include <cmath>
#include <random>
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

}  // namespace
}  // namespace hcc::solver
