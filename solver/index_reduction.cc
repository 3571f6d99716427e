#include "solver/index_reduction.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <Eigen/Dense>

#include "solver/derivative.h"

namespace hcc::solver {
namespace {

std::size_t idx(int i) { return static_cast<std::size_t>(i); }

using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

ExprId rep(ExprPool& pool, Location loc) {
  return loc.derivative ? pool.der(loc.slot) : pool.var(loc.slot);
}

void check_size(std::size_t got, std::size_t want, const char* what) {
  if (got < want) {
    throw std::invalid_argument(
        fmt::format("index reduction: {} has {} entries, needs {}", what, got, want));
  }
}

}  // namespace

std::vector<int> DummySelection::all() const {
  std::vector<int> out;
  for (const auto& l : levels) out.insert(out.end(), l.begin(), l.end());
  std::sort(out.begin(), out.end());
  return out;
}

IndexReduction::IndexReduction(ExprPool& pool, const DaeInput& input) : pool_(pool), input_(input) {
  const std::size_t n = input.num_slots;
  if (input_.derivative_of.empty()) input_.derivative_of.assign(n, -1);
  if (input_.derivative_of.size() != n) {
    throw std::invalid_argument("index reduction: derivative_of must be empty or one per slot");
  }
  // Each slot as (base slot, order), following the chains.
  variables_.resize(n);
  base_.assign(n, -1);
  for (std::size_t s = 0; s < n; ++s) {
    int b = static_cast<int>(s);
    int order = 0;
    while (input_.derivative_of[idx(b)] >= 0) {
      b = input_.derivative_of[idx(b)];
      if (idx(b) >= n || ++order > static_cast<int>(n)) {
        throw std::invalid_argument(fmt::format(
            "index reduction: slot {}'s derivative chain is out of range or a cycle", s));
      }
    }
    variables_[s] = VarRef{b, order};
    if (order == 0) {
      base_[s] = static_cast<int>(base_slot_.size());
      base_slot_.push_back(static_cast<int>(s));
    }
  }
  const std::size_t nb = base_slot_.size();
  var_of_.assign(nb, {});
  for (std::size_t s = 0; s < n; ++s) {
    auto& chain = var_of_[idx(base_[idx(variables_[s].unknown)])];
    std::size_t k = idx(variables_[s].order);
    if (chain.size() <= k) chain.resize(k + 1, -1);
    if (chain[k] >= 0) {
      throw std::invalid_argument(
          fmt::format("index reduction: slots {} and {} are both derivative {} of slot {}",
                      chain[k], s, k, variables_[s].unknown));
    }
    chain[k] = static_cast<int>(s);
  }

  // Incidence in (base, order) and Pantelides.
  std::vector<std::vector<VarRef>> inc;
  for (ExprId r : input_.residuals) {
    Incidence i = incidence(pool_, r);
    std::vector<VarRef> row;
    for (int s : i.vars) {
      check_size(n, idx(s) + 1, "num_slots");
      row.push_back(VarRef{base_[idx(variables_[idx(s)].unknown)], variables_[idx(s)].order});
    }
    for (int s : i.ders) {
      check_size(n, idx(s) + 1, "num_slots");
      row.push_back(VarRef{base_[idx(variables_[idx(s)].unknown)], variables_[idx(s)].order + 1});
    }
    inc.push_back(std::move(row));
  }
  try {
    structure_ = pantelides(nb, inc);
  } catch (const IndexReductionError& e) {
    // Pantelides numbers the unknowns compactly; the caller knows them as input slots.
    std::vector<int> slots;
    for (int b : e.unknowns()) slots.push_back(base_slot_[idx(b)]);
    throw IndexReductionError(e.what(), e.equations(), std::move(slots));
  }
  // Pantelides speaks of compact base indices; the rest of the interface of input slots.
  for (VarRef& v : structure_.matched_variable) v.unknown = base_slot_[idx(v.unknown)];

  // Working variables: the input slots, then every further order the reduced system reads.
  for (std::size_t b = 0; b < nb; ++b) {
    auto& chain = var_of_[b];
    std::size_t c = idx(structure_.variable_order[b]);
    if (chain.size() < c + 1) chain.resize(c + 1, -1);
    for (std::size_t k = 0; k <= c; ++k) {
      if (chain[k] >= 0) continue;
      chain[k] = static_cast<int>(variables_.size());
      variables_.push_back(VarRef{base_slot_[b], static_cast<int>(k)});
    }
  }
  auto next = [this](int w) {
    const VarRef v = variables_[idx(w)];
    const auto& chain = var_of_[idx(base_[idx(v.unknown)])];
    return idx(v.order) + 1 < chain.size() ? chain[idx(v.order) + 1] : -1;
  };

  // Working equations: the originals over working variables, then their derivatives.
  const std::size_t ne = input_.residuals.size();
  equation_of_.assign(ne, {});
  for (std::size_t e = 0; e < ne; ++e) {
    ExprId w = map_leaves(pool_, input_.residuals[e], [&](ExprId leaf) {
      const Node& nd = pool_.node(leaf);
      if (nd.op == Op::kVar) return leaf;  // working variable s is input slot s
      if (nd.op == Op::kDer) return pool_.var(next(nd.aux));
      return leaf;
    });
    equation_of_[e].push_back(static_cast<int>(working_.size()));
    working_.push_back(w);
    equation_refs_.push_back(ReducedEquation{static_cast<int>(e), 0, {}});
  }
  auto rate = [&](Slot s) {
    int w = s.kind == SlotKind::kVar ? next(s.index) : -1;
    if (w < 0) {
      throw std::logic_error(fmt::format(
          "index reduction: no derivative of working variable {} (Pantelides' orders are "
          "inconsistent with the equations)",
          s.index));
    }
    return pool_.var(w);
  };
  for (int k = 1; k <= structure_.max_differentiations(); ++k) {
    for (std::size_t e = 0; e < ne; ++e) {
      if (structure_.equation_differentiations[e] < k) continue;
      ExprId d = time_derivative(pool_, working_[idx(equation_of_[e].back())], rate);
      equation_of_[e].push_back(static_cast<int>(working_.size()));
      working_.push_back(d);
      equation_refs_.push_back(ReducedEquation{static_cast<int>(e), k, {}});
    }
  }

  // The levels of the dummy-derivative method and their Jacobians' nonzero partials.
  for (int j = 1; j <= structure_.max_differentiations(); ++j) {
    Level lv;
    for (std::size_t e = 0; e < ne; ++e) {
      int m = structure_.equation_differentiations[e];
      if (m >= j) lv.rows.push_back(equation_of_[e][idx(m - j + 1)]);
    }
    for (std::size_t b = 0; b < nb; ++b) {
      int k = structure_.variable_order[b] - j + 1;
      if (k >= 1) lv.candidates.push_back(var_of_[b][idx(k)]);
    }
    std::vector<ExprId> partials;
    for (std::size_t r = 0; r < lv.rows.size(); ++r) {
      Incidence i = incidence(pool_, working_[idx(lv.rows[r])]);
      for (std::size_t c = 0; c < lv.candidates.size(); ++c) {
        if (!std::binary_search(i.vars.begin(), i.vars.end(), lv.candidates[c])) continue;
        ExprId p = differentiate(pool_, working_[idx(lv.rows[r])], Slot::var(lv.candidates[c]));
        if (p == pool_.zero()) continue;
        lv.entry_row.push_back(static_cast<int>(r));
        lv.entry_col.push_back(static_cast<int>(c));
        partials.push_back(p);
      }
    }
    lv.tape = Tape::compile(pool_, partials);
    levels_.push_back(std::move(lv));
  }
}

int IndexReduction::variable(VarRef v) const {
  if (v.unknown < 0 || idx(v.unknown) >= base_.size() || base_[idx(v.unknown)] < 0) return -1;
  const auto& chain = var_of_[idx(base_[idx(v.unknown)])];
  return v.order >= 0 && idx(v.order) < chain.size() ? chain[idx(v.order)] : -1;
}

std::vector<double> IndexReduction::values_from_input(std::span<const double> y,
                                                      std::span<const double> yp) const {
  const std::size_t n = input_.num_slots;
  check_size(y.size(), n, "y");
  check_size(yp.size(), n, "yp");
  std::vector<double> values(variables_.size(), 0.0);
  for (std::size_t s = 0; s < n; ++s) {
    int w = variable(VarRef{variables_[s].unknown, variables_[s].order + 1});
    if (w >= static_cast<int>(n)) values[idx(w)] = yp[s];  // a slot's own value wins below
  }
  for (std::size_t s = 0; s < n; ++s) values[s] = y[s];
  return values;
}

std::vector<int> IndexReduction::candidates_at(std::size_t j,
                                               const DummySelection& selection) const {
  const Level& lv = levels_[j];
  if (j == 0) return lv.candidates;
  const auto& above = selection.levels[j - 1];
  std::vector<int> out;
  for (int c : lv.candidates) {
    const VarRef v = variables_[idx(c)];
    int up = variable(VarRef{v.unknown, v.order + 1});
    if (std::find(above.begin(), above.end(), up) != above.end()) out.push_back(c);
  }
  return out;
}

std::vector<double> IndexReduction::jacobian(const Level& lv, std::span<const int> cols,
                                             std::span<const double> values,
                                             std::span<const double> params, double t) const {
  check_size(values.size(), variables_.size(), "values");
  if (lv.tape.max_param_slot() >= 0)
    check_size(params.size(), idx(lv.tape.max_param_slot()) + 1, "params");
  std::vector<double> entries(lv.tape.num_outputs());
  lv.tape.evaluate(values.data(), nullptr, params.empty() ? nullptr : params.data(), t,
                   entries.data());
  std::vector<int> col_of(lv.candidates.size(), -1);
  for (std::size_t c = 0; c < cols.size(); ++c) {
    auto it = std::find(lv.candidates.begin(), lv.candidates.end(), cols[c]);
    if (it == lv.candidates.end()) {
      throw std::invalid_argument(fmt::format(
          "index reduction: working variable {} is no candidate of its level", cols[c]));
    }
    col_of[idx(static_cast<int>(it - lv.candidates.begin()))] = static_cast<int>(c);
  }
  std::vector<double> h(lv.rows.size() * cols.size(), 0.0);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    int c = col_of[idx(lv.entry_col[k])];
    if (c >= 0) h[idx(lv.entry_row[k]) * cols.size() + idx(c)] = entries[k];
  }
  return h;
}

