#include "solver/point_solver.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "solver/derivative.h"

namespace hcc::solver {

// One prepared block: either an explicit assignment (tape outputs F, dF/dx) or Newton.
struct PointSolver::Step {
  std::vector<int> equations;
  std::vector<int> slots;
  bool explicit_linear = false;
  Tape linear;  // outputs {F, dF/dx}
  std::unique_ptr<NewtonBlock> newton;
};

PointSolver::PointSolver(ExprPool& pool, std::vector<ExprId> equations, std::vector<int> unknowns,
                         const NewtonOptions& options)
    : unknowns_(std::move(unknowns)) {
  std::unordered_map<int, int> local;
  for (std::size_t j = 0; j < unknowns_.size(); ++j) {
    if (!local.emplace(unknowns_[j], static_cast<int>(j)).second) {
      throw std::invalid_argument(fmt::format("PointSolver: unknown y[{}] twice", unknowns_[j]));
    }
  }
  std::vector<std::vector<int>> inc(equations.size());
  for (std::size_t e = 0; e < equations.size(); ++e) {
    for (int v : incidence(pool, equations[e]).vars) {
      auto it = local.find(v);
      if (it != local.end()) inc[e].push_back(it->second);
    }
  }
  structure_ = analyze_structure(static_cast<int>(unknowns_.size()), inc);
  if (!structure_.well_determined()) {
    auto slots = [this](const std::vector<int>& vars) {
      std::vector<std::string> s;
      for (int v : vars) s.push_back(fmt::format("y[{}]", unknowns_[static_cast<std::size_t>(v)]));
      return s;
    };
    std::string msg;
    if (!structure_.overdetermined_equations.empty()) {
      msg = fmt::format("over-determined: equations {} for unknowns {{{}}}",
                        fmt::join(structure_.overdetermined_equations, ", "),
                        fmt::join(slots(structure_.overdetermined_variables), ", "));
    }
    if (!structure_.underdetermined_variables.empty()) {
      if (!msg.empty()) msg += "; ";
      msg += fmt::format("under-determined: unknowns {{{}}} with equations {}",
                         fmt::join(slots(structure_.underdetermined_variables), ", "),
                         fmt::join(structure_.underdetermined_equations, ", "));
    }
    throw StructureError(msg, structure_);
  }

  for (const Block& b : structure_.blocks) {
    auto step = std::make_unique<Step>();
    step->equations = b.equations;
    std::vector<ExprId> eqs;
    for (std::size_t k = 0; k < b.size(); ++k) {
      step->slots.push_back(unknowns_[static_cast<std::size_t>(b.variables[k])]);
      eqs.push_back(equations[static_cast<std::size_t>(b.equations[k])]);
    }
    if (b.size() == 1) {
      ExprId d = differentiate(pool, eqs[0], Slot::var(step->slots[0]));
      const std::vector<int> dvars = incidence(pool, d).vars;
      if (!std::binary_search(dvars.begin(), dvars.end(), step->slots[0])) {
        step->explicit_linear = true;
        std::vector<ExprId> outs{eqs[0], d};
        step->linear = Tape::compile(pool, outs);
      }
    }
    if (!step->explicit_linear) {
      step->newton = std::make_unique<NewtonBlock>(pool, eqs, step->slots, options);
    }
    steps_.push_back(std::move(step));
  }
}

PointSolver::~PointSolver() = default;
PointSolver::PointSolver(PointSolver&&) noexcept = default;
PointSolver& PointSolver::operator=(PointSolver&&) noexcept = default;

std::size_t PointSolver::num_blocks() const { return steps_.size(); }
bool PointSolver::is_explicit(std::size_t b) const { return steps_.at(b)->explicit_linear; }

PointSolveResult PointSolver::solve(double* y, const double* yp, const double* params, double t) {
  PointSolveResult result;
  for (std::size_t b = 0; b < steps_.size(); ++b) {
    Step& s = *steps_[b];
    NewtonResult nr;
    if (s.explicit_linear) {
      // F = a x + c: evaluate at x = 0 so a garbage initial value cannot leak in.
      const int slot = s.slots[0];
      y[slot] = 0.0;
      double out[2];
      s.linear.evaluate(y, yp, params, t, out);
      nr.iterations = 1;
      if (!std::isfinite(out[0]) || !std::isfinite(out[1])) {
        nr.failure = NewtonFailure::kNonFinite;
      } else if (out[1] == 0.0) {
        nr.failure = NewtonFailure::kSingularJacobian;
      } else {
        y[slot] = -out[0] / out[1];
        if (!std::isfinite(y[slot])) nr.failure = NewtonFailure::kNonFinite;
      }
      if (!nr.ok()) {
        nr.worst_residual = 0;
        nr.max_residual = out[0];
      }
    } else {
      nr = s.newton->solve(y, yp, params, t);
    }
    if (!nr.ok()) {
      result.failed_block = static_cast<int>(b);
      result.equations = s.equations;
      result.unknowns = s.slots;
      result.newton = nr;
      return result;
    }
  }
  return result;
}

std::string PointSolveResult::message() const {
  if (ok()) return "ok";
  std::vector<std::string> names;
  for (int u : unknowns) names.push_back(fmt::format("y[{}]", u));
  std::string s = fmt::format("block {} (equations {}; unknowns {}): {}", failed_block,
                              fmt::join(equations, ", "), fmt::join(names, ", "), newton.message());
  if (newton.worst_residual >= 0 &&
      static_cast<std::size_t>(newton.worst_residual) < equations.size()) {
    s += fmt::format(", worst equation {}",
                     equations[static_cast<std::size_t>(newton.worst_residual)]);
  }
  return s;
}

}  // namespace hcc::solver
