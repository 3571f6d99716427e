#include "solver/newton.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Dense>

namespace hcc::solver {
namespace {

std::size_t idx(int i) { return static_cast<std::size_t>(i); }

double norm2(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}

// Position of the largest |f_i|, or of the first non-finite entry.
int worst(const std::vector<double>& f, double* max_abs) {
  int w = -1;
  double m = -1.0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (!std::isfinite(f[i])) {
      *max_abs = f[i];
      return static_cast<int>(i);
    }
    if (std::fabs(f[i]) > m) {
      m = std::fabs(f[i]);
      w = static_cast<int>(i);
    }
  }
  *max_abs = w < 0 ? 0.0 : m;
  return w;
}

}  // namespace

std::string_view to_string(NewtonFailure f) {
  switch (f) {
    case NewtonFailure::kNone:
      return "converged";
    case NewtonFailure::kSingularJacobian:
      return "singular Jacobian";
    case NewtonFailure::kNoConvergence:
      return "no convergence";
    case NewtonFailure::kLineSearch:
      return "line search failed";
    case NewtonFailure::kNonFinite:
      return "non-finite value";
  }
  return "?";
}

std::string NewtonResult::message() const {
  std::string s = fmt::format("{} after {} iterations", to_string(failure), iterations);
  if (worst_residual >= 0) {
    s += fmt::format(" (largest residual |F[{}]| = {:g})", worst_residual, std::fabs(max_residual));
  }
  return s;
}

NewtonBlock::NewtonBlock(ExprPool& pool, std::span<const ExprId> equations,
                         std::span<const int> unknowns, const NewtonOptions& options)
    : options_(options), unknowns_(unknowns.begin(), unknowns.end()) {
  if (equations.size() != unknowns.size()) {
    throw std::invalid_argument(fmt::format("NewtonBlock: {} equations for {} unknowns",
                                            equations.size(), unknowns.size()));
  }
  residual_ = Tape::compile(pool, equations);
  jacobian_ = JacobianTape::compile(pool, equations, unknowns, /*with_derivatives=*/false);
  const std::size_t n = unknowns.size();
  f_.assign(n, 0.0);
  f_trial_.assign(n, 0.0);
  x_.assign(n, 0.0);
  dx_.assign(n, 0.0);
  jac_values_.assign(jacobian_.nnz(), 0.0);
  dense_.assign(n * n, 0.0);
}

bool NewtonBlock::eval_residual(double* y, const double* yp, const double* params, double t,
                                std::vector<double>& f) {
  residual_.evaluate(y, yp, params, t, f.data());
  for (double v : f) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

NewtonResult NewtonBlock::solve(double* y, const double* yp, const double* params, double t) {
  const std::size_t n = unknowns_.size();
  NewtonResult r;
  if (n == 0) return r;
  for (std::size_t i = 0; i < n; ++i) x_[i] = y[unknowns_[i]];
  auto set_y = [&](double lambda) {
    for (std::size_t i = 0; i < n; ++i) y[unknowns_[i]] = x_[i] + lambda * dx_[i];
  };
  auto fail = [&](NewtonFailure why, const std::vector<double>& f) {
    r.failure = why;
    r.worst_residual = worst(f, &r.max_residual);
    return r;
  };

  if (!eval_residual(y, yp, params, t, f_)) return fail(NewtonFailure::kNonFinite, f_);
  double fnorm = norm2(f_);
  for (r.iterations = 0; r.iterations < options_.max_iterations; ++r.iterations) {
    r.worst_residual = worst(f_, &r.max_residual);
    if (r.max_residual <= options_.ftol) return r;

    jacobian_.evaluate(y, yp, params, t, 0.0, jac_values_.data());
    std::fill(dense_.begin(), dense_.end(), 0.0);
    auto rows = jacobian_.entry_rows();
    auto cols = jacobian_.entry_cols();
    for (std::size_t k = 0; k < jac_values_.size(); ++k) {
      if (!std::isfinite(jac_values_[k])) return fail(NewtonFailure::kNonFinite, f_);
      dense_[idx(cols[k]) * n + idx(rows[k])] = jac_values_[k];
    }
    const auto nn = static_cast<Eigen::Index>(n);
    Eigen::Map<const Eigen::MatrixXd> jac(dense_.data(), nn, nn);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(jac);
    if (!lu.isInvertible()) return fail(NewtonFailure::kSingularJacobian, f_);
    Eigen::Map<const Eigen::VectorXd> fv(f_.data(), nn);
    Eigen::Map<Eigen::VectorXd>(dx_.data(), nn) = -lu.solve(fv);

    bool small_step = true;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(dx_[i])) return fail(NewtonFailure::kNonFinite, f_);
      small_step =
          small_step && std::fabs(dx_[i]) <= options_.rtol * std::fabs(x_[i]) + options_.atol;
    }

    // Backtracking: accept the first step length with sufficient decrease of ||F||.
    double lambda = 1.0;
    bool accepted = false;
    for (int h = 0; h <= options_.max_halvings; ++h, lambda *= 0.5) {
      set_y(lambda);
      if (!eval_residual(y, yp, params, t, f_trial_)) continue;
      double trial = norm2(f_trial_);
      if (trial <= (1.0 - 1e-4 * lambda) * fnorm || (small_step && lambda == 1.0)) {
        accepted = true;
        fnorm = trial;
        break;
      }
    }
    if (!accepted) {
      set_y(0.0);
      return fail(NewtonFailure::kLineSearch, f_);
    }
    for (std::size_t i = 0; i < n; ++i) x_[i] += lambda * dx_[i];
    f_.swap(f_trial_);
    if (small_step && lambda == 1.0) {
      ++r.iterations;
      r.worst_residual = worst(f_, &r.max_residual);
      return r;
    }
  }
  return fail(NewtonFailure::kNoConvergence, f_);
}

}  // namespace hcc::solver
