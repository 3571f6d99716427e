// Expanding agents: running an agent at an instant (tells, bool tells, asks, watchers,
// waits, the environments of `new` and `forall`), firing method calls and prints, and
// collecting an interval's equations, guards and bool tells (collect).
#include <algorithm>
#include <tuple>

#include "runtime/engine_impl.h"

namespace hcc::runtime {

std::vector<size_t> Engine::Impl::item_order(const Node& block) const {
  std::vector<size_t> order(block.items.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  if (opt.agent_order_seed == 0 || order.size() < 2) return order;
  // The same permutation for the same block every time: seeded by the option and the
  // block's place in the source, never by an address.
  std::uint64_t h = opt.agent_order_seed;
  h = h * 1000003u + static_cast<std::uint64_t>(block.range.file + 1);
  h = h * 1000003u + static_cast<std::uint64_t>(block.range.begin.line);
  h = h * 1000003u + static_cast<std::uint64_t>(block.range.begin.column);
  std::mt19937_64 rng(h);
  for (size_t k = order.size() - 1; k > 0; --k) {  // Fisher-Yates on raw draws
    std::swap(order[k], order[static_cast<size_t>(rng() % (k + 1))]);
  }
  return order;
}

void Engine::Impl::add_persistent(const Job& job) {
  Persistent p;
  p.job = job;
  p.since = stats.point_phases;
  p.id = next_persistent_id++;
  persistent.push_back(std::move(p));
}

bool Engine::Impl::start_wait(const Job& job) {
  const Node& n = *job.node;
  auto c = ctx();
  double d = eval(*n.expr, *job.env, c);
  if (!(d >= 0.0) || !std::isfinite(d)) {
    RunError err(n.expr->range, fmt::format("wait needs a finite delay >= 0, got {}", d));
    err.notes = call_notes(job.env.get());
    throw err;
  }
  if (d == 0.0) {
    expand({n.body.get(), job.env, job.scope});
    return true;
  }
  timers.emplace(t + d, Job{n.body.get(), job.env, job.scope});
  return false;
}

void Engine::Impl::expand(const Job& job) {
  const Node& n = *job.node;
  switch (n.kind) {
    case NodeKind::kTell:
      tell(job);
      break;
    case NodeKind::kBlock:
      for (size_t k : item_order(n)) {
        const auto& item = n.items[k];
        if (lang::is_declaration(item->kind)) {
          throw RunError(item->range,
                         "not supported yet: declarations inside a block at run "
                         "time (use 'new x in ...' for local variables)");
        }
        expand({item.get(), job.env, job.scope});
      }
      break;
    case NodeKind::kIf:
    case NodeKind::kUnless:
      asks.push_back({&n, job.env, job.scope});
      break;
    case NodeKind::kAlways:
      expand({n.body.get(), job.env, job.scope});
      add_persistent({n.body.get(), job.env, job.scope});
      break;
    case NodeKind::kHence:
      add_persistent({n.body.get(), job.env, job.scope});
      break;
    case NodeKind::kWhen:
    case NodeKind::kEvery: {
      Watcher w{n.kind == NodeKind::kWhen ? Watcher::kWhen : Watcher::kEvery,
                n.expr.get(),
                job.env,
                job.scope,
                n.body.get(),
                nullptr};
      watchers.push_back(w);
      break;
    }
    case NodeKind::kWatching: {
      auto inner = std::make_shared<Scope>();
      inner->parent = job.scope;
      watchers.push_back({Watcher::kWatching, n.expr.get(), job.env, job.scope, nullptr, inner});
      expand({n.body.get(), job.env, inner});
      break;
    }
    case NodeKind::kWait: {
      // A delay that reads a variable is the instant's value of it: taken when the instant
      // has reached its fixed point (attempt_instant), not when the wait is met (k told 2
      // at this instant by a tell met later, `wait k` ran after the old k).
      if (const auto& [known, vars] = reads_of(*n.expr, job.env); !known || !vars.empty()) {
        pending_waits.push_back(job);
        break;
      }
      start_wait(job);
      break;
    }
    case NodeKind::kNew: {
      bool made = false;
      EnvPtr env = local_env(job, &made);
      for (size_t i = 0; i < n.declarators.size(); ++i) {
        const lang::Declarator& d = n.declarators[i];
        const Binding& b = env->locals[i];  // slot i: the checker's for the i-th declarator
        // An initial value is read where the `new` is (the checker resolved its names
        // there, outside the new locals): in the enclosing Env.
        if (d.init) eqs.push_back({d.init.get(), job.env, d.init->range, b.var});
      }
      expand({n.body.get(), env, job.scope});
      break;
    }
    case NodeKind::kForall:
      for_each_index(job, [&](const Job& body) {
        poll_interrupt();
        expand(body);
      });
      break;
    default:
      throw RunError(n.range, "internal error: a declaration in agent position");
  }
}

EnvPtr Engine::Impl::child_env(const Job& job, long long index, bool* made) {
  auto key = std::make_tuple(job.node, job.env.get(), index);
  auto it = child_envs.find(key);
  if (it != child_envs.end()) {
    *made = false;
    return it->second.env;
  }
  auto env = std::make_shared<Env>();
  env->self = job.env->self;
  env->parent = job.env;
  child_envs.emplace(key, ChildEnv{env, job.scope});
  *made = true;
  return env;
}

void Engine::Impl::drop_dead_child_envs() {
  for (const auto& [key, ce] : child_envs) {
    if (alive(ce.scope)) continue;
    const Node* n = std::get<0>(key);
    if (n->kind != NodeKind::kNew) continue;  // (a forall's index is no variable)
    DeadLocals dl{ce.env, {}};
    for (size_t i = 0; i < n->declarators.size() && i < ce.env->locals.size(); ++i) {
      const Binding& b = ce.env->locals[i];
      if (b.kind == Binding::kVar) dl.vars.push_back({&n->declarators[i], b.var});
    }
    if (!dl.vars.empty()) dead_locals.push_back(std::move(dl));
  }
  std::erase_if(child_envs, [](const auto& kv) { return !alive(kv.second.scope); });
  // A dead scope's variables are free once nothing holds their environment (a timer of
  // the dead scope, a cached mode's atoms): until then they keep their slots.
  std::erase_if(dead_locals, [&](const DeadLocals& dl) {
    if (!dl.env.expired()) return false;
    for (const auto& [d, var] : dl.vars) free_locals[d].push_back(var);
    return true;
  });
}

void Engine::Impl::reuse_local(int id, Variable v) {
  // As Model::add_state makes them: x, then x', x''... (the slots after the first are the
  // derivatives' variables, linked through derivative_var).
  std::string path = v.path;
  v.derivative_var = model.vars[static_cast<size_t>(id)].derivative_var;
  v.serial = model.next_serial++;
  model.vars[static_cast<size_t>(id)] = std::move(v);
  const Variable& x = model.vars[static_cast<size_t>(id)];
  int below = id;
  for (int dv = x.derivative_var; dv >= 0;) {
    Variable& old = model.vars[static_cast<size_t>(dv)];
    path += "'";
    Variable fresh;
    fresh.path = path;
    fresh.local = x.local;
    fresh.decl = x.decl;
    fresh.made = x.made;
    fresh.derivative_of = below;
    fresh.has_derivative = old.has_derivative;
    fresh.derivative_var = old.derivative_var;
    fresh.serial = model.next_serial++;
    below = dv;
    dv = old.derivative_var;
    old = std::move(fresh);
  }
  locals_reused = true;
}

EnvPtr Engine::Impl::local_env(const Job& job, bool* made) {
  const Node& n = *job.node;
  EnvPtr cenv = child_env(job, 0, made);
  if (!*made) return cenv;
  auto* env = const_cast<Env*>(cenv.get());   // ours: just made, not yet shared
  env->locals.reserve(n.declarators.size());  // slot i: the i-th declarator (the checker's)
  for (const auto& d : n.declarators) {
    if (d.array_size) throw RunError(d.range, "not supported yet: arrays in 'new'");
    Variable v;
    v.path =
        fmt::format("{}#{}.{}", job.env->self ? job.env->self->path : "", ++local_counter, d.name);
    v.local = true;
    v.type = n.type.base == lang::BaseType::kBool  ? lang::TypeKind::kBool
             : n.type.base == lang::BaseType::kInt ? lang::TypeKind::kInt
                                                   : lang::TypeKind::kReal;
    // A state exactly when the checker saw it differentiated, as for `var`.
    v.has_derivative = v.type == lang::TypeKind::kReal && model.checked != nullptr &&
                       model.checked->differentiated.count(&d) > 0;
    v.decl = d.range;
    v.made = stats.point_phases;
    int id = -1;
    if (auto fl = free_locals.find(&d); fl != free_locals.end() && !fl->second.empty()) {
      id = fl->second.back();  // a dead local of this declarator's slot
      fl->second.pop_back();
      reuse_local(id, std::move(v));
      ++stats.locals_reused;
    } else {
      id = model.add_state(std::move(v), d);
    }
    env->locals.push_back(Binding::variable(id));
    ++stats.locals_made;
  }
  return cenv;
}

void Engine::Impl::for_each_index(const Job& job, const std::function<void(const Job&)>& f) {
  const Node& n = *job.node;
  auto c = ctx();
  auto [lo, hi] = range_bounds(*n.expr, *n.expr2, *job.env, c, n.range);
  for (double i = lo; i <= hi; i += 1.0) {
    bool made = false;
    EnvPtr env = child_env(job, static_cast<long long>(i), &made);
    if (made) const_cast<Env*>(env.get())->locals.assign(1, Binding::constant(i));  // slot 0
    f({n.body.get(), env, job.scope});
  }
}

void Engine::Impl::tell(const Job& job) {
  const Expr& e = *job.node->expr;
  if (e.kind == ExprKind::kCall) {
    if (e.a->resolution.kind == lang::Resolution::kPrint ||
        e.a->resolution.kind == lang::Resolution::kError) {
      prints.push_back(job);
    } else {
      calls.push_back({&e, job.env, job.scope, job.node});
    }
    return;
  }
  auto c = ctx();
  if (is_equation(e, *job.env)) {
    eqs.push_back({&e, job.env, job.node->range});
    return;
  }
  if (is_bool(e, *job.env, c)) {
    bool_tell(e, job.env, false);
    return;
  }
  throw RunError(e.range,
                 "not supported yet: constraints other than equations (such as "
                 "inequalities) as tells");
}

bool Engine::Impl::is_equation(const Expr& e, const Env& env) {
  if (e.kind != ExprKind::kBinary || e.binary_op != BinaryOp::kEq) return false;
  auto c = ctx();
  return !is_bool(*e.a, env, c) && !is_bool(*e.b, env, c);
}

void Engine::Impl::bool_tell(const Expr& e, const EnvPtr& env, bool negate) {
  auto c = ctx();
  auto var_of = [&](const Expr& x) -> int {
    Ref r = resolve(x, *env, c);
    if (r.kind == Ref::kVar &&
        model.vars[static_cast<size_t>(r.var)].type == lang::TypeKind::kBool) {
      return r.var;
    }
    return -1;
  };
  if (int v = var_of(e); v >= 0) {
    bools.push_back({v, nullptr, negate, env, e.range});
    return;
  }
  if (e.kind == ExprKind::kUnary && e.unary_op == lang::UnaryOp::kNot) {
    bool_tell(*e.a, env, !negate);
    return;
  }
  if (e.kind == ExprKind::kBinary && e.binary_op == BinaryOp::kEq && !negate) {
    if (int v = var_of(*e.a); v >= 0) {
      bools.push_back({v, e.b.get(), false, env, e.range});
      return;
    }
    if (int v = var_of(*e.b); v >= 0) {
      bools.push_back({v, e.a.get(), false, env, e.range});
      return;
    }
  }
  if (e.kind == ExprKind::kBinary && e.binary_op == BinaryOp::kAnd && !negate) {
    bool_tell(*e.a, env, false);
    bool_tell(*e.b, env, false);
    return;
  }
  throw RunError(e.range,
                 "not supported yet: this boolean constraint (tell a bool variable, "
                 "its negation, or 'b = condition')");
}

void Engine::Impl::fire_call(Call& call) {
  const Expr& e = *call.expr;
  auto c = ctx();
  Ref m = resolve(*e.a, *call.env, c);
  if (m.kind != Ref::kMethod) {
    throw RunError(e.a->range, "only a method can be called as an agent");
  }
  if (++calls_this_instant > kMaxCallsPerInstant) {
    RunError err(e.range, fmt::format("at t = {}: more than {} method calls at one instant (a "
                                      "method that calls itself without a wait in between?)",
                                      t, kMaxCallsPerInstant));
    err.notes = call_notes(call.env.get());
    throw err;
  }
  const Node& method = *m.binding->node;
  auto env = std::make_shared<Env>();
  env->self = m.object;
  env->call_sites.push_back(e.range);
  for (const Env* c0 = call.env.get(); c0 != nullptr; c0 = c0->parent.get()) {
    if (c0->call_sites.empty()) continue;
    for (const auto& r : c0->call_sites) {
      if (env->call_sites.size() >= kMaxCallNotes) break;
      env->call_sites.push_back(r);
    }
    break;
  }
  // The checker's binding of the arguments (the override called has as many parameters as
  // the method the checker saw); the binder is the fallback for an unchecked call.
  auto bound =
      e.args_bound && e.bound_args.size() == method.params.size()
          ? e.bound_args
          : bind_call(lang::param_specs(method.params), e.args,
                      {fmt::format("method '{}'", method.name), e.range, method.name_range});
  env->locals.resize(method.params.size());  // slot i: parameter i (the checker's)
  for (size_t i = 0; i < method.params.size(); ++i) {
    const lang::Param& p = method.params[i];
    const Expr* arg = bound[i];
    if (arg != nullptr && p.type.base == lang::BaseType::kClass) {
      Ref r = resolve(*arg, *call.env, c);  // an object argument binds the object
      Binding b;
      b.kind = Binding::kObject;
      b.object = r.object;
      env->locals[i] = b;
      continue;
    }
    if (auto text = string_value(arg ? *arg : *p.default_value, arg ? *call.env : *env, c)) {
      env->locals[i] = Binding::string(*text);
      continue;
    }
    double v = arg ? eval(*arg, *call.env, c) : eval(*p.default_value, *env, c);
    env->locals[i] = Binding::constant(v);
  }
  expand({method.block.get(), env, call.scope});
}

std::vector<std::pair<lang::SourceRange, std::string>> Engine::Impl::call_notes(const Env* env) {
  std::vector<std::pair<lang::SourceRange, std::string>> notes;
  for (const Env* e = env; e != nullptr; e = e->parent.get()) {
    if (e->call_sites.empty()) continue;
    for (const auto& r : e->call_sites) notes.push_back({r, "called from here"});
    break;
  }
  return notes;
}

RunError Engine::Impl::at_colliding_calls(RunError err, const std::vector<const Env*>& envs,
                                          double time) {
  // The outermost call site of each tell: the last one recorded for its nearest method body
  // (call_sites holds innermost first; past kMaxCallNotes the chain is cut, and the last one
  // kept stands for it).
  std::vector<lang::SourceRange> sites;
  auto before = [](const lang::SourceRange& a, const lang::SourceRange& b) {
    return std::tie(a.file, a.begin.line, a.begin.column) <
           std::tie(b.file, b.begin.line, b.begin.column);
  };
  for (const Env* env : envs) {
    for (const Env* e = env; e != nullptr; e = e->parent.get()) {
      if (e->call_sites.empty()) continue;
      const lang::SourceRange& r = e->call_sites.back();
      bool seen = std::any_of(sites.begin(), sites.end(), [&](const lang::SourceRange& s) {
        return !before(s, r) && !before(r, s);
      });
      if (!seen) sites.push_back(r);
      break;
    }
  }
  if (sites.size() < 2) return err;
  std::sort(sites.begin(), sites.end(), before);
  std::string what = err.what();
  std::string prefix = fmt::format("at t = {}: ", time);
  if (what.rfind(prefix, 0) == 0) what.erase(0, prefix.size());
  std::string inner = fmt::format(" at t = {}:", time);  // "over-determined system at t = 1:"
  if (auto at = what.find(inner); at != std::string::npos) {
    what = what.substr(0, at) + ":" + what.substr(at + inner.size());
  }
  RunError moved(sites.back(), fmt::format("{}calls at the same instant contradict each other: {}",
                                           prefix, what));
  for (size_t i = 0; i + 1 < sites.size(); ++i) {
    moved.notes.push_back({sites[i], "contradicts this call"});
  }
  // Then where the contradiction is, each place once (an over-determined system lists
  // the equations of every call).
  auto same = [&](const lang::SourceRange& a, const lang::SourceRange& b) {
    return !before(a, b) && !before(b, a);
  };
  std::vector<lang::SourceRange> noted;
  auto add = [&](const lang::SourceRange& r, const std::string& text) {
    if (std::any_of(noted.begin(), noted.end(), [&](const auto& n) { return same(n, r); })) return;
    noted.push_back(r);
    moved.notes.push_back({r, text});
  };
  add(err.where(), "the contradiction");
  for (auto& n : err.notes) add(n.first, n.second);
  return moved;
}

void Engine::Impl::do_print(const Job& job) {
  const Expr& e = *job.node->expr;
  std::string line;
  auto c = ctx();
  for (size_t i = 0; i < e.args.size(); ++i) {
    if (i > 0) line += " ";
    line += print_text(*e.args[i].value, *job.env, c);
  }
  if (e.a->resolution.kind == lang::Resolution::kError) {
    RunError err(job.node->range, fmt::format("at t = {}: {}", t, line));
    err.notes = call_notes(job.env.get());
    throw err;
  }
  out << line << "\n";
}

void Engine::Impl::collect(const Job& job, ModeParts& parts) {
  const Node& n = *job.node;
  auto atoms_of = [&](const Expr& g) {
    parts.envs.push_back(job.env);
    for_each_atom(g, [&](const Expr& a) { parts.atoms.push_back({&a, job.env.get()}); });
  };
  switch (n.kind) {
    case NodeKind::kTell: {
      const Expr& e = *n.expr;
      if (e.kind == ExprKind::kCall) return;  // methods and print act at points only
      if (is_equation(e, *job.env)) {
        parts.eqs.push_back({&e, job.env, n.range});
        return;
      }
      // A bool relation: its value is set for the interval; its atoms may end it.
      atoms_of(e);
      parts.bool_tells.push_back({&e, job.env});
      return;
    }
    case NodeKind::kBlock:
      for (size_t k : item_order(n)) collect({n.items[k].get(), job.env, job.scope}, parts);
      return;
    case NodeKind::kIf:
    case NodeKind::kUnless: {
      atoms_of(*n.expr);
      bool holds = guard_right(*n.expr, *job.env);
      if (n.kind == NodeKind::kIf) {
        if (holds) {
          collect({n.body.get(), job.env, job.scope}, parts);
        } else if (n.else_body) {
          collect({n.else_body.get(), job.env, job.scope}, parts);
        }
      } else if (!holds) {
        collect({n.body.get(), job.env, job.scope}, parts);
      }
      return;
    }
    case NodeKind::kAlways:
    case NodeKind::kHence:
      collect({n.body.get(), job.env, job.scope}, parts);
      return;
    case NodeKind::kWhen:
    case NodeKind::kEvery:
    case NodeKind::kWatching:
      atoms_of(*n.expr);
      return;
    case NodeKind::kForall:
      for_each_index(job, [&](const Job& body) {
        poll_interrupt();
        collect(body, parts);
      });
      return;
    case NodeKind::kNew: {
      // The same locals as at the instants (a `new` under always keeps its variables).
      bool made = false;
      EnvPtr env = local_env(job, &made);
      collect({n.body.get(), env, job.scope}, parts);
      return;
    }
    default:
      return;  // wait acts at points only
  }
}

}  // namespace hcc::runtime
