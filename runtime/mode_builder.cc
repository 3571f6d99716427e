// The mode builder and its cache: the agents of an interval (ModeParts) lowered to a DAE,
// its unknowns (held, discrete and bool variables are parameters), kinks and jumps frozen
// on their branches (solver/switches.h), the structure checked, higher-index modes reduced
// (solver/index_reduction.h: Pantelides, dummy derivatives, state selection), and the
// compiled IDA solver cached under a key made of the frozen equations. interval_runner.cc
// integrates what this builds.
#include "runtime/engine_impl.h"
#include "solver/domain_error.h"
#include "solver/switches.h"

namespace hcc::runtime {

Engine::Impl::IntervalUnknowns Engine::Impl::interval_unknowns(
    const std::vector<Equation>& equations) {
  const size_t d0 = deriv_base();  // x' of variable i is point slot d0 + i
  IntervalUnknowns found;
  auto& scratch = found.scratch;
  auto& links = found.links;
  auto& unknowns = found.unknowns;
  std::set<int> mentioned;
  for (const auto& q : equations) {
    auto r = lower_interval_equation(q);
    scratch.push_back(r);
    for (int s : point_vars(r)) {
      mentioned.insert(static_cast<size_t>(s) >= d0 ? s - static_cast<int>(d0) : s);
    }
  }
  std::set<int> derived;  // variables whose derivative an equation of the mode mentions
  for (auto r : scratch) {
    for (int s : point_vars(r)) {
      if (static_cast<size_t>(s) >= d0) derived.insert(s - static_cast<int>(d0));
    }
  }
  // A variable that holds a derivative (x' when x'' is written, Variable::derivative_of)
  // brings the link Der(x) = x' into the mode wherever the mode mentions it, and x (with
  // the variables below it) moves.
  {
    std::vector<int> todo;
    for (int v : mentioned) {
      if (model.vars[static_cast<size_t>(v)].derivative_of >= 0) todo.push_back(v);
    }
    std::set<int> linked;
    while (!todo.empty()) {
      int v = todo.back();
      todo.pop_back();
      if (!linked.insert(v).second) continue;
      links.push_back(v);
      int below = model.vars[static_cast<size_t>(v)].derivative_of;
      mentioned.insert(below);
      derived.insert(below);
      if (model.vars[static_cast<size_t>(below)].derivative_of >= 0) todo.push_back(below);
    }
    std::sort(links.begin(), links.end());
  }
  std::set<int> unknown_set;
  // A continuous variable whose derivative no active equation gives is held at its value
  // for the interval (its motion was stopped, e.g. by `watching`). A derivative's variable
  // that is mentioned is linked (above): an unknown, algebraic when its own derivative
  // does not appear.
  auto held = [&](int v) {
    const Variable& var = model.vars[static_cast<size_t>(v)];
    return var.has_derivative && !derived.count(v) && var.derivative_of < 0;
  };
  for (int v : mentioned) {
    const Variable& var = model.vars[static_cast<size_t>(v)];
    if (var.discrete || var.type == lang::TypeKind::kBool) continue;
    if (held(v)) continue;
    unknowns.push_back(v);
    unknown_set.insert(v);
  }
  // Unless an equation needs it: one that mentions no other unknown determines the held
  // variables it mentions, which are then algebraic unknowns of the mode (`always z =
  // time^2` with z' read elsewhere, in a print or a guard: z was held at its value and the
  // equation, true at the interval's start, was dropped: z stayed 0, exit 0).
  for (bool added = true; added;) {
    added = false;
    for (auto r : scratch) {
      std::vector<int> needed;
      bool has_unknown = false;
      for (int s : point_vars(r)) {
        int v = static_cast<size_t>(s) >= d0 ? s - static_cast<int>(d0) : s;
        if (unknown_set.count(v)) {
          has_unknown = true;
          break;
        }
        const Variable& var = model.vars[static_cast<size_t>(v)];
        if (!var.discrete && var.type != lang::TypeKind::kBool && held(v)) needed.push_back(v);
      }
      if (has_unknown || needed.empty()) continue;
      for (int v : needed) {
        if (unknown_set.insert(v).second) {
          unknowns.push_back(v);
          found.needed_held.insert(v);
        }
      }
      added = true;
    }
  }
  std::sort(unknowns.begin(), unknowns.end());
  return found;
}

Engine::Impl::Mode& Engine::Impl::mode_for(ModeParts& parts) {
  // Lower into a scratch pool first to find the unknowns and a key for the cache.
  size_t n = nvars();
  const size_t d0 = deriv_base();  // x' of variable i is point slot d0 + i
  IntervalUnknowns found = interval_unknowns(parts.eqs);
  std::vector<solver::ExprId> scratch = std::move(found.scratch);
  std::vector<int> links = std::move(found.links);
  std::vector<int> unknowns = std::move(found.unknowns);
  std::set<int> unknown_set(unknowns.begin(), unknowns.end());
  // An atom that reads no unknown and not time is constant through the interval (held,
  // discrete and bool variables are parameters): it cannot cross, so it is no root function
  // and no part of the key (a command's `done_id == CmdID`, its own constant each time,
  // made every command's interval a mode of its own).
  {
    std::vector<Atom> moving;
    for (const auto& a : parts.atoms) {
      bool moves = true;
      try {
        auto r = point_pool.sub(lower_point(*a.first->a, *a.second, true),
                                lower_point(*a.first->b, *a.second, true));
        auto inc = solver::incidence(point_pool, r);
        moves = inc.time || !inc.params.empty();
        for (int s : inc.vars) {
          int v = static_cast<size_t>(s) >= d0 ? s - static_cast<int>(d0) : s;
          moves = moves || unknown_set.count(v) > 0;
        }
      } catch (const RunError&) {
      }  // (what cannot be lowered here is kept: lower_system reports it)
      if (moves) moving.push_back(a);
    }
    parts.atoms = std::move(moving);
  }
  // Equations over held, discrete or bool variables only are constant during the
  // interval: they must already hold (then they are dropped), else say which.
  {
    std::vector<double> y(d0 + n);
    for (size_t i = 0; i < n; ++i) {
      y[i] = model.vars[i].value;
      y[d0 + i] = model.vars[i].deriv;
    }
    std::vector<Equation> kept;
    std::vector<solver::ExprId> kept_scratch;
    for (size_t k = 0; k < parts.eqs.size(); ++k) {
      bool has_unknown = false;
      for (int s : point_vars(scratch[k])) {
        int v = static_cast<size_t>(s) >= d0 ? s - static_cast<int>(d0) : s;
        if (unknown_set.count(v)) has_unknown = true;
      }
      if (has_unknown) {
        kept.push_back(parts.eqs[k]);
        kept_scratch.push_back(scratch[k]);
        continue;
      }
      double r = solver::evaluate(point_pool, scratch[k],
                                  solver::EvalPoint{y.data(), nullptr, nullptr, t});
      if (std::abs(r) <= 1e-9) continue;
      throw RunError(parts.eqs[k].range,
                     fmt::format("this equation does not hold in the interval from t = {} "
                                 "(residual {:.6g}): it mentions only discrete, bool or held "
                                 "variables, which are constant during an interval; tell it "
                                 "at an instant instead (in a when, every or method)",
                                 t, r));
    }
    parts.eqs = std::move(kept);
    scratch = std::move(kept_scratch);
  }
  // Discontinuities (solver/switches.h): abs, min, max, sign, floor, ceil, comparisons and
  // `?:` take the branch that holds now, and their switching functions end the interval.
  // The key is made of the frozen equations, so each pattern of branches is its own mode.
  {
    std::vector<double> y(d0 + n), rate(d0 + n, 0.0);
    for (size_t i = 0; i < n; ++i) {
      y[i] = model.vars[i].value;
      y[d0 + i] = model.vars[i].deriv;
      rate[i] = model.vars[i].deriv;
    }
    try {
      scratch = solver::freeze_switches(point_pool, scratch,
                                        solver::SwitchPoint{y, {}, {}, t, rate, on_boundary})
                    .exprs;
    } catch (const solver::DomainError&) {
      // A piecewise native asked for its piece off its domain (a terrain query off the
      // map, reached at a discontinuity restart, where no instant evaluated it): the
      // evaluation of the equations names the call and its object.
      EvalContext c = ctx();
      for (const auto& q : parts.eqs) {
        eval(*q.expr->a, *q.env, c);
        eval(*q.expr->b, *q.env, c);
      }
      throw;
    }
  }
  // The mode's DAE in its own slots (unknown k is unknowns[k], parameter k params[k]): the
  // model's equations, the links, the atoms' root functions, with the switches frozen on
  // the branches that hold now (their switching functions are root functions after the
  // atoms'; a root there restarts the interval: no instant).
  std::map<int, int> slot;
  for (size_t k = 0; k < unknowns.size(); ++k) slot[unknowns[k]] = static_cast<int>(k);
  struct Lowered {
    std::vector<int> params;
    solver::DaeSystem sys;
    solver::FrozenExprs frozen;
  };
  auto lower_system = [&](solver::ExprPool& pool) {
    Lowered low;
    std::map<int, int> pslot;
    auto value = [&](int v) {
      auto s = slot.find(v);
      if (s != slot.end()) return pool.var(s->second);
      auto p = pslot.find(v);
      if (p == pslot.end()) {
        p = pslot.emplace(v, static_cast<int>(low.params.size())).first;
        low.params.push_back(v);
      }
      return pool.param(p->second);
    };
    auto c = ctx();
    LowerContext lc{pool,
                    c,
                    value,
                    [&](int v) {
                      auto s = slot.find(v);
                      if (s == slot.end()) return pool.zero();  // a held variable
                      return pool.der(s->second);
                    },
                    value,
                    {}};
    auto& sys = low.sys;
    for (const auto& q : parts.eqs) {
      sys.residuals.push_back(
          pool.sub(lower(*q.expr->a, *q.env, lc), lower(*q.expr->b, *q.env, lc)));
    }
    // The links after the model's equations (residual k < parts.eqs.size() is equation k).
    for (int v : links) {
      int below = model.vars[static_cast<size_t>(v)].derivative_of;
      sys.residuals.push_back(pool.sub(pool.der(slot.at(below)), pool.var(slot.at(v))));
    }
    for (const auto& a : parts.atoms) {
      sys.roots.push_back(
          pool.sub(lower(*a.first->a, *a.second, lc), lower(*a.first->b, *a.second, lc)));
    }
    std::vector<double> y0(unknowns.size()), yp0(unknowns.size()), p0(low.params.size());
    for (size_t k = 0; k < unknowns.size(); ++k) {
      y0[k] = model.vars[static_cast<size_t>(unknowns[k])].value;
      yp0[k] = model.vars[static_cast<size_t>(unknowns[k])].deriv;
    }
    for (size_t k = 0; k < low.params.size(); ++k)
      p0[k] = model.vars[static_cast<size_t>(low.params[k])].value;
    // The atoms' root functions are frozen with the equations: an atom that jumps
    // (`floor(x) > 2`) is constant on each branch, and the restart at its switch judges
    // the guard on the new branch's right limit (an edge), where a root at the jump was
    // judged by the direction it jumped in (true at t = 2, where floor(x) = 2).
    std::vector<solver::ExprId> all = sys.residuals;
    const auto equations = static_cast<std::ptrdiff_t>(sys.residuals.size());
    all.insert(all.end(), sys.roots.begin(), sys.roots.end());
    low.frozen =
        solver::freeze_switches(pool, all, solver::SwitchPoint{y0, yp0, p0, t, {}, on_boundary});
    sys.residuals.assign(low.frozen.exprs.begin(), low.frozen.exprs.begin() + equations);
    sys.roots.assign(low.frozen.exprs.begin() + equations, low.frozen.exprs.end());
    for (auto g : low.frozen.switches) sys.roots.push_back(g);
    return low;
  };
  // The cache's key is that DAE built in a pool of its own (mode_keys, hash-consed), so a
  // mode is found again modulo renaming: a command's fresh locals (a `new` in a method),
  // or another object of the same class in the same state, make the same key. The key
  // also holds how many equations are the model's (they name the errors) and the links.
  std::vector<int> key;
  std::vector<int> key_params;  // the parameters, in the order the lowering meets them
  {
    Lowered canon = lower_system(mode_keys);
    key_params = canon.params;
    for (auto r : canon.sys.residuals) key.push_back(r.index);
    key.push_back(-1);
    for (auto r : canon.sys.roots) key.push_back(r.index);
    key.push_back(-1);
    key.push_back(static_cast<int>(unknowns.size()));
    key.push_back(static_cast<int>(canon.params.size()));
    key.push_back(static_cast<int>(parts.eqs.size()));
    key.push_back(static_cast<int>(canon.frozen.switches.size()));
    key.insert(key.end(), canon.frozen.sides.begin(), canon.frozen.sides.end());
    key.push_back(-1);
    for (int v : links) key.push_back(slot.at(v));
  }
  auto it = modes.find(key);
  if (it != modes.end()) {
    Mode& m = *it->second;
    m.last_used = ++mode_uses;
    // The same DAE over this interval's variables.
    for (size_t k = 0; k < unknowns.size(); ++k) m.unknowns[k] = unknowns[k];
    m.links = links;
    m.params = key_params;
    m.atoms = parts.atoms;
    m.envs = parts.envs;
    // A reduced mode met again (after an event, or restarted for a re-selection): its
    // states are chosen afresh if the current choice is poor here.
    if (m.reduction) reselect_if_due(m, false);
    return m;
  }
  poll_interrupt();
  ++stats.modes_compiled;
  evict_modes();
  auto mode = std::make_unique<Mode>();
  mode->last_used = ++mode_uses;
  mode->pool = std::make_unique<solver::ExprPool>();
  mode->unknowns = unknowns;
  mode->atoms = parts.atoms;
  mode->envs = parts.envs;
  auto& pool = *mode->pool;
  Lowered own = lower_system(pool);
  mode->params = own.params;
  solver::DaeSystem sys = own.sys;
  mode->links = links;
  mode->switches = own.frozen.switches.size();
  mode->switch_sides = own.frozen.sides;
  mode->switch_roots = own.frozen.switches;
  if (unknowns.empty()) {
    // Nothing to integrate: a clock variable carries IDA (and the roots) to the next event.
    mode->unknowns.push_back(-1);
    sys.residuals.push_back(pool.sub(pool.der(0), pool.one()));
  }
  if (sys.residuals.size() != mode->unknowns.size()) {
    std::vector<std::vector<int>> inc;
    for (auto r : sys.residuals) {
      auto i = solver::incidence(pool, r);
      std::vector<int> u = i.vars;
      u.insert(u.end(), i.ders.begin(), i.ders.end());
      inc.push_back(u);
    }
    auto sr = solver::analyze_structure(static_cast<int>(mode->unknowns.size()), inc);
    std::vector<int> eq_idx = sys.residuals.size() > mode->unknowns.size()
                                  ? sr.overdetermined_equations
                                  : sr.underdetermined_equations;
    std::vector<int> var_idx = sys.residuals.size() > mode->unknowns.size()
                                   ? sr.overdetermined_variables
                                   : sr.underdetermined_variables;
    std::string names;
    for (int k : var_idx)
      names += (names.empty() ? "" : ", ") +
               model.vars[static_cast<size_t>(mode->unknowns[static_cast<size_t>(k)])].path;
    RunError err(parts.eqs.empty() ? lang::SourceRange{} : parts.eqs[0].range,
                 fmt::format("{} system in the interval from t = {}: {} equations for {} "
                             "unknowns (variables {{{}}})",
                             sys.residuals.size() > mode->unknowns.size() ? "over-determined"
                                                                          : "under-determined",
                             t, sys.residuals.size(), mode->unknowns.size(), names));
    for (int k : eq_idx) {
      if (static_cast<size_t>(k) < parts.eqs.size())
        err.notes.push_back({parts.eqs[static_cast<size_t>(k)].range, "equation involved"});
    }
    throw err;
  }
  // IDA handles index 1; a higher-index mode (a position constraint with no algebraic
  // variable to absorb it, as in the plain Cartesian pendulum) is reduced to index 1
  // (docs/index_reduction.md); what the reduction cannot handle is reported by name.
  auto index = solver::check_structural_index(pool, sys.residuals);
  if (!index.index_at_most_one) {
    std::string why;
    try {
      reduce_mode(*mode, parts, sys.residuals, sys.roots);
      Mode& m = *modes.emplace(key, std::move(mode)).first->second;
      stats.modes_live_peak = std::max(stats.modes_live_peak, static_cast<long>(modes.size()));
      return m;
    } catch (const solver::IndexReductionError& e) {
      why = e.what();
      // Name the equations it names (the model's; the links are x' = Der(x)).
      index.equations.clear();
      for (int k : e.equations()) index.equations.push_back(k);
      index.variables.clear();
      for (int k : e.unknowns()) index.variables.push_back(k);
    } catch (const std::runtime_error& e) {
      throw RunError(parts.eqs.empty() ? lang::SourceRange{} : parts.eqs[0].range,
                     fmt::format("the equations of the interval from t = {} form a DAE of index "
                                 "2 or more, and its index reduction failed: {}",
                                 t, e.what()));
    }
    std::string names;
    for (int k : index.variables) {
      int v = mode->unknowns[static_cast<size_t>(k)];
      if (v >= 0) names += (names.empty() ? "" : ", ") + model.vars[static_cast<size_t>(v)].path;
    }
    lang::SourceRange first = parts.eqs.empty() ? lang::SourceRange{} : parts.eqs[0].range;
    for (int k : index.equations) {
      if (static_cast<size_t>(k) < parts.eqs.size()) {
        first = parts.eqs[static_cast<size_t>(k)].range;
        break;
      }
    }
    RunError err(first, fmt::format("the equations of the interval from t = {} form a DAE of "
                                    "index 2 or more (variables {{{}}}) that index reduction "
                                    "cannot handle: {}",
                                    t, names, why));
    for (int k : index.equations) {
      if (static_cast<size_t>(k) < parts.eqs.size())
        err.notes.push_back({parts.eqs[static_cast<size_t>(k)].range, "equation involved"});
    }
    throw err;
  }
  mode->residuals = sys.residuals;
  solver::IdaOptions io;
  io.rtol = opt.rtol;
  io.atol = {opt.atol};
  io.interrupt_poll = [this] { poll_interrupt(); };
  mode->ida = std::make_unique<solver::IntervalSolver>(pool, sys, io, mode->params.size());
  Mode& m = *modes.emplace(key, std::move(mode)).first->second;
  stats.modes_live_peak = std::max(stats.modes_live_peak, static_cast<long>(modes.size()));
  return m;
}

void Engine::Impl::evict_modes() {
  // Only between intervals: the mode of the interval that ended is not in use any more.
  stats.modes_evicted += evict_least_recent(
      modes, kMaxCachedModes, [](const auto& e) { return e.second->last_used; },
      [this](const auto& e) {
        // A new mode may take the freed memory: it is not the last interval's to go on with.
        if (last_interval_mode == e.second.get()) last_interval_mode = nullptr;
      });
}

std::string Engine::Impl::reduced_slot_name(const Mode& mode, solver::VarRef v) const {
  int var = mode.unknowns[static_cast<size_t>(v.unknown)];
  std::string name = var >= 0 ? model.vars[static_cast<size_t>(var)].path : "the clock";
  return name + std::string(static_cast<size_t>(v.order), '\'');
}

void Engine::Impl::reduce_mode(Mode& mode, const ModeParts& parts,
                               const std::vector<solver::ExprId>& residuals,
                               const std::vector<solver::ExprId>& roots) {
  auto& pool = *mode.pool;
  // The links x' = Der(x) are not given to the reduction as equations: the slot of x' is
  // declared the first derivative of x's slot (DaeInput::derivative_of), so the model's x'
  // is the reduction's own derivative of x, not a second unknown tied to it by an equation
  // (which doubled the reduced system's size and its Newton iterations per step).
  solver::DaeInput input{
      {residuals.begin(), residuals.begin() + static_cast<std::ptrdiff_t>(parts.eqs.size())},
      mode.unknowns.size(),
      std::vector<int>(mode.unknowns.size(), -1)};
  {
    std::map<int, int> slot;
    for (size_t k = 0; k < mode.unknowns.size(); ++k) slot[mode.unknowns[k]] = static_cast<int>(k);
    for (int v : mode.links) {
      int below = model.vars[static_cast<size_t>(v)].derivative_of;
      input.derivative_of[static_cast<size_t>(slot.at(v))] = slot.at(below);
    }
  }
  if (residuals.size() != parts.eqs.size() + mode.links.size()) {
    throw std::logic_error("reduce_mode: the residuals are not the equations and the links");
  }
  auto red = std::make_unique<solver::IndexReduction>(pool, input);
  if (!red->reduced()) {
    throw solver::IndexReductionError(
        "no equation needs differentiating, yet the structure "
        "check finds index 2 or more",
        {}, {});
  }
  mode.inputs = mode.unknowns.size();
  mode.input_roots = roots;
  mode.io.rtol = opt.rtol;
  mode.io.atol = {opt.atol};
  mode.io.interrupt_poll = [this] { poll_interrupt(); };
  // The error test over the chosen states only; the interval runner projects each returned
  // point onto the equations (docs/index_reduction.md, "Error control and the output values").
  mode.io.suppress_algebraic = true;
  mode.reduction = std::move(red);
  try {
    std::vector<double> values = reduced_values(mode);
    std::vector<double> p(mode.params.size());
    for (size_t k = 0; k < mode.params.size(); ++k)
      p[k] = model.vars[static_cast<size_t>(mode.params[k])].value;
    mode.selection = mode.reduction->select(values, p, t);
    build_reduced(mode);
  } catch (...) {
    mode.reduction.reset();
    mode.unknowns.resize(mode.inputs);
    throw;
  }
  // What --stats shows: the equations differentiated and the states chosen.
  const auto& diff = mode.reduction->structure().equation_differentiations;
  std::string eqs_text;
  for (size_t e = 0; e < diff.size(); ++e) {
    if (diff[e] == 0) continue;
    // Equation e is the model's (the links are no equations of the reduction).
    eqs_text +=
        fmt::format("{}{} ({}x)", eqs_text.empty() ? "" : ", ", where(parts.eqs[e].range), diff[e]);
  }
  std::string states;
  for (auto v : mode.reduced.states)
    states += (states.empty() ? "" : ", ") + reduced_slot_name(mode, v);
  stats.reductions.push_back(
      fmt::format("index reduction at t = {}: differentiated {}; "
                  "states {{{}}}",
                  t, eqs_text, states));
}

void Engine::Impl::build_reduced(Mode& mode) {
  auto& pool = *mode.pool;
  if (mode.ida) {
    // Keep the system of the selection left, for a re-selection back to it.
    if (mode.compiled.size() >= kMaxCompiledSelections) mode.compiled.erase(mode.compiled.begin());
    mode.compiled.push_back({mode.built, std::move(mode.reduced), mode.residuals, mode.switch_roots,
                             std::move(mode.ida)});
  }
  auto hit =
      std::find_if(mode.compiled.begin(), mode.compiled.end(),
                   [&](const Mode::CompiledSelection& c) { return c.selection == mode.selection; });
  if (hit != mode.compiled.end()) {
    mode.reduced = std::move(hit->reduced);
    mode.residuals = std::move(hit->residuals);
    mode.switch_roots = std::move(hit->switch_roots);
    mode.ida = std::move(hit->ida);
    mode.compiled.erase(hit);
  } else {
    mode.reduced = mode.reduction->build(mode.selection);
    auto& sys = mode.reduced.system;
    sys.roots.clear();
    for (auto g : mode.input_roots) sys.roots.push_back(mode.reduced.rewrite(pool, g));
    mode.switch_roots.assign(sys.roots.end() - static_cast<std::ptrdiff_t>(mode.switches),
                             sys.roots.end());
    mode.residuals = sys.residuals;
    mode.ida = std::make_unique<solver::IntervalSolver>(pool, sys, mode.io, mode.params.size());
  }
  mode.built = mode.selection;
  mode.unknowns.resize(mode.inputs);
  mode.unknowns.resize(mode.reduced.size(), kReducedSlot);
}

std::vector<double> Engine::Impl::reduced_values(const Mode& mode) {
  const auto& red = *mode.reduction;
  std::vector<double> y(mode.inputs), yp(mode.inputs);
  for (size_t k = 0; k < mode.inputs; ++k) {
    int v = mode.unknowns[k];
    y[k] = v < 0 ? t : model.vars[static_cast<size_t>(v)].value;
    yp[k] = v < 0 ? 1.0 : model.vars[static_cast<size_t>(v)].deriv;
  }
  std::vector<double> values = red.values_from_input(y, yp);
  // The higher derivatives the model does not hold, from the last step when the mode
  // restarts at its time (a re-selection); else 0, and IDACalcIC computes them.
  if (mode.values_t == t && mode.values.size() == values.size()) {
    auto vars = red.variables();
    for (size_t w = 0; w < values.size(); ++w) {
      if (vars[w].order >= 2 || static_cast<size_t>(vars[w].unknown) >= mode.inputs)
        values[w] = mode.values[w];
    }
  }
  return values;
}

void Engine::Impl::reduced_start_point(const Mode& mode, std::vector<double>& y,
                                       std::vector<double>& yp) {
  std::vector<double> values = reduced_values(mode);
  y.assign(mode.reduced.size(), 0.0);
  yp.assign(mode.reduced.size(), 0.0);
  mode.reduced.to_point(values, y, yp);
}

void Engine::Impl::reduced_copy_back(Mode& mode) {
  const auto& red = *mode.reduction;
  mode.values.assign(red.variables().size(), 0.0);
  mode.reduced.from_point(mode.ida->y(), mode.ida->yp(), mode.values);
  mode.values_t = mode.ida->t();
  for (size_t k = 0; k < mode.inputs; ++k) {
    int v = mode.unknowns[k];
    if (v < 0) continue;
    Variable& x = model.vars[static_cast<size_t>(v)];
    // Working variable k is input slot k; a derivative variable's slot (x') is order 1 of
    // x's, so its own derivative is the next order of that base.
    x.value = mode.values[k];
    solver::VarRef at = red.variables()[k];
    int d = red.variable({at.unknown, at.order + 1});
    x.deriv = d >= 0 ? mode.values[static_cast<size_t>(d)] : 0.0;
  }
}

double Engine::Impl::reduced_check_time(const Mode& mode, double tout) const {
  double h = std::abs(mode.ida->current_step());
  // Before the first step IDA has no step size: after as many of its largest first steps.
  double check = t + kReselectCheckSteps * (h > 0.0 ? h : kIdaFirstStepFraction * (tout - t));
  // Not a check a rounding error before the output time.
  return check < tout - kSameTime * std::max(1.0, std::abs(tout)) ? check : tout;
}

bool Engine::Impl::reselect_if_due(Mode& mode, bool at_step) {
  std::vector<double> p(mode.params.size());
  for (size_t k = 0; k < mode.params.size(); ++k)
    p[k] = model.vars[static_cast<size_t>(mode.params[k])].value;
  std::vector<double> values = at_step ? mode.values : reduced_values(mode);
  const auto& red = *mode.reduction;
  double now = red.growth(mode.selection, values, p, t);
  if (!(now > kRuntimeReselectGrowth)) return false;
  solver::DummySelection fresh = red.select(values, p, t);
  if (fresh == mode.selection) return false;
  if (!(now > kRuntimeReselectGrowth * std::max(1.0, red.growth(fresh, values, p, t))))
    return false;
  if (at_step) return true;  // the restart selects (mode_for), at the same values
  mode.selection = fresh;
  build_reduced(mode);
  ++stats.reselections;
  return true;
}

}  // namespace hcc::runtime