DummySelection IndexReduction::select(std::span<const double> values,
                                      std::span<const double> params, double t) const {
  DummySelection sel;
  for (std::size_t j = 0; j < levels_.size(); ++j) {
    const Level& lv = levels_[j];
    std::vector<int> cols = candidates_at(j, sel);
    const Eigen::Index m = static_cast<Eigen::Index>(lv.rows.size());
    const Eigen::Index nc = static_cast<Eigen::Index>(cols.size());
    auto singular = [&](const char* why) {
      std::vector<int> eqs;
      for (int r : lv.rows) eqs.push_back(equation_refs_[idx(r)].original);
      std::sort(eqs.begin(), eqs.end());
      return IndexReductionError(
          fmt::format("index reduction at t = {}: the differentiated equations {} are {} in "
                      "their highest derivatives here, so no choice of states makes the system "
                      "index 1 at this point",
                      t, fmt::join(eqs, ", "), why),
          eqs, {});
    };
    if (nc < m) throw singular("structurally singular");
    std::vector<double> h = jacobian(lv, cols, values, params, t);
    Eigen::Map<const Matrix> hm(h.data(), m, nc);
    std::vector<int> chosen;
    if (nc == m) {
      if (Eigen::FullPivLU<Matrix>(hm).rank() < m) throw singular("singular");
      chosen = cols;
    } else {
      Eigen::ColPivHouseholderQR<Matrix> qr(hm);
      if (qr.rank() < m) throw singular("singular");
      for (Eigen::Index k = 0; k < m; ++k) {
        chosen.push_back(cols[idx(static_cast<int>(qr.colsPermutation().indices()[k]))]);
      }
      std::sort(chosen.begin(), chosen.end());
    }
    sel.levels.push_back(std::move(chosen));
  }
  return sel;
}

