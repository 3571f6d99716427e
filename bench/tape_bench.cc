// The compiled tapes' hot loop against hand-written C++: Tape::evaluate of the spring-chain
// residual (bench/baseline/spring_chain.cc, N masses, 2N residuals) and JacobianTape::evaluate
// of its Jacobian, each next to the same computation written as a plain loop. The ratio
// tape / hand-written is the interpretive overhead IDA sees per residual evaluation.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

#include "solver/expr.h"
#include "solver/tape.h"

namespace {

using hcc::solver::ExprId;
using hcc::solver::ExprPool;
using hcc::solver::JacobianTape;
using hcc::solver::Tape;

constexpr double kM = 1.0, kK = 100.0, kC = 0.2;

struct Chain {
  int n;
  ExprPool pool;
  std::vector<ExprId> residuals;
  std::vector<double> y, yp, out;

  explicit Chain(int masses) : n(masses) {
    const auto un = static_cast<std::size_t>(n);
    residuals.resize(2 * un);
    for (int i = 0; i < n; ++i) {
      ExprPool& p = pool;
      ExprId x = p.var(i), v = p.var(n + i);
      ExprId left = i > 0 ? p.var(i - 1) : p.zero();
      ExprId right = i + 1 < n ? p.var(i + 1) : p.zero();
      ExprId lap = p.add(p.sub(left, p.mul(p.constant(2.0), x)), right);
      residuals[static_cast<std::size_t>(i)] = p.sub(p.der(i), v);
      residuals[static_cast<std::size_t>(n + i)] =
          p.add(p.sub(p.mul(p.constant(kM), p.der(n + i)), p.mul(p.constant(kK), lap)),
                p.mul(p.constant(kC), v));
    }
    y.resize(2 * un);
    yp.resize(2 * un);
    out.resize(2 * un);
    for (std::size_t i = 0; i < 2 * un; ++i) {
      y[i] = std::sin(0.1 * static_cast<double>(i));
      yp[i] = std::cos(0.1 * static_cast<double>(i));
    }
  }
};

void hand_residual(int n, const double* x, const double* xd, double* r) {
  const double* v = x + n;
  const double* vd = xd + n;
  for (int i = 0; i < n; ++i) {
    const double left = i > 0 ? x[i - 1] : 0.0;
    const double right = i + 1 < n ? x[i + 1] : 0.0;
    r[i] = xd[i] - v[i];
    r[n + i] = kM * vd[i] - kK * (left - 2.0 * x[i] + right) + kC * v[i];
  }
}

void BM_ResidualTape(benchmark::State& state) {
  Chain c(static_cast<int>(state.range(0)));
  Tape tape = Tape::compile(c.pool, c.residuals);
  for (auto _ : state) {
    tape.evaluate(c.y.data(), c.yp.data(), nullptr, 0.0, c.out.data());
    benchmark::DoNotOptimize(c.out.data());
    benchmark::ClobberMemory();
  }
  // A label, not a counter: the CSV reporter needs the same counters in every benchmark.
  state.SetLabel("instructions=" + std::to_string(tape.num_instructions()));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(c.residuals.size()));
}

void BM_ResidualHand(benchmark::State& state) {
  Chain c(static_cast<int>(state.range(0)));
  // Same values as the tape (checked once, outside the timing).
  Tape tape = Tape::compile(c.pool, c.residuals);
  std::vector<double> ref(c.out.size());
  tape.evaluate(c.y.data(), c.yp.data(), nullptr, 0.0, ref.data());
  hand_residual(c.n, c.y.data(), c.yp.data(), c.out.data());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (std::fabs(ref[i] - c.out[i]) > 1e-12 * (1.0 + std::fabs(ref[i]))) {
      state.SkipWithError("tape and hand-written residuals differ");
      return;
    }
  }
  for (auto _ : state) {
    hand_residual(c.n, c.y.data(), c.yp.data(), c.out.data());
    benchmark::DoNotOptimize(c.out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(c.residuals.size()));
}

void BM_JacobianTape(benchmark::State& state) {
  Chain c(static_cast<int>(state.range(0)));
  std::vector<int> unknowns(c.residuals.size());
  for (std::size_t i = 0; i < unknowns.size(); ++i) unknowns[i] = static_cast<int>(i);
  JacobianTape jac = JacobianTape::compile(c.pool, c.residuals, unknowns, true);
  std::vector<double> values(jac.nnz());
  for (auto _ : state) {
    jac.evaluate(c.y.data(), c.yp.data(), nullptr, 0.0, 0.5, values.data());
    benchmark::DoNotOptimize(values.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel("nnz=" + std::to_string(jac.nnz()));
}

// The hand-written CSC fill of bench/baseline/spring_chain.cc (values only; the pattern is
// constant), 6N - 2 entries.
void BM_JacobianHand(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<double> values(static_cast<std::size_t>(6 * n - 2));
  const double cj = 0.5;
  for (auto _ : state) {
    std::size_t k = 0;
    for (int j = 0; j < n; ++j) {
      values[k++] = cj;
      if (j > 0) values[k++] = -kK;
      values[k++] = 2.0 * kK;
      if (j + 1 < n) values[k++] = -kK;
    }
    for (int j = 0; j < n; ++j) {
      values[k++] = -1.0;
      values[k++] = kC + cj * kM;
    }
    benchmark::DoNotOptimize(values.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel("nnz=" + std::to_string(values.size()));
}

void BM_CompileResidualAndJacobian(benchmark::State& state) {
  for (auto _ : state) {
    Chain c(static_cast<int>(state.range(0)));
    Tape tape = Tape::compile(c.pool, c.residuals);
    std::vector<int> unknowns(c.residuals.size());
    for (std::size_t i = 0; i < unknowns.size(); ++i) unknowns[i] = static_cast<int>(i);
    JacobianTape jac = JacobianTape::compile(c.pool, c.residuals, unknowns, true);
    benchmark::DoNotOptimize(jac.nnz());
  }
}

// N = 500, 5000 and 50000 are the chains of 1,000, 10,000 and 100,000 unknowns.
BENCHMARK(BM_ResidualTape)->Arg(10)->Arg(100)->Arg(500)->Arg(1000)->Arg(5000)->Arg(50000);
BENCHMARK(BM_ResidualHand)->Arg(10)->Arg(100)->Arg(500)->Arg(1000)->Arg(5000)->Arg(50000);
BENCHMARK(BM_JacobianTape)->Arg(1000)->Arg(50000);
BENCHMARK(BM_JacobianHand)->Arg(1000)->Arg(50000);
BENCHMARK(BM_CompileResidualAndJacobian)->Arg(1000)->Arg(5000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
