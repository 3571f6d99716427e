// The point phase: one attempt at an instant to its fixed point, what the bodies still
// pending could tell (settledness of guards), and the search over the defaults' choices
// (Default cc) that replays the instant from a snapshot; the instant for edges at t+.
#include <optional>

#include "runtime/engine_impl.h"

namespace hcc::runtime {

const std::pair<bool, std::set<int>>& Engine::Impl::tells_of(const Node* body, const EnvPtr& env) {
  auto key = std::make_pair(body, env.get());
  auto it = tells_cache.find(key);
  if (it != tells_cache.end()) return it->second;
  std::set<int> vars;
  bool known = body_tells(*body, env, vars);
  cached_envs.push_back(env);
  return tells_cache.emplace(key, std::make_pair(known, std::move(vars))).first->second;
}

const std::pair<bool, std::vector<int>>& Engine::Impl::reads_of(const Expr& e, const EnvPtr& env) {
  auto key = std::make_pair(&e, env.get());
  auto it = reads_cache.find(key);
  if (it != reads_cache.end()) return it->second;
  std::set<int> vars;
  bool known = mentioned_vars(e, *env, vars);
  cached_envs.push_back(env);
  return reads_cache.emplace(key, std::make_pair(known, std::vector<int>(vars.begin(), vars.end())))
      .first->second;
}

Engine::Impl::PendingTells Engine::Impl::pending_tells(bool ready_only, const Env* own_env,
                                                       std::initializer_list<const Node*> own) {
  struct Candidate {
    const Node* body;
    EnvPtr env;
    const Expr* guard;
    bool enabled;
  };
  std::vector<Candidate> cands;
  auto push = [&](Candidate c) {
    if (own_env != nullptr && c.env.get() == own_env &&
        std::find(own.begin(), own.end(), c.body) != own.end())
      return;
    cands.push_back(std::move(c));
  };
  for (const auto& a : asks) {
    if (a.fired || a.default_fired) continue;
    auto c = ctx();
    bool holds = eval_bool(*a.node->expr, *a.env, c);
    // A skipped default was assumed to hold: its then-branch is still to come.
    if (a.node->kind == NodeKind::kIf) push({a.node->body.get(), a.env, a.node->expr.get(), holds});
    if (a.skipped) continue;
    const Node* d =
        a.node->kind == NodeKind::kUnless ? a.node->body.get() : a.node->else_body.get();
    if (d) push({d, a.env, a.node->expr.get(), !holds});
  }
  for (const auto& w : watchers) {
    if (w.kind == Watcher::kWatching || w.done || w.fired_now || !alive(w.scope)) continue;
    auto c = ctx();
    bool ready =
        w.pending || (eval_bool(*w.cond, *w.env, c) && (w.kind == Watcher::kWhen || !w.last));
    push({w.body, w.env, w.cond, ready});
  }
  // A method call still to fire runs at this instant (`o.setk(2)` beside `wait o.k do`),
  // and so does one fired since the last solve (its body's tells are not solved yet).
  for (const auto& call : calls) {
    if (call.done && !call.unsolved) continue;
    push({call.node, call.env, nullptr, true});
  }
  PendingTells p;
  p.by_component.resize(solved_unknowns.size());
  std::set<int> told;
  bool any_unknown = false;
  // A body that tells a variable a solved component mentions may change every unknown of
  // that component (with y = 2 x, telling x changes y): it is one of the component's
  // bodies. (A component's unknowns are mentioned by no other component.)
  auto note = [&](int v, BodyRef body) {
    auto it = components_mentioning.find(v);
    if (it == components_mentioning.end()) return;
    for (int c : it->second) {
      auto& dst = p.by_component[static_cast<size_t>(c)];
      if (std::find(dst.begin(), dst.end(), body) == dst.end()) dst.push_back(body);
    }
  };
  auto could_change = [&](int v) {
    if (told.count(v) > 0) return true;
    auto c = component_solving.find(v);
    return c != component_solving.end() && !p.by_component[static_cast<size_t>(c->second)].empty();
  };
  std::vector<bool> added(cands.size(), false);
  auto add = [&](size_t k) {
    poll_interrupt();  // a body's tells can be a whole array's variables
    added[k] = true;
    const auto& [known, vars] = tells_of(cands[k].body, cands[k].env);
    const BodyRef body{cands[k].body, cands[k].env.get()};
    if (cands[k].enabled) p.enabled.insert(body);
    if (!known) {
      p.unknown.push_back(body);
      any_unknown = true;
    }
    for (int v : vars) {
      p.by_var[v].push_back(body);
      told.insert(v);
      note(v, body);
    }
  };
  for (size_t k = 0; k < cands.size(); ++k) {
    if (cands[k].enabled) add(k);
  }
  // A bool told from an expression (`f = x > 0`) changes with what it reads: the bodies
  // that could tell those could tell it.
  auto through_bool_tells = [&] {
    bool grew_any = false;
    for (const auto& b : bools) {
      if (b.value == nullptr) continue;
      for (int r : reads_of(*b.value, b.env).second) {
        std::vector<BodyRef> sources;
        if (auto it = p.by_var.find(r); it != p.by_var.end()) sources = it->second;
        if (auto c = component_solving.find(r); c != component_solving.end()) {
          const auto& more = p.by_component[static_cast<size_t>(c->second)];
          sources.insert(sources.end(), more.begin(), more.end());
        }
        if (sources.empty()) continue;
        auto& dst = p.by_var[b.var];
        for (const BodyRef& body : sources) {
          if (std::find(dst.begin(), dst.end(), body) == dst.end()) {
            dst.push_back(body);
            note(b.var, body);
            grew_any = true;
          }
        }
        told.insert(b.var);
      }
    }
    return grew_any;
  };
  while (through_bool_tells()) {
  }
  // Sleepers (dormant.cc): those watching a variable that could change may wake, so what
  // their bodies may tell counts, as for a pending ask whose guard reads it.
  std::vector<int> sleeper_vars;
  if (!ready_only) {
    for (const auto& [v, seen] : dormant_index.seen) sleeper_vars.push_back(v);
    std::sort(sleeper_vars.begin(), sleeper_vars.end());
  }
  std::vector<bool> sleepers_added(sleeper_vars.size(), false);
  auto sleepers_may_wake = [&](int v) {
    if (any_unknown || could_change(v)) return true;
    if (!undetermined(v)) return false;
    for (const auto& [w, bodies] : p.by_var) {
      if (undetermined(w)) return true;
    }
    return false;
  };
  auto add_sleepers = [&](size_t k) {
    sleepers_added[k] = true;
    const SleeperTells& st = sleeper_tells(sleeper_vars[k]);
    // (A sleeper's bodies are no guard's own: it has no guard being judged. They go in
    // without an environment, so they are never taken for one.)
    for (const Node* node : st.unknown) {
      const BodyRef body{node, nullptr};
      if (std::find(p.unknown.begin(), p.unknown.end(), body) == p.unknown.end())
        p.unknown.push_back(body);
      any_unknown = true;
    }
    for (const auto& [u, node] : st.tells) {
      const BodyRef body{node, nullptr};
      auto& dst = p.by_var[u];
      if (std::find(dst.begin(), dst.end(), body) == dst.end()) dst.push_back(body);
      told.insert(u);
      note(u, body);
    }
  };
  for (bool grew = !ready_only; grew;) {
    grew = through_bool_tells();
    for (size_t k = 0; k < sleeper_vars.size(); ++k) {
      if (sleepers_added[k] || !sleepers_may_wake(sleeper_vars[k])) continue;
      add_sleepers(k);
      grew = true;
    }
    for (size_t k = 0; k < cands.size(); ++k) {
      poll_interrupt();
      if (added[k]) continue;
      const auto& [known, reads] = reads_of(*cands[k].guard, cands[k].env);
      bool meets = any_unknown || (!known && !told.empty());
      for (int v : reads) meets = meets || could_change(v);
      if (!meets) continue;
      add(k);
      grew = true;
    }
  }
  return p;
}

bool Engine::Impl::settled(const Expr& guard, const EnvPtr& env,
                           std::initializer_list<const Node*> own, const PendingTells& p,
                           const PendingTells* full, bool* by_enabled) {
  if (full == nullptr) full = &p;
  // (only in the guard's own environment: another object's same body is another body)
  auto is_own = [&](const BodyRef& b) {
    return b.second == env.get() && std::find(own.begin(), own.end(), b.first) != own.end();
  };
  // The first body found that stops the guard (false), noting whether it can run now.
  auto stops = [&](const BodyRef& b, const PendingTells& from) {
    if (by_enabled != nullptr) *by_enabled = from.enabled.count(b) > 0;
    return false;
  };
  for (const BodyRef& b : p.unknown) {
    if (!is_own(b)) return stops(b, p);
  }
  const auto& [known_reads, reads] = reads_of(guard, env);
  if (!known_reads) return p.unknown.empty() && p.by_var.empty();
  for (int v : reads) {
    // A variable of the under-determined part has a stale value: a pending body that
    // tells any variable of that part may determine it.
    if (undetermined(v)) {
      for (const auto& [w, bodies] : full->by_var) {
        if (!undetermined(w)) continue;
        for (const BodyRef& b : bodies) {
          if (!is_own(b)) return stops(b, *full);
        }
      }
    }
    // An algebraic variable that no equation of this instant mentions yet has no value.
    const Variable& var = model.vars[static_cast<size_t>(v)];
    if (var.type == lang::TypeKind::kReal && !var.discrete && !var.has_derivative &&
        (static_cast<size_t>(v) >= told_now.size() || !told_now[static_cast<size_t>(v)])) {
      auto f = full->by_var.find(v);
      if (f != full->by_var.end()) {
        for (const BodyRef& b : f->second) {
          if (!is_own(b)) return stops(b, *full);
        }
      }
    }
    if (auto c = component_solving.find(v); c != component_solving.end()) {
      for (const BodyRef& b : p.by_component[static_cast<size_t>(c->second)]) {
        if (!is_own(b)) return stops(b, p);
      }
    }
    auto it = p.by_var.find(v);
    if (it == p.by_var.end()) continue;
    for (const BodyRef& b : it->second) {
      if (!is_own(b)) return stops(b, p);
    }
  }
  return true;
}

bool Engine::Impl::can_default() {
  for (auto& a : asks) {
    bool has_default = a.node->kind == NodeKind::kUnless || a.node->else_body;
    if (!has_default || a.fired || a.default_fired || a.skipped) continue;
    auto c = ctx();
    if (!eval_bool(*a.node->expr, *a.env, c)) return true;
  }
  return false;
}

// Which variables an agent's firing can reach at this instant: a union-find over the
// variables, joining those of each equation, each bool tell (the bool and what its value
// reads), and each pending body (its guard's reads and what it may tell). Once an agent
// fires, the variables its expansion mentions are joined and remembered (`anchors`). A
// guard that reads nothing joined to an anchor is judged the same before the re-solve as
// after it (its variables lie in components the firing does not touch), so it may fire in
// the same pass: ten rovers' commands at one instant fire together instead of one re-solve
// each. Anything whose variables cannot be known (`ok` false) stops the batch.
struct Engine::Impl::Reach {
  Impl& impl;
  DisjointSets sets;  // over the variables
  std::vector<int> anchors;
  bool ok = true;
  // Sizes of the instant's lists before a firing: what it added comes after.
  struct Mark {
    size_t eqs, bools, asks, watchers, calls;
  };
  explicit Reach(Impl& i) : impl(i) {}
  using Vars = std::vector<int>;  // (a variable may be in it twice)
  // Joins all of `vars`; the first of them, or -1.
  int join(const Vars& vars) {
    int first = -1;
    for (int v : vars) {
      if (first < 0) {
        first = v;
        continue;
      }
      sets.unite(first, v);
    }
    return first;
  }
  void reads(const Expr& e, const Env& env, Vars& into) {
    std::set<int> vars;
    if (!impl.mentioned_vars(e, env, vars)) ok = false;
    into.insert(into.end(), vars.begin(), vars.end());
  }
  // (The same, remembered for the attempt: reads_of.)
  void reads(const Expr& e, const EnvPtr& env, Vars& into) {
    const auto& [known, vars] = impl.reads_of(e, env);
    if (!known) ok = false;
    into.insert(into.end(), vars.begin(), vars.end());
  }
  void tells(const Node* body, const EnvPtr& env, Vars& into) {
    if (body == nullptr) return;
    const auto& [known, vars] = impl.tells_of(body, env);
    if (!known) ok = false;
    into.insert(into.end(), vars.begin(), vars.end());
  }
  void of_equation(const Equation& q, Vars& into) {
    if (q.init_var >= 0) into.push_back(q.init_var);
    reads(*q.expr, q.env, into);
  }
  void of_bool(const BoolTell& b, Vars& into) {
    into.push_back(b.var);
    if (b.value != nullptr) reads(*b.value, b.env, into);
  }
  void of_ask(const Ask& a, Vars& into) {
    reads(*a.node->expr, a.env, into);
    tells(a.node->body.get(), a.env, into);
    tells(a.node->else_body.get(), a.env, into);
  }
  void of_watcher(const Watcher& w, Vars& into) {
    reads(*w.cond, w.env, into);
    if (w.kind != Watcher::kWatching) tells(w.body, w.env, into);
  }
  // Everything of this instant as it stands.
  void build() {
    for (const auto& q : impl.eqs) {
      Vars v;
      of_equation(q, v);
      join(v);
    }
    for (const auto& b : impl.bools) {
      Vars v;
      of_bool(b, v);
      join(v);
    }
    for (const auto& a : impl.asks) {
      if (a.fired || a.default_fired) continue;
      Vars v;
      of_ask(a, v);
      join(v);
    }
    for (const auto& w : impl.watchers) {
      if (w.done || !alive(w.scope)) continue;
      Vars v;
      of_watcher(w, v);
      join(v);
    }
    // A sleeper wakes when a firing changes what its witnesses read (dormant.cc): it
    // joins what its guards read and its bodies may tell, as a pending ask does.
    // (By the variables they watch: each sleeper's reach holds its witness variables, so
    // the union of those watching v joins them as joining each would.)
    std::vector<int> watched;
    for (const auto& [v, seen] : impl.dormant_index.seen) watched.push_back(v);
    for (int v : watched) {
      const SleeperTells& st = impl.sleeper_tells(v);
      if (!st.reach_known) ok = false;
      for (int u : st.reach) sets.unite(v, u);
    }
  }
  Mark mark() const {
    return {impl.eqs.size(), impl.bools.size(), impl.asks.size(), impl.watchers.size(),
            impl.calls.size()};
  }
  // After a firing: `guard` (read in env) and what the expansion since `m` added. The calls
  // it made fire now when their arguments read no variable (constants), so that what they
  // add is known too; otherwise the batch stops (the next pass fires them after a
  // re-solve, once no body still pending could tell what their arguments read: a body
  // later in this batch, a pending watcher or default could, and m(k) beside `when ... do
  // k = 3` was given the old k).
  void fired(const Mark& m, const Expr& guard, const Env& env) {
    join_added(m, guard, env);
    for (size_t k = m.calls; k < impl.calls.size() && ok; ++k) {
      if (impl.calls[k].done) continue;
      const auto [known, reads] = impl.argument_reads(impl.calls[k]);
      if (!known || !reads.empty() || !untouched(*impl.calls[k].expr, *impl.calls[k].env)) {
        ok = false;
        break;
      }
      Mark before = mark();
      impl.calls[k].done = true;
      impl.calls[k].unsolved = true;
      Call copy = impl.calls[k];
      impl.fire_call(copy);
      join_added(before, *copy.expr, *copy.env);  // its own calls come after, in this loop
    }
  }
  void join_added(const Mark& m, const Expr& guard, const Env& env) {
    Vars v;
    reads(guard, env, v);
    for (size_t k = m.eqs; k < impl.eqs.size(); ++k) of_equation(impl.eqs[k], v);
    for (size_t k = m.bools; k < impl.bools.size(); ++k) of_bool(impl.bools[k], v);
    for (size_t k = m.asks; k < impl.asks.size(); ++k) of_ask(impl.asks[k], v);
    for (size_t k = m.watchers; k < impl.watchers.size(); ++k) of_watcher(impl.watchers[k], v);
    int a = join(v);
    if (a >= 0) anchors.push_back(a);
  }
  // Whether a guard reads nothing a firing of this pass reached.
  bool untouched(const Expr& guard, const Env& env) {
    if (!ok) return false;
    Vars v;
    reads(guard, env, v);
    if (!ok) return false;
    std::set<int> roots;
    for (int a : anchors) roots.insert(sets.find(a));
    for (int x : v) {
      if (roots.count(sets.find(x))) return false;
    }
    return true;
  }
};

std::pair<bool, std::vector<int>> Engine::Impl::argument_reads(const Call& call) {
  std::pair<bool, std::vector<int>> r{true, {}};
  for (const auto& arg : call.expr->args) {
    const auto& [known, vars] = reads_of(*arg.value, call.env);
    r.first = r.first && known;
    r.second.insert(r.second.end(), vars.begin(), vars.end());
  }
  return r;
}

std::vector<size_t> Engine::Impl::fire_first(const std::vector<size_t>& waiting) {
  // The graph of the waiting calls, k -> j when j may tell what k's arguments read (or
  // either is not known); its components with no edge out (a cycle, or a call waiting on
  // no other call) fire first.
  const size_t n = waiting.size();
  std::vector<std::vector<int>> succ(n);
  std::map<int, std::vector<int>> tellers;
  std::vector<int> unknown_tellers;
  for (size_t j = 0; j < n; ++j) {
    const Call& c = calls[waiting[j]];
    const auto& [known, vars] = tells_of(c.node, c.env);
    if (!known) unknown_tellers.push_back(static_cast<int>(j));
    for (int v : vars) tellers[v].push_back(static_cast<int>(j));
  }
  for (size_t k = 0; k < n; ++k) {
    const auto [known_reads, reads] = argument_reads(calls[waiting[k]]);
    auto& edges = succ[k];
    if (!known_reads) {
      for (size_t j = 0; j < n; ++j) edges.push_back(static_cast<int>(j));
    } else {
      for (int v : reads) {
        if (auto it = tellers.find(v); it != tellers.end())
          edges.insert(edges.end(), it->second.begin(), it->second.end());
      }
      edges.insert(edges.end(), unknown_tellers.begin(), unknown_tellers.end());
    }
    std::erase(edges, static_cast<int>(k));
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  }
  const std::vector<int> comp = solver::strong_components(succ);
  std::vector<bool> leaves(n, false);  // by component: an edge out of it
  for (size_t k = 0; k < n; ++k) {
    for (int j : succ[k]) {
      if (comp[static_cast<size_t>(j)] != comp[k]) leaves[static_cast<size_t>(comp[k])] = true;
    }
  }
  // When cycles are among them, those fire first: a lone call may be waiting for a body
  // (an ask) that itself waits for a cycle, and is settled once the cycle has fired
  // (`r.set(x)` beside `a.set(b.k), b.set(a.k), if a.k == 2 then x = 7` gets 7).
  std::vector<size_t> size(n, 0);  // by component
  for (size_t k = 0; k < n; ++k) ++size[static_cast<size_t>(comp[k])];
  bool cycles = false;
  for (size_t k = 0; k < n; ++k) {
    const auto c = static_cast<size_t>(comp[k]);
    cycles = cycles || (!leaves[c] && size[c] > 1);
  }
  std::vector<size_t> first;
  for (size_t k = 0; k < n; ++k) {
    const auto c = static_cast<size_t>(comp[k]);
    if (!leaves[c] && (!cycles || size[c] > 1)) first.push_back(waiting[k]);
  }
  return first;
}

bool Engine::Impl::start_pending_waits(bool settled_only) {
  if (pending_waits.empty()) return false;
  std::optional<PendingTells> pending;
  if (settled_only) pending = pending_tells(false);
  std::vector<Job> waits = std::move(pending_waits);
  pending_waits.clear();
  bool ran = false;
  for (const auto& j : waits) {
    if (!alive(j.scope)) continue;
    if (settled_only && !settled(*j.node->expr, j.env, {}, *pending)) {
      pending_waits.push_back(j);
      continue;
    }
    if (start_wait(j)) ran = true;
  }
  return ran;
}

void Engine::Impl::attempt_instant(const std::vector<Job>& due,
                                   const std::vector<Equation>& extra) {
  tells_cache.clear();
  reads_cache.clear();
  lowered_eqs.clear();
  cached_envs.clear();
  calls_this_instant = 0;
  eqs.clear();
  bools.clear();
  asks.clear();
  calls.clear();
  pending_waits.clear();
  prints.clear();
  for (const auto& q : extra) {
    if (model.vars[static_cast<size_t>(q.init_var)].type == lang::TypeKind::kBool) {
      bools.push_back({q.init_var, q.expr, false, q.env, q.range, true});
    } else {
      eqs.push_back(q);
    }
  }
  for (const auto& j : due) {
    if (alive(j.scope)) expand(j);
  }
  for (int guard = 0;; ++guard) {
    poll_interrupt();
    if (guard > kMaxFixedPointPasses)
      throw RunError({}, fmt::format("at t = {}: the instant does not reach a fixed point", t));
    if (guard == 0) root_values_to_refresh = true;
    solve_instant();
    for (auto& call : calls) call.unsolved = false;
    wake_changed();  // (a sleeper's asks join the others, judged below)
    // The waits whose delays are settled (nothing still pending can tell what they read)
    // start on the solved values; a body that runs now is solved before guards are judged.
    bool progress = start_pending_waits(true);
    const bool wait_ran = progress;
    // A method's arguments are the instant's values: a call whose argument reads what a
    // body still pending could tell (another call's included) waits for it, as a guard
    // does (`m(k)` beside `if go then k = 2` or `setk(2)` was given the old k), until the
    // fixed point (below). After a wait's body ran or a call fired, the values are not
    // solved: a call whose arguments read variables waits for the re-solve when a call
    // fired since could tell them, and after a wait's body ran, always.
    std::optional<PendingTells> call_pending;
    for (size_t i = 0; i < calls.size(); ++i) {
      if (calls[i].done) continue;
      bool settled_args = true;
      for (const auto& arg : calls[i].expr->args) {
        const auto& [known, vars] = reads_of(*arg.value, calls[i].env);
        if (known && vars.empty()) continue;
        if (wait_ran) {
          settled_args = false;
          break;
        }
        if (!call_pending) call_pending = pending_tells(false);
        if (!settled(*arg.value, calls[i].env, {calls[i].node}, *call_pending)) {
          settled_args = false;
          break;
        }
      }
      if (!settled_args) continue;
      calls[i].done = true;
      calls[i].unsolved = true;  // (call_pending counts it still: what it may tell)
      Call copy = calls[i];
      fire_call(copy);
      progress = true;
    }
    // Re-solve before judging guards: a call may have told what they read.
    if (progress) continue;
    // Asks and watchers whose guards hold fire one at a time (re-solving in between),
    // settled ones first: a guard is settled when no body still pending at this instant
    // (another ask's, a watcher's, a default's) could tell a variable it reads. So
    // `if m == 0 then ...` waits for a `when ... do m = 1` that fires at the same instant,
    // and the result does not depend on the order of the agents. When only unsettled
    // ones are left, the first that holds fires (a cycle the analysis cannot order).
    // Three passes: settled against everything that could still run; then (a cycle)
    // against what can run now, without the closure; then the first that holds.
    const PendingTells all_pending = pending_tells(false);
    PendingTells pending = all_pending;
    int pass = 0;
    // Settled against what could run; in the first pass, when the closure reached the
    // guard only through its own bodies, against the closure without them.
    auto settled_here = [&](const Expr& g, const EnvPtr& env,
                            std::initializer_list<const Node*> own) {
      bool by_enabled = false;
      if (settled(g, env, own, pending, &all_pending, &by_enabled)) return true;
      // (A body that can run now is in the closure without the guard's own bodies too.)
      if (pass != 0 || by_enabled) return false;
      PendingTells mine = pending_tells(false, env.get(), own);
      return settled(g, env, own, mine, &mine);
    };
    // The last pass (a cycle): the guards that hold, in the order they are tried (asks
    // before watchers: our rule); one whose firing could change the guard of a later one of
    // its kind (or the other way round) may also wait for it: the search (point_phase)
    // tries both and requires a single consistent outcome.
    struct Holding {
      const Node* body;
      const Expr* guard;
      EnvPtr env;
      bool ask;
    };
    std::vector<Holding> holding;
    auto may_wait = [&](const Expr* g, const EnvPtr& env) {
      size_t k = 0;
      while (k < holding.size() && (holding[k].guard != g || holding[k].env != env)) ++k;
      for (size_t j = k + 1; j < holding.size(); ++j) {
        if (holding[j].ask == holding[k].ask &&
            interferes(holding[k].body, *holding[k].guard, holding[j].body, *holding[j].guard,
                       holding[k].env, holding[j].env))
          return true;
      }
      return false;
    };
    // Firings in the first pass after the first one: only guards no earlier firing of the
    // pass reached (Reach), among the agents there were before it.
    std::optional<Reach> reach;
    Reach::Mark first_mark{};
    const Expr* first_guard = nullptr;
    const Env* first_env = nullptr;
    const size_t asks_before = asks.size(), watchers_before = watchers.size();
    auto may_go_on = [&](size_t i, size_t before) {
      return !progress || (pass == 0 && i < before && (!reach || reach->ok));
    };
    // Whether a guard may fire now: always for the first firing; after it, when untouched.
    auto independent = [&](const Expr& g, const Env& env) {
      if (!progress) return true;
      if (!reach) {
        reach.emplace(*this);
        reach->build();
        reach->fired(first_mark, *first_guard, *first_env);
      }
      return reach->untouched(g, env);
    };
    auto before_firing = [&](const Expr& g, const Env& env) {
      if (!progress) {
        first_mark = {eqs.size(), bools.size(), asks.size(), watchers.size(), calls.size()};
        first_guard = &g;
        first_env = &env;
      }
      return reach ? reach->mark() : Reach::Mark{};
    };
    auto after_firing = [&](const Reach::Mark& m, const Expr& g, const Env& env) {
      if (reach) reach->fired(m, g, env);
      progress = true;
    };
    for (; pass < 3 && !progress; ++pass) {
      bool settled_only = pass < 2;
      if (pass == 1) pending = pending_tells(true);
      // What the calls still waiting may tell: in this pass a guard that reads it waits
      // for them (they fire at the fixed point, below) rather than firing on a held value
      // they change (`o.m(k), if o.r == 0 then k = 2` fired the ask on r = 0, then m made
      // r = 0.5 or 2; `a.set(b.k), b.set(a.k), if a.k == 1` fired on a.k's old value).
      // Guards reading nothing they tell are judged as before.
      std::set<int> waiting_tells;
      bool waiting_unknown = false;
      if (pass == 2) {
        for (const auto& call : calls) {
          if (call.done) continue;
          const auto& [known, vars] = tells_of(call.node, call.env);
          waiting_unknown = waiting_unknown || !known;
          waiting_tells.insert(vars.begin(), vars.end());
        }
      }
      auto waits_for_calls = [&](const Expr& g, const EnvPtr& env) {
        if (pass != 2 || (waiting_tells.empty() && !waiting_unknown)) return false;
        const auto& [known, reads] = reads_of(g, env);
        if (!known || waiting_unknown) return true;
        for (int v : reads) {
          if (waiting_tells.count(v) > 0) return true;
        }
        return false;
      };
      if (pass == 2) {
        for (const auto& a : asks) {
          if (a.fired || a.default_fired || a.node->kind == NodeKind::kUnless) continue;
          auto c = ctx();
          if (eval_bool(*a.node->expr, *a.env, c))
            holding.push_back({a.node->body.get(), a.node->expr.get(), a.env, true});
        }
        for (const auto& w : watchers) {
          if (w.kind == Watcher::kWatching || w.done || w.fired_now || !alive(w.scope)) continue;
          auto c = ctx();
          if (w.pending || (eval_bool(*w.cond, *w.env, c) && (w.kind == Watcher::kWhen || !w.last)))
            holding.push_back({w.body, w.cond, w.env, false});
        }
      }
      for (size_t i = 0; i < asks.size() && may_go_on(i, asks_before); ++i) {
        poll_interrupt();  // judging a guard's settledness walks every pending body
        if (asks[i].fired || asks[i].default_fired || asks[i].node->kind == NodeKind::kUnless)
          continue;
        auto c = ctx();
        if (!eval_bool(*asks[i].node->expr, *asks[i].env, c)) continue;
        if (settled_only &&
            !settled_here(*asks[i].node->expr, asks[i].env,
                          {asks[i].node->body.get(), asks[i].node->else_body.get()}))
          continue;
        if (waits_for_calls(*asks[i].node->expr, asks[i].env)) continue;
        if (pass == 2 && !decide_order(asks[i].node->expr.get(),
                                       may_wait(asks[i].node->expr.get(), asks[i].env)))
          continue;
        Ask copy = asks[i];
        if (!independent(*copy.node->expr, *copy.env)) continue;
        auto m = before_firing(*copy.node->expr, *copy.env);
        asks[i].fired = true;
        recent_guards.push_back(copy.node->expr->range);
        expand({copy.node->body.get(), copy.env, copy.scope});
        // Re-solve before judging the next guard this body may change.
        after_firing(m, *copy.node->expr, *copy.env);
      }
      for (size_t i = 0; i < watchers.size() && may_go_on(i, watchers_before); ++i) {
        poll_interrupt();
        Watcher& w = watchers[i];
        if (w.kind == Watcher::kWatching || w.done || w.fired_now || !alive(w.scope)) continue;
        auto c = ctx();
        bool now = w.pending || eval_bool(*w.cond, *w.env, c);
        if (!(now && (w.pending || w.kind == Watcher::kWhen || !w.last))) continue;
        if (settled_only && !w.pending && !settled_here(*w.cond, w.env, {w.body, nullptr}))
          continue;
        if (waits_for_calls(*w.cond, w.env)) continue;
        if (pass == 2 && !decide_order(w.cond, may_wait(w.cond, w.env))) continue;
        const Expr* cond = w.cond;
        EnvPtr env = w.env;
        // A pending watcher (its edge came with the last instant) is judged on no values.
        if (w.pending && progress) continue;
        // (independent may fire calls, which may add watchers: `w` is taken again after.)
        if (!w.pending && !independent(*cond, *env)) continue;
        auto m = before_firing(*cond, *env);
        Watcher& fw = watchers[i];
        fw.pending = false;
        fw.fired_now = true;
        if (fw.kind == Watcher::kWhen) fw.done = true;
        recent_guards.push_back(cond->range);
        Job body{fw.body, fw.env, fw.scope};
        expand(body);
        after_firing(m, *cond, *env);
      }
      if (pass == 0 && !progress && can_default()) break;  // defaults first
    }
    if (progress) continue;
    // Defaults one at a time, then back to the asks; after the first, others whose guards
    // it cannot reach (as above) in the same round.
    pass = 0;
    const size_t defaults_before = asks.size();
    batch_pending.reset();
    struct ResetBatch {
      std::optional<PendingTells>& p;
      ~ResetBatch() { p.reset(); }
    } reset_batch{batch_pending};
    for (size_t i = 0; i < asks.size() && may_go_on(i, defaults_before); ++i) {
      Ask& a = asks[i];
      bool has_default = a.node->kind == NodeKind::kUnless || a.node->else_body;
      if (!has_default || a.fired || a.default_fired || a.skipped) continue;
      auto c = ctx();
      if (!eval_bool(*a.node->expr, *a.env, c)) {
        Ask copy = a;
        if (!independent(*copy.node->expr, *copy.env)) continue;
        // A default after the first of the round is judged against what was pending after
        // the first (its guard reads nothing the round's firings reach, so they cannot
        // change what could tell it): one pending_tells a round, not one a default.
        if (progress && !batch_pending) batch_pending = pending_tells(false);
        if (!decide_default(copy)) {
          asks[i].skipped = true;  // assumed to hold at quiescence (checked below)
          progress = true;
          break;
        }
        auto m = before_firing(*copy.node->expr, *copy.env);
        asks[i].default_fired = true;
        const Node* body = copy.node->kind == NodeKind::kUnless ? copy.node->body.get()
                                                                : copy.node->else_body.get();
        expand({body, copy.env, copy.scope});
        after_firing(m, *copy.node->expr, *copy.env);
      }
    }
    // At the fixed point the waits still pending start (a cycle: their delays read what
    // they may tell); a delay of 0 runs its body now, and the fixed point is sought again.
    if (!progress && start_pending_waits(false)) progress = true;
    // So do the calls still waiting (their arguments read what they may tell: a cycle),
    // all of them together on the values before any of them (`a.set(b.k), b.set(a.k)`
    // swaps): firing the first in the agents' order and making the others wait for it
    // made the result depend on that order.
    // Only the calls of a cycle fire so: one that waits for a call of another (`c.set(a.k)`
    // beside the swap) waits for it, and is given the value it tells.
    if (!progress) {
      std::vector<size_t> waiting;
      for (size_t i = 0; i < calls.size(); ++i) {
        if (!calls[i].done) waiting.push_back(i);
      }
      for (size_t k : fire_first(waiting)) {
        calls[k].done = true;
        calls[k].unsolved = true;
      }
      std::vector<Call> firing;
      for (size_t k : waiting) {
        if (calls[k].done) firing.push_back(calls[k]);
      }
      for (auto& call : firing) fire_call(call);
      progress = !firing.empty();
    }
    if (!progress) break;
  }
  if (incomplete) throw *incomplete;
  for (const auto& a : asks) {
    auto c = ctx();
    bool holds = eval_bool(*a.node->expr, *a.env, c);
    if (a.default_fired && holds) {
      throw RunError(a.node->expr->range,
                     fmt::format("paradox at t = {}: the default of this condition fired because "
                                 "it did not hold, and then it held",
                                 t));
    }
    if (a.skipped && !holds) {
      throw RunError(a.node->expr->range,
                     fmt::format("paradox at t = {}: this condition was assumed to hold (so its "
                                 "default did not fire), and then it did not",
                                 t));
    }
  }
}

Engine::Impl::InstantSnapshot Engine::Impl::snapshot() const {
  InstantSnapshot s;
  s.persistent = persistent;
  s.watchers = watchers;
  s.timers = timers;
  s.vars = model.vars;
  s.child_envs = child_envs;
  s.local_counter = local_counter;
  s.free_locals = free_locals;
  s.dead_locals = dead_locals;
  s.recent_guards = recent_guards.size();
  return s;
}

void Engine::Impl::restore(const InstantSnapshot& s) {
  persistent = s.persistent;
  watchers = s.watchers;
  timers = s.timers;
  model.vars = s.vars;
  child_envs = s.child_envs;
  local_counter = s.local_counter;
  free_locals = s.free_locals;
  dead_locals = s.dead_locals;
  if (recent_guards.size() > s.recent_guards) recent_guards.resize(s.recent_guards);
  rebuild_dormant_index();  // the sleepers and the values as they were
}

bool Engine::Impl::mentioned_vars(const Expr& e, const Env& env, std::set<int>& vars_out) {
  auto c = ctx();
  switch (e.kind) {
    case ExprKind::kName:
    case ExprKind::kMember: {
      try {
        Ref r = resolve(e, env, c);
        if (r.kind == Ref::kVar) vars_out.insert(r.var);
        if (r.kind == Ref::kVarArray && r.binding)
          vars_out.insert(r.binding->vars.begin(), r.binding->vars.end());
        if (r.kind == Ref::kVar || r.kind == Ref::kVarArray || r.kind == Ref::kConst ||
            r.kind == Ref::kTime || r.kind == Ref::kObject || r.kind == Ref::kObjArray)
          return e.kind == ExprKind::kName || mentioned_vars(*e.a, env, vars_out);
      } catch (const RunError&) {
      }
      return e.kind == ExprKind::kName && e.resolution.kind == lang::Resolution::kTime;
    }
    case ExprKind::kIndex: {
      try {
        Ref base = resolve(*e.a, env, c);
        if (base.kind == Ref::kVarArray && base.binding) {
          vars_out.insert(base.binding->vars.begin(), base.binding->vars.end());
          return mentioned_vars(*e.b, env, vars_out);
        }
        // An element of an array of objects picked by an index that reads no variable
        // (`o[i].k` in a forall, `o[2].k`; the member is read above) is known, in a real
        // environment: a variable index may pick another element later in the instant
        // (the reads are cached for it), and an analysis' stand-in locals pick none.
        if (base.kind == Ref::kObjArray) {
          for (const Env* p = &env; p != nullptr; p = p->parent.get()) {
            if (p->placeholder_locals) return false;
          }
          std::set<int> index_vars;
          bool known = mentioned_vars(*e.b, env, index_vars);
          vars_out.insert(index_vars.begin(), index_vars.end());
          return known && index_vars.empty() && mentioned_vars(*e.a, env, vars_out);
        }
      } catch (const RunError&) {
      }
      return false;
    }
    case ExprKind::kCall: {
      if (e.a->resolution.kind == lang::Resolution::kPrev) return true;
      // A user function reads what its body reads (its parameters stand for the
      // arguments, read below): `function a() = turn ? 0 : 1` in a guard reads turn.
      if (e.a->resolution.kind == lang::Resolution::kBuiltin ||
          e.a->resolution.kind == lang::Resolution::kNative)
        break;
      bool known = true;
      try {
        Ref f = resolve(*e.a, env, c);
        if (f.kind == Ref::kFunction && f.binding != nullptr && f.binding->node != nullptr &&
            f.binding->node->expr) {
          if (function_reads_depth >= kMaxFunctionReadsDepth) {
            known = false;  // a deep or recursive chain: not known, so a guard waits
          } else {
            Env fenv = function_env(f, model);
            for (auto& local : fenv.locals) local = Binding::constant(0.0);
            fenv.placeholder_locals = true;
            ++function_reads_depth;
            try {
              known = mentioned_vars(*f.binding->node->expr, fenv, vars_out);
            } catch (...) {
              --function_reads_depth;
              throw;
            }
            --function_reads_depth;
          }
        }
      } catch (const RunError&) {
      }
      for (const auto& arg : e.args) known = mentioned_vars(*arg.value, env, vars_out) && known;
      return known;
    }
    case ExprKind::kSum:
      return false;
    case ExprKind::kDerivative:
      // x' is not x: telling x' = v leaves x as it is at the instant. When x' is a variable
      // of its own (x'' is written), it is that variable.
      // (What cannot be resolved here counts as nothing, as before x'' existed.)
      try {
        Ref r = resolve(*e.a, env, c);
        if (r.kind == Ref::kVar) {
          DerivativeRef d = derivative_ref(model, r.var, e.derivative_order, e.range);
          if (!d.der) vars_out.insert(d.var);
        }
      } catch (const RunError&) {
      }
      return true;
    default:
      break;
  }
  bool known = true;
  for (const auto* x : {e.a.get(), e.b.get(), e.c.get()}) {
    if (x && !(e.kind == ExprKind::kCall && x == e.a.get()))
      known = mentioned_vars(*x, env, vars_out) && known;
  }
  for (const auto& arg : e.args) known = mentioned_vars(*arg.value, env, vars_out) && known;
  return known;
}

bool Engine::Impl::body_tells(const Node& n, const EnvPtr& env, std::set<int>& vars_out,
                              int depth) {
  constexpr int kMaxCallDepth = 16;
  if (depth > kMaxCallDepth) return false;
  // The Env of a `new` or forall, as the run makes it (the checker's slots), with fresh
  // locals and indexes: not variables.
  auto scratch = [&](size_t locals) {
    auto e = std::make_shared<Env>();
    e->self = env->self;
    e->parent = env;
    e->locals.assign(locals, Binding::constant(0.0));
    e->placeholder_locals = true;
    return e;
  };
  switch (n.kind) {
    case NodeKind::kTell: {
      const Expr& e = *n.expr;
      if (e.kind != ExprKind::kCall) {
        // An equation can change any real it mentions; a bool only through a bool tell.
        std::set<int> mentioned;
        bool known = mentioned_vars(e, *env, mentioned);
        bool bool_tell = !is_equation(e, *env);
        for (int v : mentioned) {
          if (bool_tell || model.vars[static_cast<size_t>(v)].type != lang::TypeKind::kBool)
            vars_out.insert(v);
        }
        return known;
      }
      if (e.a->resolution.kind == lang::Resolution::kPrint ||
          e.a->resolution.kind == lang::Resolution::kError)
        return true;
      auto c = ctx();
      Ref m;
      try {
        m = resolve(*e.a, *env, c);
      } catch (const RunError&) {
        return false;
      }
      if (m.kind != Ref::kMethod || m.binding == nullptr || m.binding->node == nullptr)
        return false;
      const Node& method = *m.binding->node;
      auto menv = std::make_shared<Env>();
      menv->self = m.object;
      menv->locals.assign(method.params.size(), Binding::constant(0.0));
      menv->placeholder_locals = true;
      return body_tells(*method.block, menv, vars_out, depth + 1);
    }
    case NodeKind::kNew:
      return body_tells(*n.body, scratch(n.declarators.size()), vars_out, depth);
    case NodeKind::kForall:
      return body_tells(*n.body, scratch(1), vars_out, depth);
    case NodeKind::kWait: {
      // A wait whose delay reads no variable and is > 0 runs its body at a later instant:
      // it tells nothing at this one.
      std::set<int> reads;
      if (mentioned_vars(*n.expr, *env, reads) && reads.empty()) {
        try {
          auto c = ctx();
          if (eval(*n.expr, *env, c) > 0.0) return true;
        } catch (const RunError&) {
        }
      }
      break;
    }
    default:
      break;
  }
  bool known = true;
  for (const auto& i : n.items) known = body_tells(*i, env, vars_out, depth) && known;
  if (n.body) known = body_tells(*n.body, env, vars_out, depth) && known;
  if (n.else_body) known = body_tells(*n.else_body, env, vars_out, depth) && known;
  return known;
}

bool Engine::Impl::guard_could_change(const Ask& a) {
  if (batch_pending) {
    return !settled(*a.node->expr, a.env, {a.node->body.get(), a.node->else_body.get()},
                    *batch_pending);
  }
  return !settled(*a.node->expr, a.env, {a.node->body.get(), a.node->else_body.get()},
                  pending_tells(false));
}

bool Engine::Impl::interferes(const Node* body_a, const Expr& guard_a, const Node* body_b,
                              const Expr& guard_b, const EnvPtr& env_a, const EnvPtr& env_b) {
  auto reads = [&](const Expr& g, const EnvPtr& env) {
    std::set<int> r;
    bool known = mentioned_vars(g, *env, r);
    // A bool told from an expression reads what that expression reads.
    for (const auto& b : bools) {
      if (b.value != nullptr && r.count(b.var))
        known = mentioned_vars(*b.value, *b.env, r) && known;
    }
    return std::make_pair(known, r);
  };
  auto changes = [&](const Node* body, const EnvPtr& benv, const Expr& g, const EnvPtr& genv) {
    const auto& [known_t, told] = tells_of(body, benv);
    auto [known_r, read] = reads(g, genv);
    if (!known_t || !known_r) return true;
    for (int v : told) {
      if (read.count(v)) return true;
    }
    return false;
  };
  return changes(body_a, env_a, guard_b, env_b) || changes(body_b, env_b, guard_a, env_a);
}

bool Engine::Impl::decide_order(const Expr* guard, bool can_wait) {
  if (!can_wait) return true;
  size_t k = decisions_made.size();
  bool fire = true;
  if (decisions_given != nullptr && k < decisions_given->size()) {
    fire = (*decisions_given)[k].fire;
  }
  decisions_made.push_back({nullptr, nullptr, fire, fire, guard});
  return fire;
}

bool Engine::Impl::decide_default(const Ask& a) {
  size_t k = decisions_made.size();
  bool fire = true;
  if (decisions_given != nullptr && k < decisions_given->size()) {
    fire = (*decisions_given)[k].fire;
  }
  decisions_made.push_back({a.node, a.env.get(), fire, fire && guard_could_change(a)});
  return fire;
}

void Engine::Impl::point_phase(std::vector<Job> due, const std::string& cause,
                               const std::vector<Equation>& extra) {
  auto range_of = [](const DefaultDecision& d) {
    return d.guard != nullptr ? d.guard->range : d.node->expr->range;
  };
  ++stats.point_phases;
  check_zeno();
  for (auto& v : model.vars) v.left = v.value;
  first_fresh = stats.point_phases == 1 ? 0 : static_cast<int>(nvars());
  rec.row(t, model, true);
  long asleep = 0;
  for (auto& p : persistent) {
    if (p.dormant && !alive(p.job.scope)) dormant_index.tells_valid = false;  // it leaves the sums
    if (p.since >= stats.point_phases || !alive(p.job.scope)) continue;
    // A sleeper stays asleep; another may fall asleep (dormant.cc).
    if (p.dormant || try_sleep(p)) {
      ++asleep;
      continue;
    }
    due.push_back(p.job);
  }
  stats.asleep_peak = std::max(stats.asleep_peak, asleep);
  std::erase_if(persistent, [](const Persistent& p) { return !alive(p.job.scope); });
  stats.persistent_peak = std::max(stats.persistent_peak, static_cast<long>(persistent.size()));
  drop_dead_child_envs();
  for (auto& w : watchers) w.fired_now = false;

  InstantSnapshot start = snapshot();
  std::vector<DefaultDecision> given;
  struct Found {
    std::vector<DefaultDecision> decisions;
    std::vector<double> values;
  };
  std::vector<Found> found;
  std::optional<RunError> first_error;
  int attempts = 0;
  bool last_stands = false;  // the state now is that of found[0]
  while (true) {
    poll_interrupt();
    if (attempts > 0) restore(start);
    ++attempts;
    ++stats.instant_attempts;
    decisions_made.clear();
    decisions_given = &given;
    bool consistent = false;
    try {
      attempt_instant(due, extra);
      consistent = true;
    } catch (const RunError& e) {
      if (!first_error) first_error = e;
    }
    decisions_given = nullptr;
    last_stands = false;
    if (consistent) {
      std::vector<double> values;
      for (const auto& v : model.vars) values.push_back(v.value);
      bool same = false;
      for (const auto& f : found) same = same || f.values == values;
      if (!same) found.push_back({decisions_made, std::move(values)});
      last_stands =
          found[0].values.size() == nvars() &&
          std::equal(found[0].values.begin(), found[0].values.end(), model.vars.begin(),
                     model.vars.end(), [](double x, const Variable& v) { return x == v.value; });
    }
    // The next choice, depth first: the last decision that fired and can be skipped is
    // skipped, and everything after it decided afresh.
    std::vector<DefaultDecision> next = decisions_made;
    while (!next.empty() && !(next.back().fire && next.back().can_skip)) next.pop_back();
    if (next.empty() || found.size() > 1) break;
    if (attempts >= kMaxDefaultAttempts) {
      throw RunError(range_of(next.back()),
                     fmt::format("at t = {}: the defaults of this instant have more than {} "
                                 "combinations to search; not supported yet: a model whose "
                                 "defaults depend on each other this much",
                                 t, kMaxDefaultAttempts));
    }
    next.back().fire = false;
    given = std::move(next);
  }
  if (found.size() > 1) {
    bool order = false;
    for (size_t k = 0; k < 2; ++k) {
      for (const auto& d : found[k].decisions) order = order || d.guard != nullptr;
    }
    RunError err(
        found[0].decisions.empty() ? lang::SourceRange{} : range_of(found[0].decisions[0]),
        fmt::format("at t = {}: the {} of this instant allow more than one "
                    "consistent outcome, so the model does not say what happens",
                    t, order ? "firing order of the guards and the defaults" : "defaults"));
    for (size_t k = 0; k < 2; ++k) {
      for (const auto& d : found[k].decisions) {
        const char* what = d.guard != nullptr
                               ? (d.fire ? "this condition fires first"
                                         : "this condition waits for another that holds")
                               : (d.fire ? "this condition does not hold, so its default fires"
                                         : "this condition holds");
        err.notes.push_back({range_of(d), fmt::format("outcome {}: {}", k + 1, what)});
      }
    }
    throw err;
  }
  if (found.empty()) {
    if (first_error) throw *first_error;
    throw RunError({}, fmt::format("at t = {}: no consistent choice of defaults", t));
  }
  if (!last_stands) {
    // The last attempt is not the one that stands: replay the one that does.
    restore(start);
    given = found[0].decisions;
    decisions_made.clear();
    decisions_given = &given;
    attempt_instant(due, extra);
    decisions_given = nullptr;
  }
  // Prints show the instant's final values: those left to the interval once it has made
  // them consistent (flush_deferred_row).
  if (values_left_to_interval) {
    deferred_prints = prints;
  } else {
    for (const auto& p : prints) do_print(p);
  }
  // Watchers are judged at the instant here, and on its right limit at the start of the
  // next interval (interval_phase; docs/semantics.md, "Edges").
  for (auto& w : watchers) {
    if (!alive(w.scope) || w.done) continue;
    auto c = ctx();
    w.at_instant = eval_bool(*w.cond, *w.env, c);
    if (w.kind == Watcher::kWatching && w.at_instant) {
      w.target->aborted = true;
      w.done = true;
    }
  }
  std::erase_if(watchers, [](const Watcher& w) { return w.done || !alive(w.scope); });
  right_roots = std::move(zero_atoms);
  zero_atoms.clear();
  std::vector<int> changed;
  for (size_t i = 0; i < nvars(); ++i) {
    if (!model.vars[i].local && model.vars[i].value != model.vars[i].left) {
      changed.push_back(static_cast<int>(i));
    }
  }
  rec.event(t, cause, changed, model);
  if (values_left_to_interval) {
    deferred_row = true;
  } else {
    rec.row(t, model, false);
  }
  advance_output_past(t);  // the point's rows stand for an output time that falls on it
  stats.variables = static_cast<long>(nvars());
}

void Engine::Impl::flush_deferred_row() {
  std::vector<Job> p = std::move(deferred_prints);
  deferred_prints.clear();
  for (const auto& job : p) do_print(job);
  if (!deferred_row) return;
  deferred_row = false;
  rec.row(t, model, false);
}

void Engine::Impl::edge_instant() {
  std::string cause = "right limit of";
  for (const auto& w : watchers) {
    if (w.pending) cause += " " + where(w.cond->range);
  }
  for (const auto& c : edge_causes) cause += " " + c;
  edge_causes.clear();
  point_phase({}, cause);  // zero_atoms: the right limit's (interval_phase)
}

}  // namespace hcc::runtime
