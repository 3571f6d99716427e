// The interval phase: making the state consistent with the interval's mode (built by
// mode_builder.cc; Newton repair), settling the plain bools and watchers on the right
// limit, holding still states, the probe for edges decided by a higher derivative, and
// integrating to a root, a switch, a timer or the end.
#include <limits>
#include "runtime/engine_impl.h"
#include "runtime/root_filter.h"
#include "solver/domain_error.h"
#include "solver/switches.h"

namespace hcc::runtime {

namespace {

// Whether a comparison's two sides are equal to rounding (kRoundingTolerance).
bool within_rounding(double lhs, double rhs) {
  return lhs == rhs ||
         std::abs(lhs - rhs) <= kRoundingTolerance * (1.0 + std::abs(lhs) + std::abs(rhs));
}

}  // namespace

bool Engine::Impl::repair_with_newton(const ModeParts& parts, Mode& mode) {
  if (mode.reduction) return false;  // its unknowns are not the model's (IDACalcIC only)
  size_t n = nvars();
  const size_t d0 = deriv_base();
  std::vector<solver::ExprId> res;
  for (const auto& q : parts.eqs) res.push_back(lower_interval_equation(q));
  for (int v : mode.links) {
    int below = model.vars[static_cast<size_t>(v)].derivative_of;
    res.push_back(point_pool.sub(point_pool.var(static_cast<int>(d0) + below), point_pool.var(v)));
  }
  const auto& differential = mode.ida->differential();
  std::vector<int> unk;
  for (size_t k = 0; k < mode.unknowns.size(); ++k) {
    int v = mode.unknowns[k];
    if (v < 0) continue;
    unk.push_back(k < differential.size() && differential[k] ? static_cast<int>(d0) + v : v);
  }
  std::sort(unk.begin(), unk.end());
  try {
    solver::PointSolver ps(point_pool, res, unk);
    std::vector<double> y(d0 + n), left(n);
    for (size_t i = 0; i < n; ++i) {
      y[i] = model.vars[i].value;
      y[d0 + i] = model.vars[i].deriv;
      left[i] = model.vars[i].value;
    }
    if (!ps.solve(y.data(), nullptr, left.data(), t).ok()) return false;
    for (int s : unk) {
      if (static_cast<size_t>(s) >= d0) {
        model.vars[static_cast<size_t>(s) - d0].deriv = y[static_cast<size_t>(s)];
      } else {
        model.vars[static_cast<size_t>(s)].value = y[static_cast<size_t>(s)];
      }
    }
    return true;
  } catch (const solver::StructureError&) {
    return false;
  }
}

void Engine::Impl::collect_settled(ModeParts& parts) {
  for (int pass = 0;; ++pass) {
    parts = ModeParts{};
    for (const auto& p : persistent) {
      if (!alive(p.job.scope)) continue;
      // A sleeper's guards stay false through the interval (their witnesses read only
      // discrete variables): only its live atoms (dormant.cc).
      if (p.dormant) {
        collect_sleeper(p, parts);
      } else {
        collect(p.job, parts);
      }
    }
    // The rates on the right limit: states the mode does not move are held, algebraic
    // variables move as its equations say. The asks collect judged saw the rates before;
    // if these differ, collect again (below).
    std::vector<double> rates(nvars());
    for (size_t i = 0; i < nvars(); ++i) rates[i] = model.vars[i].deriv;
    // (A held variable that an equation needs is algebraic here: interval_unknowns.)
    const std::set<int> needed_held = interval_unknowns(parts.eqs).needed_held;
    hold_still_states(parts, needed_held);
    algebraic_rates(parts, needed_held);
    // Beyond the noise of algebraic_rates' forward difference (a step of 1e-7 relative).
    constexpr double kRateNoise = 1e-6;
    bool rates_changed = false;
    for (size_t i = 0; i < nvars(); ++i) {
      double d = model.vars[i].deriv;
      rates_changed = rates_changed || std::abs(rates[i] - d) > kRateNoise * (1.0 + std::abs(d));
    }
    bools.clear();
    for (const auto& [e, env] : parts.bool_tells) bool_tell(*e, env, false);
    std::vector<double> next = told_bool_values(true);
    bool changed = false;
    for (size_t i = 0; i < nvars(); ++i) {
      Variable& v = model.vars[i];
      if (v.type != lang::TypeKind::kBool || v.discrete) continue;
      double want = next[i] >= 0 ? next[i] : 0.0;
      if (want != v.value) {
        v.value = want;
        v.left = want;
        changed = true;
      }
    }
    if (!changed && !rates_changed) {
      // A discrete bool keeps its value through the interval: one told a different value
      // on this right limit (`b = x > 1` with x reset onto 1 and rising: false at the
      // instant, true here) changes at an instant at t+ (an edge, interval_phase), else
      // it kept the instant's value for ever (the comparison's root function starts at
      // zero and never crosses).
      discrete_bool_edges.clear();
      for (size_t i = 0; i < nvars(); ++i) {
        const Variable& v = model.vars[i];
        if (v.type == lang::TypeKind::kBool && v.discrete && next[i] >= 0 && next[i] != v.value)
          discrete_bool_edges.push_back(v.path);
      }
      return;
    }
    if (pass > kMaxSettleRounds)
      throw RunError(
          {}, fmt::format("at t = {}: boolean variables do not settle at the start of the interval",
                          t));
  }
}

void Engine::Impl::add_watcher_atoms(ModeParts& parts) {
  for (const auto& w : watchers) {
    if (alive(w.scope) && !w.done) {
      parts.envs.push_back(w.env);
      for_each_atom(*w.cond, [&](const Expr& a) { parts.atoms.push_back({&a, w.env.get()}); });
    }
  }
}

void Engine::Impl::hold_still_states(const ModeParts& parts, const std::set<int>& needed_held) {
  std::set<int> moving;
  std::function<void(const Expr&, const Env&)> walk = [&](const Expr& e, const Env& env) {
    if (e.kind == ExprKind::kDerivative) {
      auto c = ctx();
      try {
        Ref r = resolve(*e.a, env, c);
        // x and the variables of its derivatives (x', ...) move together.
        for (int v = r.kind == Ref::kVar ? r.var : -1; v >= 0;
             v = model.vars[static_cast<size_t>(v)].derivative_var) {
          moving.insert(v);
        }
      } catch (const RunError&) {
      }
      return;
    }
    for (const auto* x : {e.a.get(), e.b.get(), e.c.get()}) {
      if (x) walk(*x, env);
    }
    for (const auto& a : e.args) walk(*a.value, env);
  };
  for (const auto& q : parts.eqs) walk(*q.expr, *q.env);
  for (size_t i = 0; i < nvars(); ++i) {
    Variable& v = model.vars[i];
    if (moving.count(static_cast<int>(i)) || needed_held.count(static_cast<int>(i))) continue;
    if (v.has_derivative) v.deriv = 0.0;
    if (v.derivative_of >= 0) v.value = 0.0;  // the rate of a held variable
  }
}

void Engine::Impl::algebraic_rates(const ModeParts& parts, const std::set<int>& needed_held) {
  size_t n = nvars();
  const size_t d0 = deriv_base();
  std::vector<solver::ExprId> res;
  std::set<int> unknown, algebraic;
  for (const auto& q : parts.eqs) {
    auto r = lower_interval_equation(q);
    res.push_back(r);
    for (int s : point_vars(r)) {
      if (static_cast<size_t>(s) >= d0) {
        unknown.insert(s);  // a derivative
        continue;
      }
      const Variable& v = model.vars[static_cast<size_t>(s)];
      if (v.discrete || v.type == lang::TypeKind::kBool) continue;
      if (v.has_derivative && !needed_held.count(s)) continue;
      unknown.insert(s);
      algebraic.insert(s);
    }
  }
  if (algebraic.empty()) return;
  std::vector<int> unk(unknown.begin(), unknown.end());
  const PointPlan* plan = point_plan(res, unk, nullptr);
  if (plan == nullptr) return;  // not square here: IDA's repair will say what is wrong
  const double h = 1e-7 * (1.0 + std::abs(t));
  std::vector<double> y0(d0 + n), y1(d0 + n), left(n);
  for (size_t i = 0; i < n; ++i) {
    y0[i] = model.vars[i].value;
    y0[d0 + i] = model.vars[i].deriv;
    y1[i] = y0[i] + (model.vars[i].has_derivative ? h * model.vars[i].deriv : 0.0);
    y1[d0 + i] = y0[d0 + i];
    left[i] = y0[i];
  }
  if (!solve_plan(*plan, y0.data(), nullptr, left.data(), t).ok()) return;
  for (size_t i = 0; i < n; ++i) left[i] = y1[i];
  for (int s : algebraic) y1[static_cast<size_t>(s)] = y0[static_cast<size_t>(s)];
  if (!solve_plan(*plan, y1.data(), nullptr, left.data(), t + h).ok()) return;
  for (int s : algebraic) {
    auto i = static_cast<size_t>(s);
    model.vars[i].deriv = (y1[i] - y0[i]) / h;
  }
}

// An IDA failure with its likely culprit: equations whose residual is not finite at the
// last state (a singularity), else the unknowns with the largest weighted local error
// estimates and the equations that mention them; a huge value suggests a blow-up.
RunError Engine::Impl::ida_failure(const solver::IdaError& e, const ModeParts& parts,
                                   const Mode& mode, const std::vector<double>& p) {
  auto& ida = *mode.ida;
  auto yy = ida.y(), yyp = ida.yp();
  solver::EvalPoint at{yy.data(), yyp.data(), p.data(), ida.t()};
  auto name_of = [&](size_t k) {
    if (mode.reduction) return reduced_slot_name(mode, mode.reduced.slot_variable[k]);
    int v = mode.unknowns[k];
    return v < 0 ? std::string("the clock") : model.vars[static_cast<size_t>(v)].path;
  };
  // The model equation of residual j (a reduced mode's residuals are its equations and
  // their derivatives), or parts.eqs.size() for a link or a clock.
  auto equation_of = [&](size_t j) {
    size_t k = j;
    if (mode.reduction) {
      int o = mode.reduced.equations[j].original;
      k = o < 0 ? parts.eqs.size() : static_cast<size_t>(o);
    }
    return std::min(k, parts.eqs.size());
  };
  auto add_once = [](std::vector<size_t>& to, size_t k) {
    if (std::find(to.begin(), to.end(), k) == to.end()) to.push_back(k);
  };
  std::vector<size_t> bad_eqs;
  for (size_t j = 0; j < mode.residuals.size(); ++j) {
    size_t k = equation_of(j);
    if (k < parts.eqs.size() && !std::isfinite(solver::evaluate(*mode.pool, mode.residuals[j], at)))
      add_once(bad_eqs, k);
  }
  std::vector<double> err = ida.weighted_local_errors();
  std::vector<size_t> order(err.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  // Rank by the error estimates when IDA has them and they tell (not after too many
  // steps, each of which passed its error test); else by how fast each unknown changes
  // (an unknown running to a singularity has by far the largest rate).
  double max_err = 0.0;
  for (double x : err) max_err = std::max(max_err, x);
  const bool by_error = max_err >= 1e-3 && e.flag_name() != "IDA_TOO_MUCH_WORK";
  auto score = [&](size_t k) { return by_error ? err[k] : std::abs(yyp[k]); };
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return score(a) > score(b); });
  if (order.size() > 3) order.resize(3);
  bool blow_up = false;
  std::string worst;
  std::set<std::string> named;  // a reduced mode can hold x' twice (x' and d/dt x)
  for (size_t k : order) {
    if (!named.insert(name_of(k)).second) continue;
    worst += fmt::format("{}{} = {:.6g} (rate {:.3g})", worst.empty() ? "" : ", ", name_of(k),
                         yy[k], yyp[k]);
    if (std::abs(yy[k]) > kBlowUpSize || std::abs(yyp[k]) > kBlowUpSize) blow_up = true;
  }
  if (order.size() > 1) order.resize(1);  // the culprit equations: those of the worst one
  // The equations that mention the worst unknowns (value or derivative).
  std::vector<size_t> culprits = bad_eqs;
  if (culprits.empty()) {
    for (size_t j = 0; j < mode.residuals.size(); ++j) {
      size_t k = equation_of(j);
      if (k >= parts.eqs.size()) continue;
      auto inc = solver::incidence(*mode.pool, mode.residuals[j]);
      bool mentions = false;
      for (size_t u : order) {
        int slot = static_cast<int>(u);
        mentions = mentions || std::binary_search(inc.vars.begin(), inc.vars.end(), slot) ||
                   std::binary_search(inc.ders.begin(), inc.ders.end(), slot);
      }
      if (mentions) add_once(culprits, k);
    }
  }
  std::string cause =
      !bad_eqs.empty()
          ? "likely a singularity: the equation shown is not finite there (a division by "
            "zero, or the log or square root of a negative number?)"
      : blow_up ? "likely a singularity or a blow-up: a value or its rate grows without bound"
                : "likely a singularity, a discontinuity the engine does not see (a native "
                  "function's pieces) or a very fast change";
  lang::SourceRange where = culprits.empty()
                                ? (parts.eqs.empty() ? lang::SourceRange{} : parts.eqs[0].range)
                                : parts.eqs[culprits[0]].range;
  RunError err_out(
      where,
      fmt::format("the interval solve failed at t = {} ({}); {}{}", e.time(), e.what(), cause,
                  worst.empty() ? "" : fmt::format("; the unknowns changing fastest: {}", worst)));
  for (size_t i = 1; i < culprits.size() && i < kMaxNotes; ++i) {
    err_out.notes.push_back({parts.eqs[culprits[i]].range, "also involved"});
  }
  return err_out;
}

