#include "solver/initialization.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include <Eigen/Dense>

#include "solver/tape.h"

namespace hcc::solver {

namespace {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;

std::size_t idx(int i) { return static_cast<std::size_t>(i); }
Eigen::Index ei(std::size_t i) { return static_cast<Eigen::Index>(i); }

// The equations' values and Jacobian at w, through compiled tapes.
struct System {
  Tape residual;
  JacobianTape jacobian;
  std::size_t m = 0, n = 0;
  std::vector<double> values;

  System(ExprPool& pool, std::span<const ExprId> equations, std::size_t num_variables)
      : m(equations.size()), n(num_variables) {
    std::vector<int> unknowns(n);
    std::iota(unknowns.begin(), unknowns.end(), 0);
    residual = Tape::compile(pool, equations);
    jacobian = JacobianTape::compile(pool, equations, unknowns, false);
    values.resize(jacobian.nnz());
  }
  Vector f(std::vector<double>& w, std::span<const double> p, double t) {
    Vector out(ei(m));
    residual.evaluate(w.data(), nullptr, p.data(), t, out.data());
    return out;
  }
  Matrix jac(std::vector<double>& w, std::span<const double> p, double t) {
    Matrix j = Matrix::Zero(ei(m), ei(n));
    jacobian.evaluate(w.data(), nullptr, p.data(), t, 0.0, values.data());
    auto rows = jacobian.entry_rows();
    auto cols = jacobian.entry_cols();
    for (std::size_t k = 0; k < values.size(); ++k) j(rows[k], cols[k]) += values[k];
    return j;
  }
};

// An orthonormal basis of a row space, grown one row at a time.
struct RowBasis {
  std::vector<Vector> rows;
  // The part of `r` outside the span, relative to |r| (Gram-Schmidt twice, for rounding).
  double outside(const Vector& r, Vector* rest) const {
    double scale = r.norm();
    if (!(scale > 0.0)) return 0.0;
    Vector v = r / scale;
    for (int pass = 0; pass < 2; ++pass) {
      for (const Vector& q : rows) v -= q.dot(v) * q;
    }
    if (rest) *rest = v;
    return v.norm();
  }
  bool add(const Vector& r) {
    Vector rest;
    if (!(outside(r, &rest) > kInitialRankTolerance)) return false;
    rows.push_back(rest / rest.norm());
    return true;
  }
};

bool finite(const Vector& v) { return v.allFinite(); }

}  // namespace

InitialPoint solve_initial_point(ExprPool& pool, std::span<const ExprId> equations,
                                 std::size_t num_variables, std::span<const StartValue> starts,
                                 std::span<const double> start_point,
                                 std::span<const double> params, double t) {
  if (start_point.size() != num_variables)
    throw std::invalid_argument("solve_initial_point: start point of the wrong size");
  const std::size_t n = num_variables;
  System sys(pool, equations, n);
  std::vector<double> w(start_point.begin(), start_point.end());
  for (const StartValue& s : starts) {
    if (s.variable < 0 || idx(s.variable) >= n)
      throw std::invalid_argument("solve_initial_point: start of an unknown variable");
    w[idx(s.variable)] = s.value;
  }
  InitialPoint out;
  const Matrix j0 = sys.jac(w, params, t);
  if (!j0.allFinite()) throw InitialPointError("the Jacobian is not finite at the start values");
  RowBasis basis;
  for (std::size_t i = 0; i < sys.m; ++i) basis.add(j0.row(ei(i)).transpose());
  out.degrees_of_freedom = static_cast<int>(n - basis.rows.size());
  auto unit = [&](int v) {
    Vector e = Vector::Zero(ei(n));
    e(v) = 1.0;
    return e;
  };
  std::vector<int> pins;  // imposed variables, in order; their values below
  std::vector<double> pin_values;
  for (std::size_t k = 0; k < starts.size(); ++k) {
    const StartValue& s = starts[k];
    if (!s.fixed && basis.rows.size() >= n) continue;
    if (std::find(pins.begin(), pins.end(), s.variable) != pins.end()) {
      if (s.fixed) out.redundant.push_back(static_cast<int>(k));
      continue;
    }
    if (basis.add(unit(s.variable))) {
      out.imposed.push_back(static_cast<int>(k));
      if (!s.fixed) out.guesses_used.push_back(static_cast<int>(k));
      pins.push_back(s.variable);
      pin_values.push_back(s.value);
    } else if (s.fixed) {
      out.redundant.push_back(static_cast<int>(k));
    }
  }
  // Degrees of freedom no start covers (a variable the caller gave no start): it keeps its
  // value from the start point.
  for (std::size_t v = 0; v < n && basis.rows.size() < n; ++v) {
    if (basis.add(unit(static_cast<int>(v)))) {
      out.unpinned.push_back(static_cast<int>(v));
      pins.push_back(static_cast<int>(v));
      pin_values.push_back(w[v]);
    }
  }

  // Newton on [G(w); w_p - c_p] = 0 with least-squares steps.
  const std::size_t rows = sys.m + pins.size();
  auto residual = [&](std::vector<double>& x) {
    Vector f(ei(rows));
    f.head(ei(sys.m)) = sys.f(x, params, t);
    for (std::size_t k = 0; k < pins.size(); ++k)
      f(ei(sys.m + k)) = x[idx(pins[k])] - pin_values[k];
    return f;
  };
  auto jacobian = [&](std::vector<double>& x) {
    Matrix a = Matrix::Zero(ei(rows), ei(n));
    a.topRows(ei(sys.m)) = sys.jac(x, params, t);
    for (std::size_t k = 0; k < pins.size(); ++k) a(ei(sys.m + k), pins[k]) = 1.0;
    return a;
  };
  Vector f = residual(w);
  int it = 0;
  for (;; ++it) {
    if (!finite(f)) throw InitialPointError("a residual is not finite at the start values");
    if (f.cwiseAbs().maxCoeff() <= kInitialResidualTolerance) break;
    if (it >= kInitialMaxIterations)
      throw InitialPointError(
          fmt::format("Newton did not converge in {} iterations (largest residual {:g})", it,
                      f.cwiseAbs().maxCoeff()));
    Matrix a = jacobian(w);
    Eigen::ColPivHouseholderQR<Matrix> qr(a);
    qr.setThreshold(kInitialRankTolerance);
    if (qr.rank() < static_cast<Eigen::Index>(n))
      throw InitialPointError(
          fmt::format("the equations with the imposed start values are singular at the "
                      "iterate (rank {} of {})",
                      qr.rank(), n));
    Vector dx = qr.solve(-f);
    double lambda = 1.0;
    const double f0 = f.squaredNorm();
    std::vector<double> trial(n);
    Vector ft;
    bool accepted = false;
    for (int h = 0; h < 30; ++h, lambda *= 0.5) {
      for (std::size_t i = 0; i < n; ++i) trial[i] = w[i] + lambda * dx(ei(i));
      ft = residual(trial);
      if (finite(ft) && ft.squaredNorm() < (1.0 - 1e-4 * lambda) * f0) {
        accepted = true;
        break;
      }
    }
    if (!accepted) {
      // A least-squares step that does not reduce ||F|| is a point of the equations that
      // are inconsistent among themselves: stop there (the checks below say which).
      break;
    }
    w = trial;
    f = ft;
    if (lambda == 1.0 &&
        dx.cwiseAbs().maxCoeff() <=
            1e-15 * (1.0 + Eigen::Map<Vector>(w.data(), ei(n)).cwiseAbs().maxCoeff()))
      break;
  }
  if (!(f.cwiseAbs().maxCoeff() <= std::sqrt(kInitialResidualTolerance)))
    throw InitialPointError(
        fmt::format("Newton stopped with the largest residual {:g}", f.cwiseAbs().maxCoeff()));
  out.values = w;

  // Redundant fixed values: each must be what the rest gives.
  for (int k : out.redundant) {
    const StartValue& s = starts[idx(k)];
    double got = w[idx(s.variable)];
    if (std::abs(got - s.value) <= kInitialValueTolerance * (1.0 + std::abs(s.value))) continue;
    out.conflict = k;
    out.implied = got;
    // What its value depends on: its unit row in the rows of the equations and the imposed
    // starts at the solution.
    Matrix a = jacobian(w);
    Eigen::ColPivHouseholderQR<Matrix> qr(a.transpose());
    qr.setThreshold(kInitialRankTolerance);
    Vector c = qr.solve(unit(s.variable));
    double big = c.cwiseAbs().maxCoeff();
    for (std::size_t i = 0; i < rows; ++i) {
      if (!(std::abs(c(ei(i))) > 1e-8 * big)) continue;
      if (i < sys.m) {
        out.conflict_equations.push_back(static_cast<int>(i));
      } else {
        std::size_t p = i - sys.m;
        // The start imposed as pin p (pins from starts come first, in `imposed` order).
        if (p < out.imposed.size()) out.conflict_starts.push_back(out.imposed[p]);
      }
    }
    break;
  }
  return out;
}

}  // namespace hcc::solver
