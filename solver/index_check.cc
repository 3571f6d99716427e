#include "solver/index_check.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "solver/structure.h"

namespace hcc::solver {

IndexReport check_structural_index(std::size_t num_unknowns, std::span<const std::vector<int>> vars,
                                   std::span<const std::vector<int>> ders,
                                   std::vector<bool> differential) {
  if (vars.size() != ders.size()) {
    throw std::invalid_argument("check_structural_index: incidence sizes differ");
  }
  auto in_range = [num_unknowns](int i) {
    if (i < 0 || static_cast<std::size_t>(i) >= num_unknowns) {
      throw std::invalid_argument(
          fmt::format("check_structural_index: unknown {} of {}", i, num_unknowns));
    }
    return static_cast<std::size_t>(i);
  };
  if (differential.empty()) {
    differential.assign(num_unknowns, false);
    for (const auto& row : ders) {
      for (int i : row) differential[in_range(i)] = true;
    }
  }
  if (differential.size() != num_unknowns) {
    throw std::invalid_argument("check_structural_index: differential flags of wrong size");
  }
  std::vector<std::vector<int>> inc(vars.size());
  for (std::size_t e = 0; e < vars.size(); ++e) {
    for (int i : ders[e]) {
      if (differential[in_range(i)]) inc[e].push_back(i);
    }
    for (int i : vars[e]) {
      if (!differential[in_range(i)]) inc[e].push_back(i);
    }
  }
  StructureResult s = analyze_structure(static_cast<int>(num_unknowns), inc);
  IndexReport report;
  if (s.well_determined()) return report;
  report.index_at_most_one = false;
  report.equations = s.overdetermined_equations;
  report.equations.insert(report.equations.end(), s.underdetermined_equations.begin(),
                          s.underdetermined_equations.end());
  std::sort(report.equations.begin(), report.equations.end());
  report.variables = s.overdetermined_variables;
  report.variables.insert(report.variables.end(), s.underdetermined_variables.begin(),
                          s.underdetermined_variables.end());
  std::sort(report.variables.begin(), report.variables.end());
  std::string detail;
  if (!s.overdetermined_equations.empty()) {
    detail = fmt::format("equations {} determine no derivative or algebraic unknown of their own",
                         fmt::join(s.overdetermined_equations, ", "));
  }
  if (!s.underdetermined_variables.empty()) {
    if (!detail.empty()) detail += "; ";
    detail += fmt::format("unknowns {} are not determined by any equation at index 1",
                          fmt::join(s.underdetermined_variables, ", "));
  }
  report.message = fmt::format(
      "the DAE has structural index > 1 (or is structurally singular): {}; index reduction is "
      "not supported yet (differentiate the constraint by hand until it determines the algebraic "
      "unknowns, e.g. a position constraint at acceleration level)",
      detail);
  return report;
}

IndexReport check_structural_index(const ExprPool& pool, std::span<const ExprId> residuals,
                                   std::vector<bool> differential) {
  std::vector<std::vector<int>> vars, ders;
  std::size_t n = residuals.size();
  for (ExprId r : residuals) {
    Incidence inc = incidence(pool, r);
    vars.push_back(inc.vars);
    ders.push_back(inc.ders);
  }
  return check_structural_index(n, vars, ders, std::move(differential));
}

}  // namespace hcc::solver