bool Engine::Impl::judge_on_right_limit(Watcher& w) {
  const bool right = guard_right(*w.cond, *w.env);
  if (w.kind == Watcher::kEvery) w.last = right;
  if (!right || w.at_instant || w.fired_now) return false;
  w.pending = true;
  return true;
}

void Engine::Impl::copy_back(Mode& mode) {
  if (mode.reduction) return reduced_copy_back(mode);
  auto yy = mode.ida->y();
  auto yyp = mode.ida->yp();
  for (size_t k = 0; k < mode.unknowns.size(); ++k) {
    int v = mode.unknowns[k];
    if (v < 0) continue;
    model.vars[static_cast<size_t>(v)].value = yy[k];
    model.vars[static_cast<size_t>(v)].deriv = yyp[k];
  }
}

bool Engine::Impl::probe_higher_order_edges(Mode& mode, double stop) {
  probed_directions.clear();
  // The watchers found flat at the interval's start (interval_phase, with the right
  // limit's rates), and their atoms on the boundary.
  std::vector<Watcher*> undecided;
  struct FlatAtom {
    Atom atom;
    double g;      // lhs - rhs at the start
    double terms;  // |lhs| + |rhs| at the start (the rounding's scale)
  };
  std::vector<FlatAtom> flat_atoms;
  for (auto& w : watchers) {
    if (!w.flat_at_start || w.kind == Watcher::kWatching || w.done || !alive(w.scope)) continue;
    w.flat_at_start = false;
    undecided.push_back(&w);
    for_each_atom(*w.cond, [&](const Expr& a) {
      EvalContext c{model, &natives, t, false, nullptr, nullptr};
      double lhs = eval(*a.a, *w.env, c), rhs = eval(*a.b, *w.env, c);
      if (within_rounding(lhs, rhs))
        flat_atoms.push_back({Atom{&a, &*w.env}, lhs - rhs, std::abs(lhs) + std::abs(rhs)});
    });
  }
  if (undecided.empty()) return false;
  // No probe (no time to the stop, or IDA cannot step): judged on the right limit's
  // value as the other watchers were.
  auto judge_here = [&] {
    bool edge = false;
    for (Watcher* w : undecided) edge = judge_on_right_limit(*w) || edge;
    return edge;
  };
  auto& ida = *mode.ida;
  const std::vector<double> y0(ida.y().begin(), ida.y().end());
  const std::vector<double> yp0(ida.yp().begin(), ida.yp().end());
  const double t0 = t;
  // Far enough for a second-order change to stand above rounding (y'' dt^2 / 2 ~ 5e-13 for
  // y'' = 1), far below any event spacing the run resolves.
  const double dt = std::min(kEdgeProbeTime * (1.0 + std::abs(t0)), 0.5 * (stop - t0));
  if (!(dt > 0.0)) return judge_here();
  // An interval that went on without IDAReInit has IDA ahead of t0 already: the probe
  // starts it afresh at t0 (it restarts IDA there afterwards in any case).
  if (ida.current_time() > t0) {
    count_ida(mode);
    init_ida(mode, t0, y0, yp0);
  }
  ida.set_stop_time(t0 + dt);
  try {
    ida.advance(t0 + dt);
  } catch (const solver::IdaError&) {
    // The probe cannot step: the interval itself will meet the failure and report it.
    count_ida(mode);
    init_ida(mode, t0, y0, yp0);
    ida.set_stop_time(stop);
    return judge_here();
  }
  // The probe's point: values and rates (a condition on x' reads the rate), restored after.
  std::vector<double> saved(nvars()), saved_rates(nvars());
  for (size_t i = 0; i < nvars(); ++i) {
    saved[i] = model.vars[i].value;
    saved_rates[i] = model.vars[i].deriv;
  }
  const std::vector<double> saved_mode_values = mode.values;
  const double saved_values_t = mode.values_t;
  copy_back(mode);
  // The side each flat atom moves to, by how it changed over the probe (it started on its
  // boundary, within rounding): the probe judges the condition by these directions, and
  // the edge instant at t+ too, as a first-order atom by its slope, so that the condition
  // that fired holds there and its watcher does not find a new edge at the next
  // interval's start. An atom that did not change beyond the rounding of its terms does
  // not move (x = 0.1 + 0.2 - 0.3 at rest, 5.6e-17 above 0): it is exactly on its
  // boundary (`x > 0` does not hold, `x >= 0` does). A change of the third order (-t^3/3:
  // 3e-19 over the probe) is a move.
  std::map<Atom, RootAtom> judged;
  for (const auto& [a, g0, terms0] : flat_atoms) {
    EvalContext c{model, &natives, ida.t(), false, nullptr, nullptr};
    const double lhs = eval(*a.first->a, *a.second, c), rhs = eval(*a.first->b, *a.second, c);
    const double change = (lhs - rhs) - g0;
    const double noise =
        4.0 * std::numeric_limits<double>::epsilon() * (std::abs(lhs) + std::abs(rhs) + terms0);
    const int direction = std::abs(change) <= noise ? 0 : (change > 0.0 ? 1 : -1);
    judged[a] = {lhs - rhs, direction, direction != 0};
    probed_directions[a] = direction;
  }
  std::vector<bool> later;
  for (Watcher* w : undecided) {
    EvalContext c{model, &natives, ida.t(), false, nullptr, nullptr};
    c.zero_atoms = &judged;
    later.push_back(eval_bool(*w->cond, *w->env, c));
  }
  for (size_t i = 0; i < nvars(); ++i) {
    model.vars[i].value = saved[i];
    model.vars[i].deriv = saved_rates[i];
  }
  mode.values = saved_mode_values;
  mode.values_t = saved_values_t;
  count_ida(mode);
  init_ida(mode, t0, y0, yp0);
  ida.set_stop_time(stop);
  bool edge = false;
  for (size_t k = 0; k < undecided.size(); ++k) {
    Watcher& w = *undecided[k];
    if (later[k] && !w.at_instant && !w.fired_now) {
      w.pending = true;
      edge = true;
    }
    if (w.kind == Watcher::kEvery) w.last = later[k];
  }
  return edge;
}

