// Solving an instant's equations: lowering to the point pool, the real equations in BLT
// order (structure errors naming the equations), and the bool tells, to a fixed point.
#include <algorithm>
#include <functional>
#include <limits>
#include <unordered_map>

#include "runtime/engine_impl.h"
#include "solver/domain_error.h"

namespace hcc::runtime {

namespace {

// The largest magnitude of the variables whose rates (x') an expression reads, or -1 when
// it reads none: the atoms whose values at a root come from IDA's interpolated derivative,
// accurate to x's error over the step (kRootRefreshFactor).
double rated_magnitude(const Expr& e, const Env& env, EvalContext& c) {
  double m = -1.0;
  if (e.kind == ExprKind::kDerivative) {
    try {
      m = std::abs(eval(*e.a, env, c));
    } catch (const RunError&) {
      m = 0.0;
    }
  }
  for (const auto* x : {e.a.get(), e.b.get(), e.c.get()}) {
    if (x) m = std::max(m, rated_magnitude(*x, env, c));
  }
  for (const auto& arg : e.args) m = std::max(m, rated_magnitude(*arg.value, env, c));
  return m;
}

// The structure of `res` in the unknowns `unk` (slots of the point pool): the analysis a
// PointSolver makes, done first so that the held-variable policy works on its result.
template <class Vars>
solver::StructureResult structure_of(Vars&& vars, const std::vector<solver::ExprId>& res,
                                     const std::vector<int>& unk) {
  std::unordered_map<int, int> local;
  for (size_t j = 0; j < unk.size(); ++j) local.emplace(unk[j], static_cast<int>(j));
  std::vector<std::vector<int>> inc(res.size());
  for (size_t e = 0; e < res.size(); ++e) {
    for (int v : vars(res[e])) {
      auto it = local.find(v);
      if (it != local.end()) inc[e].push_back(it->second);
    }
  }
  return solver::analyze_structure(static_cast<int>(unk.size()), inc);
}

}  // namespace

Engine::Impl::PointPlan* Engine::Impl::point_plan(const std::vector<solver::ExprId>& res,
                                                  const std::vector<int>& unk,
                                                  solver::StructureResult* parts) {
  std::vector<int> key = point_key(res, unk);
  if (auto it = point_plans.find(key); it != point_plans.end()) {
    it->second.last_used = ++point_uses;
    return &it->second;
  }
  // Position of each unknown's slot in unk (-1: not an unknown), in a scratch array kept
  // between calls and reset on the way out, so a call costs what its system costs.
  size_t max_slot = 0;
  for (int v : unk) max_slot = std::max(max_slot, static_cast<size_t>(v) + 1);
  if (slot_position.size() < max_slot) slot_position.resize(max_slot, -1);
  for (size_t j = 0; j < unk.size(); ++j)
    slot_position[static_cast<size_t>(unk[j])] = static_cast<int>(j);
  auto position_of = [&](int v) {
    return static_cast<size_t>(v) < slot_position.size() ? slot_position[static_cast<size_t>(v)]
                                                         : -1;
  };
  struct ResetPositions {
    std::vector<int>& pos;
    const std::vector<int>& unk;
    ~ResetPositions() {
      for (int v : unk) pos[static_cast<size_t>(v)] = -1;
    }
  } reset{slot_position, unk};
  // The components: equations joined by the unknowns they share (union-find over the
  // equations; an unknown links every equation that mentions it to the first one).
  DisjointSets sets;
  auto find = [&](int e) { return sets.find(e); };
  std::vector<int> first_eq(unk.size(), -1);
  for (size_t e = 0; e < res.size(); ++e) {
    for (int v : point_vars(res[e])) {
      int j = position_of(v);
      if (j < 0) continue;
      int& f = first_eq[static_cast<size_t>(j)];
      if (f < 0) {
        f = static_cast<int>(e);
        continue;
      }
      sets.unite(f, static_cast<int>(e));
    }
  }
  // Components in the order of their first equation; equations and unknowns keep their
  // order within each.
  struct Comp {
    std::vector<int> eqs;
    std::vector<int> unk;  // slots
  };
  std::vector<Comp> comps;
  std::vector<int> comp_of(res.size(), -1);  // by root
  for (size_t e = 0; e < res.size(); ++e) {
    int r = find(static_cast<int>(e));
    if (comp_of[static_cast<size_t>(r)] < 0) {
      comp_of[static_cast<size_t>(r)] = static_cast<int>(comps.size());
      comps.emplace_back();
    }
    comps[static_cast<size_t>(comp_of[static_cast<size_t>(r)])].eqs.push_back(static_cast<int>(e));
  }
  // The Dulmage-Mendelsohn parts of the whole system are the union of its components'
  // (alternating paths never leave a component), so they are collected component by
  // component, each analysed once and remembered (component_cache).
  solver::StructureResult whole;
  bool well_determined = true;
  for (size_t j = 0; j < unk.size(); ++j) {
    if (first_eq[j] < 0) {  // an unknown no equation mentions
      whole.underdetermined_variables.push_back(static_cast<int>(j));
      well_determined = false;
      continue;
    }
    comps[static_cast<size_t>(comp_of[static_cast<size_t>(find(first_eq[j]))])].unk.push_back(
        unk[j]);
  }
  PointPlan plan;
  struct Missing {
    std::vector<int> key;
    size_t part;
    std::vector<solver::ExprId> residuals;  // renamed
  };
  std::vector<Missing> missing;
  std::vector<ComponentEntry*> entries(comps.size(), nullptr);
  for (size_t ci = 0; ci < comps.size(); ++ci) {
    auto& c = comps[ci];
    // Equations with no unknown (at t = 0, each state's initial value) are over-determined
    // as they are: no analysis to remember.
    if (c.unk.empty()) {
      well_determined = false;
      whole.overdetermined_equations.insert(whole.overdetermined_equations.end(), c.eqs.begin(),
                                            c.eqs.end());
      continue;
    }
    // A component is known by its residuals and unknowns (what it reads follows).
    std::vector<int> gkey;
    gkey.reserve(c.eqs.size() + 1 + c.unk.size());
    for (int e : c.eqs) gkey.push_back(res[static_cast<size_t>(e)].index);
    gkey.push_back(-1);
    gkey.insert(gkey.end(), c.unk.begin(), c.unk.end());
    auto found = component_cache.find(gkey);
    if (found == component_cache.end()) {
      found = component_cache.emplace(std::move(gkey), analyse_component(res, c.eqs, c.unk)).first;
    }
    ComponentEntry& entry = found->second;
    entry.last_used = ++point_uses;
    entries[ci] = &entry;
    if (!entry.well_determined) {
      well_determined = false;
      const auto& dm = entry.parts;
      for (int k : dm.overdetermined_equations)
        whole.overdetermined_equations.push_back(c.eqs[static_cast<size_t>(k)]);
      for (int k : dm.underdetermined_equations)
        whole.underdetermined_equations.push_back(c.eqs[static_cast<size_t>(k)]);
      for (int j : dm.overdetermined_variables)
        whole.overdetermined_variables.push_back(position_of(c.unk[static_cast<size_t>(j)]));
      for (int j : dm.underdetermined_variables)
        whole.underdetermined_variables.push_back(position_of(c.unk[static_cast<size_t>(j)]));
      continue;
    }
  }
  // The solvers, only for a plan to be made (the renaming is not needed before).
  for (size_t ci = 0; ci < comps.size() && well_determined; ++ci) {
    auto& c = comps[ci];
    ComponentEntry& entry = *entries[ci];
    if (entry.solver_key.empty()) rename_component(entry, res, c.eqs, c.unk);
    PointPlan::Part part;
    part.equations = c.eqs;
    part.slots = entry.slots;
    part.unknowns = c.unk.size();
    if (auto it = point_cache.find(entry.solver_key); it != point_cache.end()) {
      it->second.last_used = ++point_uses;
      part.solver = it->second.solver;
    } else {
      missing.push_back({entry.solver_key, plan.parts.size(), entry.renamed});
    }
    plan.parts.push_back(std::move(part));
  }
  if (!well_determined) {
    for (auto* v : {&whole.overdetermined_equations, &whole.overdetermined_variables,
                    &whole.underdetermined_equations, &whole.underdetermined_variables})
      std::sort(v->begin(), v->end());
    if (parts != nullptr) *parts = std::move(whole);
    evict_least_recent(
        component_cache, kMaxCachedComponents, [](const auto& e) { return e.second.last_used; },
        [](const auto&) {});
    return nullptr;
  }
  for (auto& [ckey, k, cres] : missing) {
    auto& part = plan.parts[k];
    // Two equal components of this instant (two wheels' equations) build one solver.
    if (auto it = point_cache.find(ckey); it != point_cache.end()) {
      part.solver = it->second.solver;
      continue;
    }
    std::vector<int> own(part.unknowns);
    for (size_t j = 0; j < own.size(); ++j) own[j] = static_cast<int>(j);
    part.solver = std::make_shared<solver::PointSolver>(point_pool, cres, own);
    ++stats.point_solvers_built;
    stats.point_solvers_evicted += evict_least_recent(
        point_cache, kMaxCachedPointSolvers, [](const auto& e) { return e.second.last_used; },
        [](const auto&) {});
    point_cache.emplace(std::move(ckey), CachedPointSolver{part.solver, ++point_uses});
  }
  stats.point_solvers_live_peak =
      std::max(stats.point_solvers_live_peak, static_cast<long>(point_cache.size()));
  // The plans hold their solvers too: bounded by the same number.
  evict_least_recent(
      point_plans, kMaxCachedPointSolvers, [](const auto& e) { return e.second.last_used; },
      [](const auto&) {});
  evict_least_recent(
      component_cache, kMaxCachedComponents, [](const auto& e) { return e.second.last_used; },
      [](const auto&) {});
  plan.last_used = ++point_uses;
  return &point_plans.emplace(std::move(key), std::move(plan)).first->second;
}

Engine::Impl::ComponentEntry Engine::Impl::analyse_component(const std::vector<solver::ExprId>& res,
                                                             const std::vector<int>& members,
                                                             const std::vector<int>& unk) {
  ComponentEntry entry;
  // One equation in one unknown (it mentions it: that is how it joined the component) is
  // well-determined: the common case (x_i' = v_i) needs no analysis.
  if (members.size() == 1 && unk.size() == 1) return entry;
  // The structure first, in the component's own positions (equation k of members, unknown
  // j of unk): an over- or under-determined component needs nothing more (at t = 0 every
  // state's initial value is one, twenty thousand of them for a 10,000-mass chain).
  std::vector<solver::ExprId> mine;
  mine.reserve(members.size());
  for (int e : members) mine.push_back(res[static_cast<size_t>(e)]);
  entry.parts = structure_of(
      [this](solver::ExprId r) -> const std::vector<int>& { return point_vars(r); }, mine, unk);
  entry.well_determined = entry.parts.well_determined();
  // Only the parts are needed: the matching and blocks are the solver's business.
  entry.parts.variable_of_equation.clear();
  entry.parts.equation_of_variable.clear();
  entry.parts.blocks.clear();
  return entry;
}

void Engine::Impl::rename_component(ComponentEntry& entry, const std::vector<solver::ExprId>& res,
                                    const std::vector<int>& members, const std::vector<int>& unk) {
  // The component renamed: its unknowns to slots 0 .., then what else it reads.
  entry.slots = unk;
  std::vector<int> known;
  for (int e : members) {
    for (int v : point_vars(res[static_cast<size_t>(e)])) known.push_back(v);
  }
  std::sort(known.begin(), known.end());
  known.erase(std::unique(known.begin(), known.end()), known.end());
  std::vector<int> sorted_unk = unk;
  std::sort(sorted_unk.begin(), sorted_unk.end());
  for (int v : known) {
    if (!std::binary_search(sorted_unk.begin(), sorted_unk.end(), v)) entry.slots.push_back(v);
  }
  std::unordered_map<int, int> renamed;
  for (size_t j = 0; j < entry.slots.size(); ++j)
    renamed.emplace(entry.slots[j], static_cast<int>(j));
  for (int e : members) {
    entry.renamed.push_back(
        solver::map_leaves(point_pool, res[static_cast<size_t>(e)], [&](solver::ExprId leaf) {
          const solver::Node& nd = point_pool.node(leaf);
          if (nd.op != solver::Op::kVar) return leaf;
          return point_pool.var(renamed.at(nd.aux));
        }));
  }
  std::vector<int> own(unk.size());
  for (size_t j = 0; j < own.size(); ++j) own[j] = static_cast<int>(j);
  entry.solver_key = point_key(entry.renamed, own);
}

solver::PointSolveResult Engine::Impl::solve_plan(const PointPlan& plan, double* y,
                                                  const double* yp, const double* params,
                                                  double t) {
  std::vector<double> own;
  for (const auto& part : plan.parts) {
    own.resize(part.slots.size());
    for (size_t j = 0; j < part.slots.size(); ++j) own[j] = y[part.slots[j]];
    auto result = part.solver->solve(own.data(), yp, params, t);
    for (size_t j = 0; j < part.unknowns; ++j) y[part.slots[j]] = own[j];
    if (!result.ok()) {
      for (int& e : result.equations) e = part.equations[static_cast<size_t>(e)];
      for (int& u : result.unknowns) u = part.slots[static_cast<size_t>(u)];
      return result;
    }
  }
  return {};
}

const std::vector<int>& Engine::Impl::point_vars(solver::ExprId r) {
  auto it = point_vars_cache.find(r.index);
  if (it != point_vars_cache.end()) return it->second;
  if (point_vars_cache.size() >= kMaxCachedIncidences) point_vars_cache.clear();
  return point_vars_cache.emplace(r.index, solver::incidence(point_pool, r).vars).first->second;
}

solver::ExprId Engine::Impl::lower_point(const Expr& e, const Env& env, bool interval) {
  auto c = ctx();
  LowerContext lc{point_pool,
                  c,
                  [&](int v) { return point_pool.var(v); },
                  [&](int v) { return point_pool.var(static_cast<int>(deriv_base()) + v); },
                  [&](int v) { return interval ? point_pool.var(v) : point_pool.param(v); },
                  {}};
  return lower(e, env, lc);
}

solver::ExprId Engine::Impl::lower_equation(const Equation& q) {
  if (q.init_var >= 0)
    return point_pool.sub(point_pool.var(q.init_var), lower_point(*q.expr, *q.env));
  return point_pool.sub(lower_point(*q.expr->a, *q.env), lower_point(*q.expr->b, *q.env));
}

solver::ExprId Engine::Impl::lower_interval_equation(const Equation& q) {
  const size_t d0 = deriv_base();
  if (interval_lowered_base != d0 || interval_lowered.size() >= kMaxCachedIncidences) {
    interval_lowered.clear();
    interval_lowered_base = d0;
  }
  const auto key = std::make_pair(q.expr, q.env.get());
  auto it = interval_lowered.find(key);
  if (it != interval_lowered.end()) {
    if (!it->second.env.expired()) return it->second.r;
    interval_lowered.erase(it);
  }
  solver::ExprId r =
      point_pool.sub(lower_point(*q.expr->a, *q.env, true), lower_point(*q.expr->b, *q.env, true));
  if (lowering_is_static(*q.expr, *q.env)) interval_lowered.emplace(key, IntervalLowered{q.env, r});
  return r;
}

bool Engine::Impl::lowering_changed() {
  for (const auto& [k, r] : lowered_from_values) {
    if (k < eqs.size() && lower_equation(eqs[k]) != r) return true;
  }
  return false;
}

bool Engine::Impl::lowering_is_static(const Expr& e, const Env& env) {
  auto all = [&](std::initializer_list<const Expr*> xs) {
    for (const Expr* x : xs) {
      if (x != nullptr && !lowering_is_static(*x, env)) return false;
    }
    return true;
  };
  switch (e.kind) {
    case ExprKind::kNumber:
    case ExprKind::kBool:
    case ExprKind::kString:
    case ExprKind::kName:
      return true;  // (a name's binding in its Env does not change)
    case ExprKind::kMember:
    case ExprKind::kDerivative:
    case ExprKind::kUnary:
      return all({e.a.get()});
    case ExprKind::kIndex: {
      // an element whose index is a number or a constant, not one read from a variable
      const Expr& i = *e.b;
      bool constant_index = i.kind == ExprKind::kNumber;
      if (i.kind == ExprKind::kName) {
        try {
          auto c = ctx();
          constant_index = resolve(i, env, c).kind == Ref::kConst;
        } catch (const RunError&) {
        }
      }
      return constant_index && all({e.a.get()});
    }
    case ExprKind::kBinary:
      return all({e.a.get(), e.b.get()});
    case ExprKind::kConditional:
      return all({e.a.get(), e.b.get(), e.c.get()});
    case ExprKind::kCall: {
      const auto k = e.a->resolution.kind;
      bool known = k == lang::Resolution::kPrev || k == lang::Resolution::kBuiltin ||
                   k == lang::Resolution::kNative;
      if (!known && e.a->kind == ExprKind::kMember) {
        auto c = ctx();
        known = native_member(*e.a, env, c) != nullptr && all({e.a->a.get()});
      }
      if (!known) return false;  // a user function is inlined: its body could be anything
      for (const auto& arg : e.args) {
        if (!lowering_is_static(*arg.value, env)) return false;
      }
      return true;
    }
    default:
      return false;  // a sum: its bounds are evaluated
  }
}

RunError Engine::Impl::structure_error(const std::string& what, const std::vector<int>& eq_idx,
                                       const std::vector<int>& var_slots) {
  lang::SourceRange first =
      eq_idx.empty() ? lang::SourceRange{} : eqs[static_cast<size_t>(eq_idx[0])].range;
  std::string vars_text;
  for (int s : var_slots) {
    const size_t d0 = deriv_base();
    std::string name = static_cast<size_t>(s) >= d0
                           ? model.vars[static_cast<size_t>(s) - d0].path + "'"
                           : model.vars[static_cast<size_t>(s)].path;
    vars_text += (vars_text.empty() ? "" : ", ") + name;
  }
  RunError err(first, fmt::format("{} at t = {}: {} equation{} for the variables {{{}}}", what, t,
                                  eq_idx.size(), eq_idx.size() == 1 ? "" : "s", vars_text));
  for (int k : eq_idx) {
    err.notes.push_back({eqs[static_cast<size_t>(k)].range, "equation involved"});
  }
  return err;
}

int Engine::Impl::lhs_var(const Equation& q) {
  if (q.init_var >= 0) return q.init_var;
  auto c = ctx();
  Ref r = resolve(*q.expr->a, *q.env, c);
  return r.kind == Ref::kVar ? r.var : -1;
}

void Engine::Impl::solve_reals() {
  incomplete.reset();
  solved_unknowns.clear();
  components_mentioning.clear();
  component_solving.clear();
  values_left_to_interval = false;
  size_t n = nvars();
  const size_t d0 = deriv_base();  // x' of variable i is slot d0 + i
  // Made at this instant: a slot past those at its start, or a `new` local that took over
  // a dead one's slot (local_env).
  // A tell over continuous states only (a pendulum's rod x^2 + y^2 = L^2): it mentions
  // something and only differential variables' values (no derivative, no initial value).
  auto over_states_only = [&](const Equation& q, const std::vector<int>& ms) {
    if (q.init_var >= 0 || ms.empty()) return false;
    return std::all_of(ms.begin(), ms.end(), [&](int sl) {
      return static_cast<size_t>(sl) < n && model.vars[static_cast<size_t>(sl)].has_derivative;
    });
  };
  auto made_at_this_instant = [&](int sl) {
    return sl >= first_fresh || (static_cast<size_t>(sl) < n &&
                                 model.vars[static_cast<size_t>(sl)].made == stats.point_phases);
  };
  // "Declared first": the slots in the order their variables were made (their order
  // unless a local took over a slot), values before derivatives.
  auto slot_made_before = [&](int a, int b) {
    auto order = [&](int sl) {
      bool der = static_cast<size_t>(sl) >= d0;
      size_t v = der ? static_cast<size_t>(sl) - d0 : static_cast<size_t>(sl);
      return std::make_pair(der, v < n ? model.vars[v].serial : static_cast<long>(v));
    };
    return order(a) < order(b);
  };
  std::vector<solver::ExprId> res;
  std::vector<int> eq_of;                  // res index -> eqs index
  std::vector<std::vector<int>> mentions;  // the slots each reads, ascending
  if (lowered_base != d0) {
    lowered_eqs.clear();
    lowered_base = d0;
  }
  lowered_from_values.clear();
  for (size_t k = 0; k < eqs.size(); ++k) {
    const auto& q = eqs[k];
    solver::ExprId r;
    auto memo = lowered_eqs.find({q.expr, q.env.get()});
    if (memo != lowered_eqs.end() && memo->second.first == q.init_var) {
      r = memo->second.second;
    } else {
      r = lower_equation(q);
      if (!lowering_is_static(*q.expr, *q.env)) {
        lowered_from_values.push_back({k, r});
      } else if (memo == lowered_eqs.end()) {
        lowered_eqs.emplace(std::make_pair(q.expr, q.env.get()), std::make_pair(q.init_var, r));
        cached_envs.push_back(q.env);
      }
    }
    res.push_back(r);
    eq_of.push_back(static_cast<int>(k));
    const auto& inc = point_vars(r);
    mentions.push_back(inc);
  }
  told_now.assign(n, false);
  undetermined_now.assign(n, false);
  for (const auto& m : mentions) {
    for (int sl : m) {
      if (static_cast<size_t>(sl) < n) told_now[static_cast<size_t>(sl)] = true;
    }
  }
  // Each slot once (a flag per slot), then the unknowns as one sorted set.
  std::vector<int> unknown_slots;
  std::vector<char> fixed_candidate(d0 + n, 0);  // by slot
  {
    std::vector<char> seen(d0 + n, 0);
    for (const auto& m : mentions) {
      for (int s : m) {
        if (seen[static_cast<size_t>(s)]) continue;
        seen[static_cast<size_t>(s)] = 1;
        if (static_cast<size_t>(s) >= d0) {
          unknown_slots.push_back(s);  // a derivative
          continue;
        }
        const Variable& v = model.vars[static_cast<size_t>(s)];
        if (v.type == lang::TypeKind::kBool) continue;  // bools are set by bool tells
        if (v.discrete || v.has_derivative) {
          fixed_candidate[static_cast<size_t>(s)] = 1;
        } else {
          unknown_slots.push_back(s);
        }
      }
    }
  }
  std::sort(unknown_slots.begin(), unknown_slots.end());
  std::set<int> unknown(unknown_slots.begin(), unknown_slots.end());
  auto to_eqs = [&](const std::vector<int>& local) {
    std::vector<int> v;
    for (int k : local) v.push_back(eq_of[static_cast<size_t>(k)]);
    return v;
  };
  // The structural decisions below (which held variables to free, which equations to set
  // aside) depend only on the equations and the first unknowns: remember them.
  // They also depend on which slots were made at this instant (those are freed first) and,
  // once a `new` local has taken over a dead one's slot, on the order the slots' variables
  // were made in ("declared first"): a decision made when a slot was fresh must not be
  // replayed when it is not (or the other way round).
  std::vector<int> key0;
  for (auto r : res) key0.push_back(r.index);
  key0.push_back(-1);
  key0.insert(key0.end(), unknown.begin(), unknown.end());
  {
    std::vector<int> slots;
    for (const auto& m : mentions) slots.insert(slots.end(), m.begin(), m.end());
    std::sort(slots.begin(), slots.end());
    slots.erase(std::unique(slots.begin(), slots.end()), slots.end());
    key0.push_back(-2);
    for (int sl : slots) {
      if (made_at_this_instant(sl)) key0.push_back(sl);
    }
    if (locals_reused) {
      std::vector<int> rank(slots.size());
      for (size_t k = 0; k < rank.size(); ++k) rank[k] = static_cast<int>(k);
      std::sort(rank.begin(), rank.end(), [&](int a, int b) {
        return slot_made_before(slots[static_cast<size_t>(a)], slots[static_cast<size_t>(b)]);
      });
      key0.push_back(-3);
      key0.insert(key0.end(), rank.begin(), rank.end());
    }
  }
  // Keeps only the equations at the positions `keep` says yes to.
  auto filter = [&](const std::function<bool(int)>& keep) {
    std::vector<solver::ExprId> res2;
    std::vector<int> eq2;
    std::vector<std::vector<int>> men2;
    for (size_t k = 0; k < res.size(); ++k) {
      if (!keep(static_cast<int>(k))) continue;
      res2.push_back(res[k]);
      eq2.push_back(eq_of[k]);
      men2.push_back(std::move(mentions[k]));
    }
    res = std::move(res2);
    eq_of = std::move(eq2);
    mentions = std::move(men2);
  };
  auto set_aside = [&](const std::set<int>& drop) {
    filter([&](int k) { return drop.count(k) == 0; });
  };
  if (auto d = decisions.find(key0); d != decisions.end()) {
    std::set<int> kept(d->second.kept.begin(), d->second.kept.end());
    filter([&](int k) { return kept.count(k) > 0; });
    unknown = d->second.unknown;
  }
  const std::vector<int> eq_of0 = eq_of;
  bool state_constraints_hold = false;
  for (int round = 0; round < kMaxStructureRounds; ++round) {
    poll_interrupt();
    if (res.empty()) return;
    std::vector<int> unk(unknown.begin(), unknown.end());
    // The structure decides the held-variable policy before any solver is built: a
    // well-determined system gets its plan (cached: residuals read prev(x) as parameters,
    // so a recurring instant structure finds its solvers here), and an over- or
    // under-determined one frees held variables or sets equations aside and tries again.
    solver::StructureResult sr;
    PointPlan* plan = point_plan(res, unk, &sr);
    if (plan == nullptr) {
      if (sr.well_determined()) {
        throw std::logic_error("solve_reals: a well-determined system without a plan");
      } else {
        if (!sr.overdetermined_equations.empty()) {
          // A constraint on the states only (x^2 + y^2 = L^2 of a pendulum, no derivative,
          // not an initial value) that holds at their values is consistent
          // over-determination: it is left to the interval, whose index reduction keeps it
          // (docs/index_reduction.md), and so are the derivatives and algebraic variables
          // that only its derivatives determine (the multiplier, the accelerations).
          {
            std::vector<double> at(d0 + n), left(n);
            for (size_t i = 0; i < n; ++i) {
              at[i] = model.vars[i].value;
              at[d0 + i] = model.vars[i].deriv;
              left[i] = model.vars[i].left;
            }
            std::set<int> holding;
            // The slots an over-determined equation that does not hold at these values will
            // change (a reset `lead = prev(lead) + 1`, a tell `x = 3`): an equation over
            // them holds only before the change, so it is no constraint to set aside
            // (`follow = lead` beside that reset was dropped, and follow kept its value).
            std::set<int> changing;
            // What a tell changes: the variable it is written for (`worst = max(prev(worst),
            // abs(q - 1.5))` changes worst, not the state q it reads), else all it mentions.
            auto change = [&](int k) {
              int l = lhs_var(eqs[static_cast<size_t>(eq_of[static_cast<size_t>(k)])]);
              if (l >= 0) {
                changing.insert(l);
              } else {
                changing.insert(mentions[static_cast<size_t>(k)].begin(),
                                mentions[static_cast<size_t>(k)].end());
              }
            };
            for (int k : sr.overdetermined_equations) {
              const Equation& q = eqs[static_cast<size_t>(eq_of[static_cast<size_t>(k)])];
              // A reset (it reads prev) is an assignment, never a constraint to check.
              bool candidate =
                  over_states_only(q, mentions[static_cast<size_t>(k)]) &&
                  solver::incidence(point_pool, res[static_cast<size_t>(k)]).params.empty();
              double r = std::numeric_limits<double>::quiet_NaN();
              try {
                r = solver::evaluate(point_pool, res[static_cast<size_t>(k)],
                                     solver::EvalPoint{at.data(), nullptr, left.data(), t});
              } catch (const solver::DomainError&) {
              }  // (not holding: it changes what it mentions)
              // Within IDA's accuracy when the last interval kept it (a persistent
              // constraint); else only to rounding, relative to the values: a one-time
              // tell `x = 3e-6` on x = 0 is a value to give x, not a constraint that holds
              // (it was set aside within 1e-5 and lost).
              double tol = 0.0;
              if (candidate && last_interval_equations.count({q.expr, q.env.get()}) > 0) {
                tol = std::max(kConstraintTolerance, kConstraintRtolFactor * opt.rtol);
              } else {
                for (int sl : mentions[static_cast<size_t>(k)])
                  tol += kConstraintTolerance * std::abs(at[static_cast<size_t>(sl)]);
              }
              bool holds = std::abs(r) <= tol;
              if (candidate && holds) {
                holding.insert(k);
              } else if (!holds) {
                change(k);
              }
            }
            // What an equation kept over a changing slot mentions may change in turn
            // (`z = y, y = x * x` beside `x = 3`): to the fixed point.
            for (bool grew = true; grew;) {
              grew = false;
              for (auto it = holding.begin(); it != holding.end();) {
                const auto& ms = mentions[static_cast<size_t>(*it)];
                bool touches = std::any_of(ms.begin(), ms.end(),
                                           [&](int sl) { return changing.count(sl) > 0; });
                if (!touches) {
                  ++it;
                  continue;
                }
                change(*it);
                it = holding.erase(it);
                grew = true;
              }
            }
            if (!holding.empty()) {
              state_constraints_hold = true;
              set_aside(holding);
              continue;
            }
          }
          // Free as many held variables as there are surplus equations, by priority: made
          // at this instant, then written for by an equation (`v = -e * prev(v)`), then
          // the others in the order the equations mention them.
          size_t surplus = sr.overdetermined_equations.size() - sr.overdetermined_variables.size();
          // (Sets beside the lists: at t = 0 every state's initial value is surplus here,
          // and a linear search per slot made this quadratic in the model's size.)
          std::vector<int> fresh, lhs, other;
          std::set<int> in_fresh, in_lhs, in_other;
          for (int k : sr.overdetermined_equations) {
            int l = lhs_var(eqs[static_cast<size_t>(eq_of[static_cast<size_t>(k)])]);
            std::vector<int> ms = mentions[static_cast<size_t>(k)];
            if (locals_reused) std::sort(ms.begin(), ms.end(), slot_made_before);
            for (int sl : ms) {
              if (!fixed_candidate[static_cast<size_t>(sl)] || unknown.count(sl)) continue;
              bool fresh_slot = made_at_this_instant(sl);
              auto& bucket = fresh_slot ? fresh : (sl == l ? lhs : other);
              auto& seen = fresh_slot ? in_fresh : (sl == l ? in_lhs : in_other);
              if (seen.insert(sl).second) bucket.push_back(sl);
            }
          }
          std::vector<int> order = fresh;
          std::set<int> in_order(fresh.begin(), fresh.end());
          for (int v : lhs) {
            if (in_order.insert(v).second) order.push_back(v);
          }
          for (int v : other) {
            if (in_order.insert(v).second) order.push_back(v);
          }
          // In that order, a held variable is freed only when it can be matched to a surplus
          // equation (an augmenting path in the over-determined part, Kuhn's algorithm),
          // until the part is square: `s = c, p = 3` with c made at this instant frees c and
          // p whatever the order of the equations (the first two of the ranking, c and s,
          // left p = 3 over-determined in one order of the agents and not in the other).
          // When none can be (nothing to match), the first ones are freed as they are.
          if (!order.empty() && surplus > 0) {
            const std::vector<int>& od = sr.overdetermined_equations;
            std::unordered_map<int, std::vector<int>> eqs_of;  // slot -> positions in od
            for (size_t e = 0; e < od.size(); ++e) {
              for (int sl : mentions[static_cast<size_t>(od[e])])
                eqs_of[sl].push_back(static_cast<int>(e));
            }
            std::vector<int> match(od.size(), -1);  // position in od -> the slot it solves
            // The search a position was last visited in (a stamp, not a flag cleared for
            // every search: that was O(candidates x equations)).
            std::vector<int> seen(od.size(), 0);
            int search = 0;
            std::function<bool(int)> augment = [&](int sl) {
              auto it = eqs_of.find(sl);
              if (it == eqs_of.end()) return false;
              for (int e : it->second) {
                auto ue = static_cast<size_t>(e);
                if (seen[ue] == search) continue;
                seen[ue] = search;
                if (match[ue] < 0 || augment(match[ue])) {
                  match[ue] = sl;
                  return true;
                }
              }
              return false;
            };
            for (int j : sr.overdetermined_variables) {
              ++search;
              augment(unk[static_cast<size_t>(j)]);
            }
            size_t freed = 0;
            for (int v : order) {
              if (freed == surplus) break;
              ++search;
              if (augment(v)) {
                unknown.insert(v);
                ++freed;
              }
            }
            if (freed == 0) {
              for (size_t i = 0; i < order.size() && i < surplus; ++i) unknown.insert(order[i]);
            }
            continue;
          }
          // The initial value of a discrete or algebraic variable is the weakest tell: when
          // it over-determines its variable (a command at t = 0 sets it too), it gives way.
          // (A state's initial value stays: a constraint on states is reported below.)
          {
            std::vector<int> inits;
            for (int k : sr.overdetermined_equations) {
              int v = eqs[static_cast<size_t>(eq_of[static_cast<size_t>(k)])].init_var;
              if (v >= 0 && !model.vars[static_cast<size_t>(v)].has_derivative) inits.push_back(k);
            }
            if (!inits.empty()) {
              set_aside(std::set<int>(inits.begin(), inits.end()));
              continue;
            }
          }
          std::vector<int> slots;
          for (int p : sr.overdetermined_variables) slots.push_back(unk[static_cast<size_t>(p)]);
          // Surplus equations that mention only differential variables (and no
          // derivative) are constraints on the states: a DAE of index 2 or more.
          bool state_constraint = true;
          std::vector<int> states;
          for (int k : sr.overdetermined_equations) {
            for (int s : mentions[static_cast<size_t>(k)]) {
              if (static_cast<size_t>(s) >= n ||
                  !model.vars[static_cast<size_t>(s)].has_derivative) {
                state_constraint = false;
              } else if (std::find(states.begin(), states.end(), s) == states.end()) {
                states.push_back(s);
              }
            }
          }
          if (state_constraint && !states.empty()) {
            if (auto e = inconsistent_initial_values(to_eqs(sr.overdetermined_equations))) throw *e;
            throw structure_error(
                std::string(t == 0.0 ? "the initial values over-determine the differential "
                                       "variables, or "
                                     : "") +
                    "an equation constrains differential variables directly and does not "
                    "hold at their values (not supported yet: solving the states of a "
                    "constraint at an instant; give values that satisfy it): over-determined "
                    "system",
                to_eqs(sr.overdetermined_equations), states);
          }
          std::vector<int> involved = to_eqs(sr.overdetermined_equations);
          std::vector<const Env*> envs;
          for (int k : involved) envs.push_back(eqs[static_cast<size_t>(k)].env.get());
          throw at_colliding_calls(structure_error("over-determined system", involved, slots), envs,
                                   t);
        }
        std::vector<int> slots;
        for (int p : sr.underdetermined_variables) slots.push_back(unk[static_cast<size_t>(p)]);
        for (int s : slots) {
          if (static_cast<size_t>(s) < n) undetermined_now[static_cast<size_t>(s)] = true;
        }
        // With a constraint on the states left to the interval, the variables only its
        // derivatives determine (a pendulum's multiplier, its accelerations) are left to
        // the interval too (IDACalcIC makes them consistent there). So they are when the
        // constraint solves a state freed at the creation instant (`var y guess -1`).
        bool solves_freed_state = false;
        if (stats.point_phases == 1) {
          for (size_t k = 0; k < res.size() && !solves_freed_state; ++k)
            solves_freed_state = over_states_only(eqs[static_cast<size_t>(eq_of[k])], mentions[k]);
        }
        // After the creation instant, a constraint on the states that a tell of the
        // instant moves (a reset of a pendulum's x beside its rod) is solved for the states
        // it frees, but nothing at an instant gives the multiplier and the accelerations
        // that only its derivatives determine: say so, not only which are missing.
        std::vector<int> moved_constraint;
        std::vector<int> moved_states;
        if (!incomplete && !state_constraints_hold && !solves_freed_state) {
          for (size_t k = 0; k < res.size() && moved_constraint.empty(); ++k) {
            const auto& ms = mentions[k];
            bool freed =
                std::any_of(ms.begin(), ms.end(), [&](int sl) { return unknown.count(sl) > 0; });
            if (!freed || !over_states_only(eqs[static_cast<size_t>(eq_of[k])], ms) ||
                !solver::incidence(point_pool, res[k]).params.empty())
              continue;
            moved_constraint.push_back(eq_of[k]);
            moved_states = mentions[k];
          }
        }
        if (!moved_constraint.empty()) {
          incomplete = structure_error(
              "an equation constrains differential variables directly and a tell of this "
              "instant changes them (not supported yet: solving the states of a constraint "
              "at an instant after t = 0, with the variables only its derivatives "
              "determine): under-determined system",
              moved_constraint, moved_states);
        } else if (!incomplete && !state_constraints_hold && !solves_freed_state) {
          incomplete = structure_error("under-determined system",
                                       to_eqs(sr.underdetermined_equations), slots);
        } else if (!slots.empty()) {
          values_left_to_interval = true;  // its row waits for them (point_phase)
        }
        // Solve the rest without the under-determined part.
        for (int s : slots) unknown.erase(s);
        set_aside(std::set<int>(sr.underdetermined_equations.begin(),
                                sr.underdetermined_equations.end()));
        continue;
      }
    }
    std::vector<double> y(d0 + n);
    for (size_t i = 0; i < n; ++i) {
      y[i] = model.vars[i].value;
      y[d0 + i] = model.vars[i].deriv;
    }
    // A constraint set aside because it holds is a decision on values, not on structure.
    if (!incomplete && !state_constraints_hold && !decisions.count(key0)) {
      Decision d;
      std::unordered_map<int, int> position;  // equation -> its index in eq_of0
      for (size_t k = 0; k < eq_of0.size(); ++k) position.emplace(eq_of0[k], static_cast<int>(k));
      for (int q : eq_of) {
        auto pos = position.find(q);
        d.kept.push_back(pos == position.end() ? static_cast<int>(eq_of0.size()) : pos->second);
      }
      d.unknown = unknown;
      // Bounded as the point solvers are: past the bound the decisions are made afresh
      // (the same ones: they depend only on their key).
      if (decisions.size() >= kMaxCachedPointSolvers) decisions.clear();
      decisions.emplace(key0, std::move(d));
    }
    std::vector<double> left(n);
    for (size_t i = 0; i < n; ++i) left[i] = model.vars[i].left;
    auto result = solve_plan(*plan, y.data(), nullptr, left.data(), t);
    if (!result.ok()) {
      auto where_eqs = to_eqs(result.equations);
      RunError err(
          where_eqs.empty() ? lang::SourceRange{} : eqs[static_cast<size_t>(where_eqs[0])].range,
          fmt::format("the point solve failed at t = {}: {}", t, result.newton.message()));
      for (int k : where_eqs)
        err.notes.push_back({eqs[static_cast<size_t>(k)].range, "in this equation"});
      if (stats.point_phases == 1) {
        std::string names;
        for (int u : result.unknowns) {
          if (static_cast<size_t>(u) < n)
            names += (names.empty() ? "" : ", ") + model.vars[static_cast<size_t>(u)].path;
        }
        err.notes.push_back(
            {where_eqs.empty() ? lang::SourceRange{} : eqs[static_cast<size_t>(where_eqs[0])].range,
             fmt::format("Newton starts from the declared values (0 where none); give {} a "
                         "start value near the solution, e.g. `var x guess 1`",
                         names.empty() ? "the unknowns" : names)});
      }
      throw err;
    }
    for (int s : unk) {
      double v = y[static_cast<size_t>(s)];
      if (static_cast<size_t>(s) >= d0) {
        model.vars[static_cast<size_t>(s) - d0].deriv = v;
      } else {
        model.vars[static_cast<size_t>(s)].value = v;
      }
    }
    // What each solved component reads and solves, for the settledness of guards
    // (pending_tells: a body that tells a variable a component mentions may change every
    // unknown of it).
    for (const auto& part : plan->parts) {
      const int c = static_cast<int>(solved_unknowns.size());
      std::vector<int> solved;
      for (size_t j = 0; j < part.slots.size(); ++j) {
        const auto s = static_cast<size_t>(part.slots[j]);
        const int v = static_cast<int>(s >= d0 ? s - d0 : s);
        if (j < part.unknowns) {
          solved.push_back(v);
          component_solving[v] = c;
        }
        auto& m = components_mentioning[v];
        if (m.empty() || m.back() != c) m.push_back(c);
      }
      solved_unknowns.push_back(std::move(solved));
    }
    return;
  }
}

std::optional<RunError> Engine::Impl::inconsistent_initial_values(const std::vector<int>& eq_idx) {
  // Fixed initial values of states (`var x = 0.6, y = -0.7`) that a constraint on them
  // (`x^2 + y^2 = L^2`) contradicts: the error is at the values, naming each.
  std::vector<int> inits, others;
  for (int k : eq_idx) {
    (eqs[static_cast<size_t>(k)].init_var >= 0 ? inits : others).push_back(k);
  }
  if (inits.empty() || others.empty()) return std::nullopt;
  std::string names;
  for (int k : inits) {
    const Equation& q = eqs[static_cast<size_t>(k)];
    double value = model.vars[static_cast<size_t>(q.init_var)].value;
    try {
      auto c = ctx();
      value = eval(*q.expr, *q.env, c);
    } catch (const RunError&) {
    }
    names += fmt::format("{}{} = {}", names.empty() ? "" : ", ",
                         model.vars[static_cast<size_t>(q.init_var)].path, value);
  }
  const Equation& last = eqs[static_cast<size_t>(inits.back())];
  RunError err(last.range,
               fmt::format("at t = {}: the fixed initial value{} inconsistent: {} {} not "
                           "satisfy the equation{} below (more fixed values than degrees of "
                           "freedom must agree; make one of them a guess, `var {} guess ...`, "
                           "and the equations solve it from there)",
                           t, inits.size() == 1 ? " is" : "s are", names,
                           inits.size() == 1 ? "does" : "do", others.size() == 1 ? "" : "s", [&] {
                             const std::string& p =
                                 model.vars[static_cast<size_t>(last.init_var)].path;
                             return p.substr(p.rfind('.') + 1);
                           }()));
  for (int k : inits) {
    if (k == inits.back()) continue;
    const Equation& q = eqs[static_cast<size_t>(k)];
    err.notes.push_back({q.range, fmt::format("the fixed value of {} it conflicts with",
                                              model.vars[static_cast<size_t>(q.init_var)].path)});
  }
  for (int k : others)
    err.notes.push_back({eqs[static_cast<size_t>(k)].range, "the equation they do not satisfy"});
  return err;
}

bool Engine::Impl::reads_no_real(const Expr& e, const Env& env) {
  std::set<int> reads;
  if (!mentioned_vars(e, env, reads)) return false;
  for (int v : reads) {
    if (model.vars[static_cast<size_t>(v)].type != lang::TypeKind::kBool) return false;
  }
  // mentioned_vars does not look into a function's body (`function a() = x > 0` reads x):
  // a call of anything but a builtin, a native or prev is not known to read no real.
  std::function<bool(const Expr&)> pure = [&](const Expr& x) {
    if (x.kind == ExprKind::kCall) {
      auto k = x.a->resolution.kind;
      if (k != lang::Resolution::kBuiltin && k != lang::Resolution::kNative &&
          k != lang::Resolution::kPrev)
        return false;
    }
    for (const auto* y : {x.a.get(), x.b.get(), x.c.get()}) {
      if (y && !(x.kind == ExprKind::kCall && y == x.a.get()) && !pure(*y)) return false;
    }
    for (const auto& arg : x.args) {
      if (!pure(*arg.value)) return false;
    }
    return true;
  };
  return pure(e);
}

std::vector<double> Engine::Impl::told_bool_values(bool right_limit, bool before_reals) {
  std::vector<double> next(nvars(), -1.0);
  // As for reals, a declared initial value gives way to what the instant tells.
  std::vector<bool> told_otherwise(nvars(), false);
  for (const auto& b : bools) {
    if (!b.initial) told_otherwise[static_cast<size_t>(b.var)] = true;
  }
  std::vector<const BoolTell*> teller(nvars(), nullptr);  // the tell that set each slot
  std::vector<bool> waits(nvars(), false);                // told by a tell that reads a real
  for (auto& b : bools) {
    if (b.initial && told_otherwise[static_cast<size_t>(b.var)]) continue;
    if (before_reals && b.value) {
      if (b.before_reals < 0) b.before_reals = reads_no_real(*b.value, *b.env) ? 1 : 0;
      if (b.before_reals == 0) {
        waits[static_cast<size_t>(b.var)] = true;
        continue;
      }
    }
    double v = 1.0;
    if (b.value) {
      EvalContext c = right_limit ? right_limit_ctx() : ctx();
      v = eval_bool(*b.value, *b.env, c) ? 1.0 : 0.0;
    }
    if (b.negate) v = 1.0 - v;
    double& slot = next[static_cast<size_t>(b.var)];
    if (slot >= 0 && slot != v) {
      const BoolTell* other = teller[static_cast<size_t>(b.var)];
      RunError err(b.range, fmt::format("at t = {}: contradictory tells: bool {} is told both "
                                        "true and false",
                                        t, model.vars[static_cast<size_t>(b.var)].path));
      err.notes.push_back({other->range, "the other tell"});
      throw at_colliding_calls(std::move(err), {other->env.get(), b.env.get()}, t);
    }
    slot = v;
    teller[static_cast<size_t>(b.var)] = &b;
  }
  for (size_t i = 0; i < next.size(); ++i) {
    if (waits[i] && next[i] < 0) next[i] = -2.0;
  }
  return next;
}

void Engine::Impl::solve_instant() {
  // Sets the bools to what `next` says (told_bool_values); true when one changed.
  auto apply = [&](const std::vector<double>& next) {
    bool changed = false;
    for (size_t i = 0; i < nvars(); ++i) {
      Variable& v = model.vars[i];
      if (v.type != lang::TypeKind::kBool || next[i] == -2.0) continue;
      // Closed world: a plain bool that nothing tells is false; a discrete one keeps.
      double want = next[i] >= 0 ? next[i] : (v.discrete ? v.left : 0.0);
      if (want != v.value) {
        v.value = want;
        changed = true;
      }
    }
    return changed;
  };
  // The tells whose values read no real (`turn = false` from a body that fired, `p = q`
  // for a bool q) are known before the reals are solved: they are applied first, so that
  // the reals are never solved with a bool's old value beside the instant's new numbers (a
  // state that is neither the old one nor the new, where `b / (a() - b)` may be 0/0).
  for (int iter = 0; iter < kMaxBoolRounds && apply(told_bool_values(false, true)); ++iter) {
  }
  for (int iter = 0; iter < kMaxBoolRounds; ++iter) {
    poll_interrupt();
    solve_reals();
    // A root's atom is judged unchanged against its value on the instant's first solve,
    // not on IDA's interpolated values: the solve gives the algebraic variables their
    // exact values at the root's time (r = sin(t) is 5e-9 off the interpolant's there),
    // and taking that for a change left a bool told from the atom on the wrong side.
    if (root_values_to_refresh) {
      root_values_to_refresh = false;
      for (auto& [a, z] : zero_atoms) {
        if (z.right_limit) continue;
        EvalContext c{model, &natives, t, false, nullptr, nullptr};
        const double lhs = eval(*a.first->a, *a.second, c), rhs = eval(*a.first->b, *a.second, c);
        // (A larger difference is a change: a reset due at the same instant.)
        const double tolerance = root_refresh_tolerance(a, lhs, rhs);
        if (std::abs(lhs - rhs - z.g) <= tolerance) {
          z.at_root = true;
          z.g = lhs - rhs;
          EvalContext rc{model, &natives, t, false, nullptr, nullptr};
          if (rated_magnitude(*a.first, *a.second, rc) >= 0.0) z.rate_tolerance = tolerance;
        }
      }
    }
    // x' of a variable whose derivatives have variables of their own is that variable.
    for (auto& v : model.vars) {
      if (v.derivative_var >= 0) v.deriv = model.vars[static_cast<size_t>(v.derivative_var)].value;
    }
    // An equation whose element or sum the solve's values pick anew (`y = a[i]`, i told
    // at the instant) is solved again with them: the instant holds with its final values.
    bool relowered = lowering_changed();
    bool bools_changed = apply(told_bool_values());
    if (!bools_changed && !relowered) return;
    if (iter + 1 == kMaxBoolRounds && relowered && !bools_changed) {
      throw RunError({}, fmt::format("at t = {}: the elements the instant's equations pick (an "
                                     "index read from a variable) keep changing while the "
                                     "instant is solved",
                                     t));
    }
  }
  throw RunError({}, fmt::format("at t = {}: boolean variables keep changing while the instant "
                                 "is solved (a bool defined through its own negation?)",
                                 t));
}

double Engine::Impl::root_refresh_tolerance(const Atom& a, double lhs, double rhs) {
  double terms = std::abs(lhs) + std::abs(rhs), step = 1.0;
  // An atom over a rate: the error of the rated variables over IDA's step at the root.
  if (root_step > 0.0) {
    EvalContext c{model, &natives, t, false, nullptr, nullptr};
    const double rated = rated_magnitude(*a.first, *a.second, c);
    if (rated >= 0.0) {
      terms += rated;
      step = std::min(root_step, 1.0);
    }
  }
  return kRootRefreshFactor * (opt.rtol * terms + opt.atol) / step;
}

}  // namespace hcc::runtime
