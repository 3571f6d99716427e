// Initial values: what the creation instant fixed, what became of the guesses, and the
// consistent initial point of an index-reduced first mode (docs/semantics.md, "Initial
// values"), solved by solver/initialization.h.
#include <fmt/ranges.h>

#include "runtime/engine_impl.h"
#include "solver/initialization.h"

namespace hcc::runtime {

void Engine::Impl::note_initial_values() {
  const size_t n = nvars();
  initial_fixed.assign(n, 0);
  initial_fixed_at.assign(n, {});
  // An equation of the creation instant on one variable alone fixes it (a declared initial
  // value, or a tell `x' = 2`); an equation with others relates them and fixes none.
  for (const auto& q : eqs) {
    solver::ExprId r;
    try {
      r = q.init_var >= 0
              ? point_pool.sub(point_pool.var(q.init_var), lower_point(*q.expr, *q.env))
              : point_pool.sub(lower_point(*q.expr->a, *q.env), lower_point(*q.expr->b, *q.env));
    } catch (const std::exception&) {
      continue;  // not lowered here: it fixes nothing the initial point needs to know
    }
    auto vars = solver::incidence(point_pool, r).vars;
    if (vars.size() != 1 || static_cast<size_t>(vars[0]) >= n) continue;
    auto v = static_cast<size_t>(vars[0]);
    if (!initial_fixed[v]) initial_fixed_at[v] = q.range;
    initial_fixed[v] = 1;
  }
  // A fixed value of an algebraic variable that another equation overrode (it gave way,
  // docs/semantics.md): it was only Newton's start.
  for (const auto& init : model.inits) {
    const Variable& v = model.vars[static_cast<size_t>(init.var)];
    if (v.type != lang::TypeKind::kReal || v.has_derivative || v.derivative_of >= 0) continue;
    double declared = 0.0;
    try {
      auto c = ctx();
      declared = eval(*init.value, *init.env, c);
    } catch (const RunError&) {
      continue;
    }
    // (Not for a rounding error of Newton's: the value agreed.)
    if (std::abs(declared - v.value) > 1e-12 * (1.0 + std::abs(declared)))
      stats.initial_values.push_back(
          fmt::format("initial value: {} = {} from the equations; its declared value {} gave "
                      "way (it started Newton)",
                      v.path, v.value, declared));
  }
  for (size_t i = 0; i < n && i < start_values.size(); ++i) {
    const Variable& v = model.vars[i];
    if (!v.guess) continue;
    if (v.value != start_values[i]) {
      stats.initial_values.push_back(
          fmt::format("initial value: {} = {} solved from the equations (guess {})", v.path,
                      v.value, start_values[i]));
    } else {
      stats.initial_values.push_back(fmt::format(
          "initial value: {} = {}, its guess (no equation of the creation instant moved it)",
          v.path, v.value));
    }
  }
}

void Engine::Impl::initial_point(const ModeParts& parts, Mode& mode, const std::vector<double>& p,
                                 std::vector<double>& y, std::vector<double>& yp) {
  const auto& red = *mode.reduction;
  std::vector<double> values = reduced_values(mode);
  // Start values in priority order: the fixed ones (states and derivative variables fixed at
  // the creation instant), then guesses: declared ones, other states, algebraic variables.
  std::vector<solver::StartValue> starts;
  std::vector<int> start_var;  // model variable of each start
  for (int pass = 0; pass < 4; ++pass) {
    for (size_t k = 0; k < mode.inputs; ++k) {
      int v = mode.unknowns[k];
      int w = static_cast<int>(k);  // working variable k is input slot k
      if (v < 0) continue;
      const Variable& x = model.vars[static_cast<size_t>(v)];
      bool differential = x.has_derivative || x.derivative_of >= 0;
      bool fixed = differential && static_cast<size_t>(v) < initial_fixed.size() &&
                   initial_fixed[static_cast<size_t>(v)];
      int kind = fixed ? 0 : x.guess ? 1 : differential ? 2 : 3;
      if (kind != pass) continue;
      starts.push_back({w, values[static_cast<size_t>(w)], fixed});
      start_var.push_back(v);
    }
  }
  auto path = [&](int k) {
    return model.vars[static_cast<size_t>(start_var[static_cast<size_t>(k)])].path;
  };
  auto names = [&](const std::vector<int>& ks) {
    std::vector<std::string> s;
    for (int k : ks) s.push_back(path(k));
    return fmt::format("{}", fmt::join(s, ", "));
  };
  solver::InitialPoint ip;
  try {
    ip = solver::solve_initial_point(*mode.pool, red.working_residuals(), values.size(), starts,
                                     values, p, t);
  } catch (const solver::InitialPointError& e) {
    // Not a conflict of fixed values (those are found after a converged solve): the start
    // point stays as it is and IDACalcIC repairs it, as for any other interval.
    stats.initial_values.push_back(
        fmt::format("initial point at t = {}: the engine's Newton failed ({}); IDACalcIC "
                    "starts the reduced mode from the creation instant's values instead, "
                    "keeping its states",
                    t, e.what()));
    return;
  }
  auto equation_range = [&](int i) -> std::optional<lang::SourceRange> {
    int o = red.equations()[static_cast<size_t>(i)].original;
    if (o >= 0 && static_cast<size_t>(o) < parts.eqs.size())
      return parts.eqs[static_cast<size_t>(o)].range;
    return std::nullopt;
  };
  if (!ip.ok()) {
    const int v = start_var[static_cast<size_t>(ip.conflict)];
    const Variable& x = model.vars[static_cast<size_t>(v)];
    RunError err(
        initial_fixed_at[static_cast<size_t>(v)],
        fmt::format("at t = {}: the fixed initial values are inconsistent: {} = {} "
                    "here, but the equations and the fixed value{} of {} give {} = {} "
                    "(more fixed values than degrees of freedom ({}) must agree; "
                    "make one of them a guess: `var {} guess ...`)",
                    t, x.path, starts[static_cast<size_t>(ip.conflict)].value,
                    ip.conflict_starts.size() == 1 ? "" : "s", names(ip.conflict_starts), x.path,
                    ip.implied, ip.degrees_of_freedom, x.path.substr(x.path.rfind('.') + 1)));
    for (int k : ip.conflict_starts) {
      int u = start_var[static_cast<size_t>(k)];
      if (starts[static_cast<size_t>(k)].fixed)
        err.notes.push_back({initial_fixed_at[static_cast<size_t>(u)],
                             fmt::format("the fixed value of {} it conflicts with",
                                         model.vars[static_cast<size_t>(u)].path)});
    }
    std::set<int> seen;
    for (int i : ip.conflict_equations) {
      auto r = equation_range(i);
      int o = red.equations()[static_cast<size_t>(i)].original;
      if (r && seen.insert(o).second) err.notes.push_back({*r, "through this equation"});
    }
    throw err;
  }
  std::vector<int> fixed;
  for (size_t k = 0; k < starts.size(); ++k)
    if (starts[k].fixed) fixed.push_back(static_cast<int>(k));
  std::string text = fmt::format(
      "initial point at t = {} (index-reduced mode; the engine's Newton over the reduced "
      "equations): {} degree{} of freedom, {} fixed value{} {{{}}}",
      t, ip.degrees_of_freedom, ip.degrees_of_freedom == 1 ? "" : "s", fixed.size(),
      fixed.size() == 1 ? "" : "s", names(fixed));
  if (!ip.redundant.empty())
    text += fmt::format("; over-specified and consistent: {{{}}} follow from the others",
                        names(ip.redundant));
  if (!ip.guesses_used.empty())
    text += fmt::format(
        "; under-specified: {{{}}} fixed at their guess or start value (no "
        "fixed value determines them)",
        names(ip.guesses_used));
  std::vector<int> solved;
  for (size_t k = 0; k < starts.size(); ++k) {
    if (!starts[k].fixed &&
        std::find(ip.imposed.begin(), ip.imposed.end(), static_cast<int>(k)) == ip.imposed.end())
      solved.push_back(static_cast<int>(k));
  }
  if (!solved.empty()) text += fmt::format("; solved from the equations: {{{}}}", names(solved));
  stats.initial_values.push_back(text);
  values = ip.values;
  y.assign(mode.reduced.size(), 0.0);
  yp.assign(mode.reduced.size(), 0.0);
  mode.reduced.to_point(values, y, yp);
}

}  // namespace hcc::runtime