void Engine::Impl::init_ida(Mode& mode, double t0, std::span<const double> y,
                            std::span<const double> yp) {
  mode.ida->init(t0, y, yp);
  mode.steps_counted = mode.residual_evals_counted = 0;
  ++stats.ida_inits;
}

void Engine::Impl::count_ida(Mode& mode) {
  auto s = mode.ida->stats();
  stats.ida_steps += s.steps - mode.steps_counted;
  stats.residual_evals += s.residual_evals - mode.residual_evals_counted;
  mode.steps_counted = s.steps;
  mode.residual_evals_counted = s.residual_evals;
}

std::map<Atom, int> Engine::Impl::interval_phase(double stop) {
  ++stats.intervals;
  probed_directions.clear();
  for (auto& v : model.vars) v.left = v.value;
  // Closed world within the interval too: a plain bool holds only while an active
  // agent tells it. Collect, set the bools, and collect again until they settle. Then the
  // watchers are judged on this right limit: a `watching` whose condition holds aborts
  // its body (and the interval is collected again without it); a `when` or `every`
  // whose condition is false at the instant and true here fires at an instant of its own
  // at t+ (edge_after), before any time passes.
  ModeParts parts;
  // The algebraic rates computed for these judgments (algebraic_rates) are for them only:
  // IDA starts from the rates it had.
  std::vector<double> rates_before(nvars());
  for (size_t i = 0; i < nvars(); ++i) rates_before[i] = model.vars[i].deriv;
  // They are kept aside for a start that fails on them (below).
  std::vector<double> computed_rates(nvars());
  auto restore_algebraic_rates = [&] {
    for (size_t i = 0; i < rates_before.size(); ++i) {
      Variable& v = model.vars[i];
      computed_rates[i] = v.deriv;
      if (!v.discrete && !v.has_derivative && v.type != lang::TypeKind::kBool)
        v.deriv = rates_before[i];
    }
  };
  for (int round = 0;; ++round) {
    if (round > kMaxSettleRounds)
      throw RunError({}, fmt::format("at t = {}: the watchers do not settle at the start of "
                                     "the interval",
                                     t));
    edge_causes.clear();
    collect_settled(parts);
    bool aborted = false;
    for (auto& w : watchers) {
      if (w.kind != Watcher::kWatching || w.done || !alive(w.scope)) continue;
      if (guard_right(*w.cond, *w.env)) {
        // At a restart at a switch (no instant since time advanced) a guard that turns true
        // is an event, as a root's: the instant at t+ aborts the body, and a `when` in it
        // on the same guard fires there (aborted on the right limit, the `when` was lost).
        if (after_switch_restart && !w.at_instant) {
          edge_causes.push_back(where(w.cond->range));
          continue;
        }
        w.target->aborted = true;
        w.done = true;
        aborted = true;
      }
    }
    if (!aborted) break;
    // A wait inside what was aborted makes no instant: the interval runs to the next live
    // one instead.
    std::erase_if(timers, [](const auto& kv) { return !alive(kv.second.scope); });
    stop = timers.empty() ? opt.t_end : std::min(opt.t_end, timers.begin()->first);
  }
  edge_causes.insert(edge_causes.end(), discrete_bool_edges.begin(), discrete_bool_edges.end());
  bool edge = !edge_causes.empty();
  for (auto& w : watchers) {
    w.flat_at_start = false;
    if (w.kind == Watcher::kWatching || w.done || !alive(w.scope)) continue;
    // A condition with an atom on its boundary that does not move at first order is
    // decided by the probe of the interval (probe_higher_order_edges), not here: judged
    // on its value here, `x' == 0` with x' = t - 1 held at t+ and fired again.
    for_each_atom(*w.cond, [&](const Expr& a) {
      EvalContext c{model, &natives, t, false, nullptr, nullptr};
      double lhs = eval(*a.a, *w.env, c), rhs = eval(*a.b, *w.env, c);
      if (within_rounding(lhs, rhs) && slope(a, *w.env) == 0.0) w.flat_at_start = true;
    });
    if (w.flat_at_start) continue;
    edge = judge_on_right_limit(w) || edge;
  }
  std::erase_if(watchers, [](const Watcher& w) { return w.done || !alive(w.scope); });
  // The instant at t+ judges each comparison on its boundary here by the direction it
  // moves in (an equality that moves is leaving: false), as a root's, while nothing at
  // that instant changes what it reads; a reset onto a boundary is judged on its value.
  // The directions are taken now, with the right limit's rates (the algebraic ones are
  // restored below for IDA), for an edge found here or by the probe of the interval; the
  // probe adds the atoms it decided. (Marked after the probe with the restored rates,
  // `z > 0` of z = 50 (t - 1)^2 was judged on its value 0 at the probe's instant, and
  // the two edges re-fired each other.)
  std::map<Atom, RootAtom> right_marks;
  {
    auto mark = [&](const Expr& a, const Env& env) {
      EvalContext c{model, &natives, t, false, nullptr, nullptr};
      double lhs = eval(*a.a, env, c), rhs = eval(*a.b, env, c);
      if (std::abs(lhs - rhs) > kBoundaryTolerance * (1.0 + std::abs(lhs) + std::abs(rhs))) return;
      double sl = slope(a, env);
      if (sl != 0.0 && on_boundary(lhs, rhs, sl, t))
        right_marks[{&a, &env}] = {lhs - rhs, sl > 0 ? 1 : -1, true};
    };
    for (const auto& a : parts.atoms) mark(*a.first, *a.second);
    for (const auto& w : watchers) {
      if (alive(w.scope) && !w.done)
        for_each_atom(*w.cond, [&](const Expr& a) { mark(a, *w.env); });
    }
  }
  auto begin_edge_instant = [&]() {
    zero_atoms = right_marks;
    right_roots.clear();
    for (const auto& [a, direction] : probed_directions) {
      if (zero_atoms.count(a)) continue;
      EvalContext c{model, &natives, t, false, nullptr, nullptr};
      const double g = eval(*a.first->a, *a.second, c) - eval(*a.first->b, *a.second, c);
      zero_atoms[a] = {g, direction, true};
    }
    edge_after = true;
  };
  if (edge) {
    begin_edge_instant();
    restore_algebraic_rates();
    return {};
  }
  restore_algebraic_rates();
  add_watcher_atoms(parts);
  // The roots of the instant just past: their values carry the root's location error, so
  // the root filter below may take a crossing right after the start for g catching up.
  const std::map<Atom, RootAtom> last_roots = right_roots;
  zero_atoms.clear();
  right_roots.clear();
  last_interval_equations.clear();
  for (const auto& q : parts.eqs) last_interval_equations.insert({q.expr, q.env.get()});
  Mode& mode = mode_for(parts);
  std::vector<double> p(mode.params.size()), y(mode.unknowns.size()), yp(mode.unknowns.size());
  for (size_t k = 0; k < mode.params.size(); ++k)
    p[k] = model.vars[static_cast<size_t>(mode.params[k])].value;
  for (size_t k = 0; k < mode.unknowns.size(); ++k) {
    int v = mode.unknowns[k];
    y[k] = v < 0 ? t : model.vars[static_cast<size_t>(v)].value;
    yp[k] = v < 0 ? 1.0 : model.vars[static_cast<size_t>(v)].deriv;
  }
  if (mode.reduction) reduced_start_point(mode, y, yp);
  // The run's first interval: an index-reduced mode's initial point from the fixed values
  // and guesses (an index-1 mode's is the creation instant's solution).
  if (!initial_point_done) {
    initial_point_done = true;
    if (mode.reduction) initial_point(parts, mode, p, y, yp);
  }
  auto& ida = *mode.ida;
  ida.set_params(p);
  auto copy_back = [&]() { this->copy_back(mode); };
  // IDA goes on from where it stopped, without IDAReInit, when nothing it sees changed
  // since: the same mode as the last interval's (equations, root functions), the same
  // parameter values, at IDA's own time, and the differential unknowns exactly IDA's (an
  // `every` tick, a root whose event changed nothing, or only discrete values the equations
  // do not read). Its step size and history then carry on, as in a hand-written IDA loop.
  // The algebraic unknowns and the rates follow from those in an index-1 mode: the point
  // phase solved them afresh, a rounding or an interpolation error away from IDA's. The
  // rates are not compared (IDA's interpolated rate is the least accurate: 2e-5 off at
  // the apex of a ball whose gravity varies with time); an algebraic value more than
  // kResumeTolerance of IDA's error weight away is something the instant really changed
  // (another root of an algebraic equation) and restarts IDA, as does
  // anything else, and a stop time (a new wait) before the time IDA has integrated to
  // internally. Not for reduced modes (their states are re-selected at restarts).
  bool resume = mode.resumable && last_interval_mode == &mode && !mode.reduction && ida.t() == t &&
                ida.current_time() <= stop && p == mode.resume_params;
  if (resume) {
    const auto& differential = ida.differential();
    auto iy = ida.y();
    for (size_t k = 0; k < y.size() && resume; ++k) {
      // The time slot (unknowns -1: time' = 1) is IDA's interpolated time, a rounding
      // error away from the event's time.
      bool exact = k < differential.size() && differential[k] && mode.unknowns[k] >= 0;
      double weight = opt.rtol * std::max(std::abs(y[k]), std::abs(iy[k])) + opt.atol;
      resume = exact ? y[k] == iy[k] : std::abs(y[k] - iy[k]) <= kResumeTolerance * weight;
    }
  }
  mode.resumable = false;
  if (resume) {
    ++stats.ida_resumed;
  } else {
    init_ida(mode, t, y, yp);
  }
  // The interval's mode can differ from the point's (a plain bool no longer told, a guard
  // judged on the right limit): then (y, y') is not consistent and IDA must repair it.
  if (!resume) {
    double worst = 0.0;
    solver::EvalPoint at{y.data(), yp.data(), p.data(), t};
    for (auto r : mode.residuals)
      worst = std::max(worst, std::abs(solver::evaluate(*mode.pool, r, at)));
    if (!(worst <= kConsistentResidual)) {
      const std::vector<double> before = y;
      try {
        ida.calc_ic(std::min(stop, t + opt.dt));
        copy_back();
      } catch (const solver::IdaError&) {
        // IDACalcIC gives up on some mode changes (a singular iteration matrix at the
        // switch); the engine's own Newton over the mode's equations, with the
        // differential variables fixed, usually succeeds. If not, report IDA's error.
        if (!repair_with_newton(parts, mode)) throw;
        for (size_t k = 0; k < mode.unknowns.size(); ++k) {
          int v = mode.unknowns[k];
          if (v < 0) continue;
          y[k] = model.vars[static_cast<size_t>(v)].value;
          yp[k] = model.vars[static_cast<size_t>(v)].deriv;
        }
        init_ida(mode, t, y, yp);
      }
      // The right limit was judged, and the mode built, on the point's values: those of the
      // instant's equations, or after a restart at a switch those of the branch just left.
      // An algebraic variable computed through a branch (`y = floor(x)`, then `z = (y >
      // 0.5 ? 10 : 0)`; `y = a[i]` with `i = floor(x)`) has its interval value only now;
      // the mode may have frozen a switch or picked an element on the stale one, and a
      // bool or a guard judged on the right limit may read it. When such a value moved
      // beyond IDA's error weight, the interval starts again from the consistent values
      // (a restart, no instant): its second build judges and freezes on them (a chain of
      // such variables takes a restart per link).
      if (!mode.reduction) {
        const auto& differential = ida.differential();
        for (size_t k = 0; k < mode.unknowns.size(); ++k) {
          int v = mode.unknowns[k];
          if (v < 0 || (k < differential.size() && differential[k])) continue;
          double now = model.vars[static_cast<size_t>(v)].value;
          if (std::abs(now - before[k]) >
              opt.rtol * std::max(std::abs(now), std::abs(before[k])) + opt.atol) {
            switched = true;
            consistency_restart = true;
            return {};
          }
        }
      }
    }
  }
  // The instant's row, when it left values to this interval, shows them made consistent.
  if (deferred_row) {
    if (!resume) copy_back();
    flush_deferred_row();
  }
  ida.set_stop_time(stop);

  // Edges decided by a higher derivative. A when or every whose condition has an atom
  // exactly on its boundary and not moving at first order (y = 1 at rest, falling with
  // y'' = -1) was judged on the right limit by the atom's value; IDA reports no root for a
  // root function that starts at zero, so the edge would be lost. A short probe of this
  // interval decides such conditions (docs/semantics.md, "Edges").
  if (probe_higher_order_edges(mode, stop)) {
    begin_edge_instant();
    return {};
  }

  // Root filter. An atom that starts on its boundary (a guard that just fired: y = 0
  // after a bounce) can sit a rounding error on the wrong side of it (y = -1e-16, moving
  // up); IDA then reports a crossing right after the start that is only the value
  // catching up with its right limit. Such a root is ignored when all of these hold: the
  // atom starts on its boundary (on_boundary), moving towards the other side, and the
  // root comes within kCatchUpTime of the start. Any other root is real (the sawtooth's
  // `c >= 0.5` starts at c - 0.5 = -0.5: its next root is a real event).
  const double t0 = t;
  std::vector<int> catch_up(mode.atoms.size() + mode.switches, 0);
  for (size_t k = 0; k < mode.atoms.size(); ++k) {
    EvalContext c{model, &natives, t, false, nullptr, nullptr};
    const Expr& a = *mode.atoms[k].first;
    double lhs = eval(*a.a, *mode.atoms[k].second, c);
    double rhs = eval(*a.b, *mode.atoms[k].second, c);
    // Only a rounding error (a reset onto the boundary), or a root of the instant just
    // past, is caught up with. An atom merely close to its boundary (an interval restarted
    // by a switch 1e-10 s before the clock reaches its guard) crosses for real: its root
    // is an event.
    const auto root = last_roots.find(mode.atoms[k]);
    if (root == last_roots.end() && !within_rounding(lhs, rhs)) continue;
    catch_up[k] =
        detail::catch_up_direction(lhs, rhs, t, [&] { return slope(a, *mode.atoms[k].second); });
    // A root over a rate given by an equation (x' = sin(t - 1)) is located on IDA's
    // interpolated derivative: the instant's exact rate can still be a little before the
    // crossing (7e-7 at x' = 0), within that root's tolerance, and the restarted
    // interval crosses again at once. That crossing is the same event.
    const double g0 = lhs - rhs;
    if (catch_up[k] == 0 && root != last_roots.end() && root->second.at_root &&
        root->second.direction != 0 && g0 != 0.0 && (g0 > 0.0) == (root->second.direction < 0) &&
        std::abs(g0) <= root_refresh_tolerance(mode.atoms[k], lhs, rhs))
      catch_up[k] = root->second.direction;
    // An atom exactly on its boundary, moving off it on the right limit (its direction
    // taken above with the mode's algebraic rates: y = (t - 1)^2 at t = 1): IDA's first
    // steps can dip it a rounding error to the other side and back, a crossing right after
    // the start in the direction it moves in, which is no event (`every y == 0` fired
    // again 1e-14 s after t = 1).
    if (catch_up[k] == 0 && lhs == rhs) {
      const auto mark = right_marks.find(mode.atoms[k]);
      if (mark != right_marks.end()) catch_up[k] = mark->second.direction;
    }
  }
  // A switching function starts on its boundary after the restart it caused; its branch
  // was chosen by the direction it moved into (solver/switches.h). If the new mode moves
  // it into that side, a root right after the start is only the value catching up and is
  // filtered like an atom's. If the new mode moves it straight back out (x' = -sign(x) at
  // x = 0: each branch drives x into the other), the branch cannot hold for any time: the
  // interval restarts at once, without integrating, and a switch that keeps doing so is
  // a sliding mode (engine.cc stops the run).
  {
    auto ys = ida.y(), yps = ida.yp();
    solver::EvalPoint at{ys.data(), yps.data(), p.data(), t};
    for (size_t k = 0; k < mode.switches; ++k) {
      solver::ExprId g = mode.switch_roots[k];
      double g0 = solver::evaluate(*mode.pool, g, at);
      if (std::abs(g0) > kBoundaryTolerance * (1.0 + std::abs(g0))) continue;
      double s0 = solver::trajectory_rate(*mode.pool, g, at, ys.size(), yps);
      int side = k < mode.switch_sides.size() ? mode.switch_sides[k] : 0;
      if (side != 0 && s0 != 0.0 && (s0 > 0) != (side > 0) && on_boundary(g0, 0.0, s0, t)) {
        copy_back();  // the next branch is chosen by this mode's rates
        switched = true;
        return {};
      }
      catch_up[mode.atoms.size() + k] = detail::catch_up_direction(g0, 0.0, t, [&] { return s0; });
    }
  }
  std::map<Atom, int> fired;  // the atoms whose roots end the interval, and their direction
  switched = false;
  bool restart_ida = false;  // IDA cannot go on from where the interval ends
  for (bool retried = false;; retried = true) try {
      while (true) {
        double tout = std::min(output_time(output_k), stop);
        if (tout - t <= kSameTime * std::max(1.0, std::abs(t))) {
          // Within rounding of an output time (or of the stop): that row is this one.
          if (tout >= stop) {
            t = stop;
            break;
          }
          rec.row(t, model, false);
          ++output_k;
          continue;
        }
        // A reduced mode checks its states' conditioning every few steps, not only at the
        // output rows (a pendulum can swing through the bottom between two rows).
        double check = mode.reduction ? reduced_check_time(mode, tout) : tout;
        bool check_only = check < tout;
        auto r = ida.advance(check_only ? check : tout);
        // A reduced mode leaves its algebraic unknowns out of IDA's error test
        // (reduce_mode): their interpolated values are made consistent where the model sees
        // them (a row, a root, the stop, the end of the interval), not at a mere check.
        bool seen = !check_only || r.outcome != solver::StepOutcome::kReachedTout;
        if (mode.reduction && seen) ida.project();
        copy_back();
        t = ida.t();
        if (r.outcome == solver::StepOutcome::kRoot) {
          // A crossing found inside a step (IDA stands past it), or a root function exactly
          // zero here (IDA would stop on it again): what goes on from here restarts IDA.
          restart_ida = restart_ida || r.inside_step || r.on_zero;
          bool real = false;
          for (size_t k = 0; k < r.roots.size(); ++k) {
            if (r.roots[k] == 0) continue;
            if (detail::is_catch_up_root(catch_up[k], r.roots[k], t, t0)) {
              catch_up[k] = 0;
              continue;
            }
            catch_up[k] = 0;
            if (k >= mode.atoms.size()) {
              switched = true;  // a discontinuity: the interval restarts on the new branch
              continue;
            }
            // A root function that only touches zero and turns back ((x - 1)^2 at x = 1,
            // met exactly at an output time) does not cross: no event (`(x - 1)^2 < 0`
            // fired there).
            const Atom& atom = mode.atoms[k];
            if (only_touches(atom, r.roots[k])) continue;
            fired[atom] = r.roots[k];
            real = true;
          }
          if (real) {
            root_step = std::abs(ida.current_step());
            add_simultaneous_roots(mode, fired);
            break;
          }
          if (switched) {
            // A guard reaching its boundary at the switch's time (a rounding error away, as
            // for two roots) crosses there too: that is an event, not a restart; otherwise
            // the restart would judge it on its right limit with no instant (a `watching`
            // aborting its body before a `when` in it could fire).
            add_simultaneous_roots(mode, fired);
            break;
          }
          if (t < tout) {  // only catch-up roots: go on to the output time
            if (r.inside_step) {
              count_ida(mode);
              const std::vector<double> y0(ida.y().begin(), ida.y().end());
              const std::vector<double> yp0(ida.yp().begin(), ida.yp().end());
              init_ida(mode, t, y0, yp0);
              ida.set_stop_time(stop);
            }
            continue;
          }
        }
        if (r.outcome == solver::StepOutcome::kStopTime || t >= stop) {
          t = stop;
          // A guard reaching its boundary exactly at a wait's time (IDA stops there and does
          // not report the root) crosses at this instant too.
          if (stop < opt.t_end) add_simultaneous_roots(mode, fired);
          break;
        }
        if (!check_only) {
          rec.row(t, model, false);
          ++output_k;
        }
        // A reduced mode whose states are poorly conditioned here restarts (no instant) with
        // states chosen afresh (mode_for).
        if (mode.reduction && reselect_if_due(mode, true)) {
          if (!seen) {
            ida.project();  // the next interval starts from these values
            copy_back();
          }
          switched = true;
          break;
        }
      }
      break;
    } catch (const solver::IdaError& e) {
      // IDA starts the algebraic unknowns at the rates they had (the last interval's, 0 at
      // the first): IDA's first step, a thousandth of the output step, can then fail its
      // error test ten times over on an algebraic variable that moves fast (`z = 2 * time`
      // with --dt 5). Such a start is tried once more with the rates of the mode's
      // equations (algebraic_rates, kept aside above) before the failure is reported.
      if (!retried && !mode.reduction && t == t0 && ida.stats().steps == 0 &&
          e.flag_name() == "IDA_ERR_FAIL") {
        std::vector<double> y1(mode.unknowns.size()), yp1(mode.unknowns.size());
        bool other = false;
        for (size_t k = 0; k < mode.unknowns.size(); ++k) {
          int v = mode.unknowns[k];
          y1[k] = v < 0 ? t : model.vars[static_cast<size_t>(v)].value;
          yp1[k] = v < 0 ? 1.0 : model.vars[static_cast<size_t>(v)].deriv;
          if (v < 0) continue;
          const Variable& x = model.vars[static_cast<size_t>(v)];
          if (x.discrete || x.has_derivative || x.type == lang::TypeKind::kBool) continue;
          const double r = computed_rates[static_cast<size_t>(v)];
          if (std::isfinite(r) && r != yp1[k]) {
            yp1[k] = r;
            other = true;
          }
        }
        if (other) {
          count_ida(mode);
          init_ida(mode, t, y1, yp1);
          ida.set_stop_time(stop);
          ++stats.ida_start_retries;
          continue;
        }
      }
      count_ida(mode);
      t = e.time();  // the run stopped here, not at the last row
      throw ida_failure(e, parts, mode, p);
    }
  count_ida(mode);
  // IDA stands at (t, y, y') of the model's values now (copy_back), unless the interval
  // ended at a stop time IDA reached only within rounding.
  mode.resumable = !switched && !restart_ida;
  mode.resume_params = std::move(p);
  last_interval_mode = &mode;
  return fired;
}

// ------------------------------------------------------------------ index reduction

}  // namespace hcc::runtime