SelectionQuality IndexReduction::quality(const DummySelection& selection,
                                         std::span<const double> values,
                                         std::span<const double> params, double t) const {
  return measure(selection, values, params, t, true);
}

double IndexReduction::growth(const DummySelection& selection, std::span<const double> values,
                              std::span<const double> params, double t) const {
  return measure(selection, values, params, t, false).growth;
}

SelectionQuality IndexReduction::measure(const DummySelection& selection,
                                         std::span<const double> values,
                                         std::span<const double> params, double t,
                                         bool with_condition) const {
  if (selection.levels.size() != levels_.size()) {
    throw std::invalid_argument("index reduction: selection does not match the reduction");
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  SelectionQuality q;
  for (std::size_t j = 0; j < levels_.size(); ++j) {
    const Level& lv = levels_[j];
    std::vector<int> cols = candidates_at(j, selection);
    const auto& chosen = selection.levels[j];
    if (chosen.size() != lv.rows.size()) {
      throw std::invalid_argument("index reduction: selection does not match the reduction");
    }
    const Eigen::Index m = static_cast<Eigen::Index>(lv.rows.size());
    std::vector<double> h = jacobian(lv, cols, values, params, t);
    std::vector<double> mh = jacobian(lv, chosen, values, params, t);
    Eigen::Map<const Matrix> hm(h.data(), m, static_cast<Eigen::Index>(cols.size()));
    Eigen::Map<const Matrix> mm(mh.data(), m, static_cast<Eigen::Index>(chosen.size()));
    Eigen::FullPivLU<Matrix> lu(mm);
    double cond = 1.0;
    if (with_condition) {
      Eigen::JacobiSVD<Matrix> svd(mm);
      const auto& sv = svd.singularValues();
      double smin = sv.size() ? sv(sv.size() - 1) : 0.0;
      cond = smin > 0.0 ? sv(0) / smin : kInf;
    }
    if (!(cond < kInf) || !lu.isInvertible()) {
      q.growth = q.condition = kInf;
      return q;
    }
    q.condition = std::max(q.condition, cond);
    Matrix x = lu.solve(Matrix(hm));
    q.growth = std::max(q.growth, x.cwiseAbs().maxCoeff());
  }
  return q;
}

bool IndexReduction::should_reselect(const DummySelection& selection,
                                     std::span<const double> values, std::span<const double> params,
                                     double t) const {
  SelectionQuality now = quality(selection, values, params, t);
  if (now.growth <= kReselectGrowth) return false;
  DummySelection fresh = select(values, params, t);
  if (fresh == selection) return false;
  return now.growth > kReselectGrowth * std::max(1.0, quality(fresh, values, params, t).growth);
}

ReducedDae IndexReduction::build(const DummySelection& selection) const {
  if (selection.levels.size() != levels_.size()) {
    throw std::invalid_argument("index reduction: selection does not match the reduction");
  }
  const std::size_t n = input_.num_slots;
  ReducedDae r;
  std::vector<bool> dummy(variables_.size(), false);
  for (int w : selection.all()) dummy[idx(w)] = true;
  r.location.assign(variables_.size(), Location{});
  for (std::size_t s = 0; s < n; ++s) {
    r.location[s] = Location{static_cast<int>(s), false};
    r.slot_variable.push_back(variables_[s]);
    r.slot_working.push_back(static_cast<int>(s));
  }
  std::vector<ExprId> links;
  std::vector<ReducedEquation> link_refs;
  for (std::size_t b = 0; b < var_of_.size(); ++b) {
    const auto& chain = var_of_[b];
    const int c = static_cast<int>(chain.size()) - 1;
    int d = c + 1;  // lowest dummy order
    for (int k = 1; k <= c; ++k) {
      if (dummy[idx(chain[idx(k)])]) {
        d = k;
        break;
      }
    }
    for (int k = d; k <= c; ++k) {
      if (!dummy[idx(chain[idx(k)])]) {
        throw std::logic_error("index reduction: dummies of an unknown are not its top orders");
      }
    }
    for (int k = 0; k <= c; ++k) {
      int w = chain[idx(k)];
      if (idx(w) < n) continue;  // an input slot keeps its Var slot
      if (k == c && k >= 1 && k < d) {
        r.location[idx(w)] = Location{r.location[idx(chain[idx(k - 1)])].slot, true};
      } else {
        r.location[idx(w)] = Location{static_cast<int>(r.slot_variable.size()), false};
        r.slot_variable.push_back(variables_[idx(w)]);
        r.slot_working.push_back(w);
      }
    }
    for (int k = 0; k + 1 < d && k < c; ++k) {
      Location up = r.location[idx(chain[idx(k + 1)])];
      if (up.derivative) continue;
      links.push_back(
          pool_.sub(pool_.der(r.location[idx(chain[idx(k)])].slot), pool_.var(up.slot)));
      link_refs.push_back(ReducedEquation{-1, 0, variables_[idx(chain[idx(k + 1)])]});
    }
  }

  if (!reduced()) {
    r.system.residuals = input_.residuals;
  } else {
    for (ExprId e : working_) {
      r.system.residuals.push_back(map_leaves(pool_, e, [&](ExprId leaf) {
        const Node& nd = pool_.node(leaf);
        return nd.op == Op::kVar ? rep(pool_, r.location[idx(nd.aux)]) : leaf;
      }));
    }
  }
  r.equations = equation_refs_;
  r.system.residuals.insert(r.system.residuals.end(), links.begin(), links.end());
  r.equations.insert(r.equations.end(), link_refs.begin(), link_refs.end());
  if (r.system.residuals.size() != r.slot_variable.size()) {
    throw std::logic_error(fmt::format("index reduction: {} residuals for {} slots",
                                       r.system.residuals.size(), r.slot_variable.size()));
  }

  r.system.differential.assign(r.slot_variable.size(), false);
  for (ExprId e : r.system.residuals) {
    for (int s : incidence(pool_, e).ders) r.system.differential[idx(s)] = true;
  }
  for (std::size_t s = 0; s < r.slot_variable.size(); ++s) {
    if (r.system.differential[s]) r.states.push_back(r.slot_variable[s]);
  }
  for (int w : selection.all()) r.dummies.push_back(variables_[idx(w)]);
  r.input_variable.resize(n);
  for (std::size_t s = 0; s < n; ++s) r.input_variable[s] = static_cast<int>(s);
  r.next_variable.assign(variables_.size(), -1);
  for (std::size_t w = 0; w < variables_.size(); ++w) {
    r.next_variable[w] = variable(VarRef{variables_[w].unknown, variables_[w].order + 1});
  }
  return r;
}

void ReducedDae::to_point(std::span<const double> values, std::span<double> y,
                          std::span<double> yp) const {
  check_size(values.size(), location.size(), "values");
  check_size(y.size(), size(), "y");
  check_size(yp.size(), size(), "yp");
  for (std::size_t s = 0; s < size(); ++s) {
    int up = next_variable[idx(slot_working[s])];
    yp[s] = up >= 0 ? values[idx(up)] : 0.0;
  }
  for (std::size_t w = 0; w < location.size(); ++w) {
    (location[w].derivative ? yp : y)[idx(location[w].slot)] = values[w];
  }
}

void ReducedDae::from_point(std::span<const double> y, std::span<const double> yp,
                            std::span<double> values) const {
  check_size(values.size(), location.size(), "values");
  check_size(y.size(), size(), "y");
  check_size(yp.size(), size(), "yp");
  for (std::size_t w = 0; w < location.size(); ++w) {
    values[w] = (location[w].derivative ? yp : y)[idx(location[w].slot)];
  }
}

ExprId ReducedDae::rewrite(ExprPool& pool, ExprId input_expr) const {
  return map_leaves(pool, input_expr, [&](ExprId leaf) {
    const Node& nd = pool.node(leaf);
    if (nd.op == Op::kTime) return leaf;
    if (nd.aux < 0 || idx(nd.aux) >= input_variable.size()) {
      throw std::invalid_argument(
          fmt::format("ReducedDae::rewrite: slot {} is not an input slot", nd.aux));
    }
    int w = input_variable[idx(nd.aux)];
    if (nd.op == Op::kDer) {
      w = next_variable[idx(w)];
      if (w < 0) {
        throw std::invalid_argument(fmt::format(
            "ReducedDae::rewrite: the reduced system has no derivative of slot {}", nd.aux));
      }
    }
    return rep(pool, location[idx(w)]);
  });
}

}  // namespace hcc::solver
