// Dormant persistent agents (docs/semantics.md, "Dormant agents"): a `hence` or `always`
// made only of asks without a default, each with a top-level conjunct that is false and
// reads only discrete variables and constants (a witness), cannot act until one of those
// variables changes value. Such an agent sleeps: it is not run at the instants nor
// collected into the intervals (but for the atoms an interval must still watch) until a
// solve changes what its witnesses read, or a body pending at the instant could.
#include <algorithm>
#include <cmath>

#include "runtime/engine_impl.h"
#include "solver/ops.h"

namespace hcc::runtime {

namespace {

// Above this magnitude a comparison of integers could fall within kBoundaryTolerance of
// its boundary (1e-9 relative to 1 + |a| + |b|: 0.002 at 1e6, against a difference of at
// least 1), so eval's judgement and the exact one below might differ: no witness there.
constexpr double kExactIntegers = 1e6;

bool exact_integer(double x) { return std::abs(x) <= kExactIntegers && x == std::floor(x); }

lang::BinaryOp flipped(lang::BinaryOp op) {
  switch (op) {
    case lang::BinaryOp::kLt:
      return lang::BinaryOp::kGt;
    case lang::BinaryOp::kLe:
      return lang::BinaryOp::kGe;
    case lang::BinaryOp::kGt:
      return lang::BinaryOp::kLt;
    case lang::BinaryOp::kGe:
      return lang::BinaryOp::kLe;
    default:
      return op;  // == and !=
  }
}

bool is_comparison(lang::BinaryOp op) {
  return op == lang::BinaryOp::kEq || op == lang::BinaryOp::kNe || op == lang::BinaryOp::kLt ||
         op == lang::BinaryOp::kLe || op == lang::BinaryOp::kGt || op == lang::BinaryOp::kGe;
}

void conjuncts(const Expr& e, std::vector<const Expr*>& out) {
  if (e.kind == ExprKind::kBinary && e.binary_op == lang::BinaryOp::kAnd) {
    conjuncts(*e.a, out);
    conjuncts(*e.b, out);
    return;
  }
  out.push_back(&e);
}

}  // namespace

std::shared_ptr<const Dormancy> Engine::Impl::make_dormancy(const Job& job) {
  auto d = std::make_shared<Dormancy>();
  std::vector<const Node*> ask_nodes;
  auto gather = [&](auto& self, const Node& n) -> bool {
    if (n.kind == NodeKind::kIf) {
      if (n.else_body) return false;
      ask_nodes.push_back(&n);
      return true;
    }
    if (n.kind != NodeKind::kBlock) return false;
    for (const auto& item : n.items) {
      if (!self(self, *item)) return false;
    }
    return true;
  };
  if (!gather(gather, *job.node) || ask_nodes.empty()) return d;
  const Env& env = *job.env;
  // A name or member that is a discrete variable (its index) or a constant (-1, value).
  auto var_or_const = [&](const Expr& e, int& var, double& value) {
    if (e.kind == ExprKind::kNumber || e.kind == ExprKind::kBool) {
      auto c = ctx();
      value = eval(e, env, c);
      var = -1;
      return true;
    }
    if (e.kind != ExprKind::kName && e.kind != ExprKind::kMember) return false;
    // (`w[i].armed` names another variable when i changes: no witness)
    if (!lowering_is_static(e, env)) return false;
    try {
      auto c = ctx();
      Ref r = resolve(e, env, c);
      if (r.kind == Ref::kConst) {
        value = eval(e, env, c);
        var = -1;
        return true;
      }
      if (r.kind == Ref::kVar && model.vars[static_cast<size_t>(r.var)].discrete &&
          model.vars[static_cast<size_t>(r.var)].type != lang::TypeKind::kReal) {
        var = r.var;
        return true;
      }
    } catch (const RunError&) {
    }
    return false;
  };
  auto candidate = [&](const Expr& x, Witness& w) {
    const Expr* e = &x;
    bool negated = false;
    while (e->kind == ExprKind::kUnary && e->unary_op == lang::UnaryOp::kNot) {
      negated = !negated;
      e = e->a.get();
    }
    int var = -1;
    double value = 0.0;
    if (e->type == lang::TypeKind::kBool && var_or_const(*e, var, value)) {
      if (var < 0) {
        if ((value != 0.0) != negated) return false;  // a constant true: no witness
        w = {Witness::kFalse};
        return true;
      }
      if (model.vars[static_cast<size_t>(var)].type != lang::TypeKind::kBool) return false;
      w = {Witness::kBool, var, negated};
      return true;
    }
    if (negated || e->kind != ExprKind::kBinary || !is_comparison(e->binary_op)) return false;
    int va = -1, vb = -1;
    double ka = 0.0, kb = 0.0;
    if (!var_or_const(*e->a, va, ka) || !var_or_const(*e->b, vb, kb)) return false;
    if ((va < 0) == (vb < 0)) return false;  // one variable and one constant
    double k = va < 0 ? ka : kb;
    if (!exact_integer(k)) return false;
    w = {Witness::kCompare, va >= 0 ? va : vb, false,
         va >= 0 ? e->binary_op : flipped(e->binary_op), k};
    return true;
  };
  std::set<int> reach;
  for (const Node* a : ask_nodes) {
    std::vector<const Expr*> cs;
    conjuncts(*a->expr, cs);
    std::vector<Witness> ws;
    for (const Expr* cj : cs) {
      Witness w;
      if (candidate(*cj, w)) ws.push_back(w);
    }
    if (ws.empty()) return std::make_shared<Dormancy>();
    d->asks.push_back(std::move(ws));
    if (!mentioned_vars(*a->expr, env, reach)) d->reach_known = false;
    std::set<int> told;
    if (!body_tells(*a->body, job.env, told)) {
      d->reach_known = false;
      d->tells_known = false;
    }
    reach.insert(told.begin(), told.end());
    d->tells.push_back({a->body.get(), std::vector<int>(told.begin(), told.end())});
    for_each_atom(*a->expr, [&](const Expr& atom) {
      std::set<int> reads;
      bool known = mentioned_vars(atom, env, reads);
      bool live = !known;
      for (int v : reads) live = live || !model.vars[static_cast<size_t>(v)].discrete;
      // time and prev(x) read no variable but change through an interval
      std::vector<const Expr*> stack{&atom};
      while (!live && !stack.empty()) {
        const Expr* x = stack.back();
        stack.pop_back();
        if (x->kind == ExprKind::kCall || x->kind == ExprKind::kDerivative ||
            x->kind == ExprKind::kSum || x->kind == ExprKind::kIndex ||
            (x->kind == ExprKind::kName && x->resolution.kind == lang::Resolution::kTime)) {
          live = true;
        }
        for (const auto* y : {x->a.get(), x->b.get(), x->c.get()}) {
          if (y) stack.push_back(y);
        }
        for (const auto& arg : x->args) stack.push_back(arg.value.get());
      }
      if (live) d->live_atoms.push_back(&atom);
    });
  }
  d->reach.assign(reach.begin(), reach.end());
  d->possible = true;
  return d;
}

bool Engine::Impl::try_sleep(Persistent& p) {
  if (!p.dormancy) p.dormancy = make_dormancy(p.job);
  if (!p.dormancy->possible) return false;
  std::vector<WakeKey> wake;
  for (const auto& ws : p.dormancy->asks) {
    const Witness* found = nullptr;
    for (const Witness& w : ws) {
      bool holds = true;  // the witness's conjunct, exactly
      if (w.kind == Witness::kFalse) {
        holds = false;
      } else {
        double x = model.vars[static_cast<size_t>(w.var)].value;
        if (!exact_integer(x)) continue;
        if (w.kind == Witness::kBool) {
          holds = (x != 0.0) != w.negated;
        } else {
          holds = solver::apply_binary(op_of(w.op), x, w.k) != 0.0;
        }
      }
      if (!holds) {
        found = &w;
        break;
      }
    }
    if (found == nullptr) return false;
    if (found->kind == Witness::kBool) {
      wake.push_back({found->var, true, found->negated ? 0.0 : 1.0});
    } else if (found->kind == Witness::kCompare) {
      wake.push_back({found->var, found->op == lang::BinaryOp::kEq, found->k});
    }
  }
  p.wake = std::move(wake);
  p.dormant = true;
  register_sleeper(p);
  return true;
}

void Engine::Impl::register_sleeper(const Persistent& p) {
  auto& ix = dormant_index;
  for (const WakeKey& k : p.wake) {
    double now = model.vars[static_cast<size_t>(k.var)].value;
    ix.seen.emplace(k.var, now);  // (a known one was last seen at this value: wake_changed)
    if (k.equal) {
      ix.on_equal[k.var][k.k].push_back(p.id);
    } else {
      ix.on_change[k.var].push_back(p.id);
    }
    ++ix.registered;
  }
  ++ix.asleep;
  // The sums kept so far take it in (a new sleeper only adds to them).
  if (ix.tells_valid) {
    for (const WakeKey& k : p.wake) {
      if (auto it = ix.tells.find(k.var); it != ix.tells.end()) add_sleeper_tells(it->second, p);
    }
  }
}

void Engine::Impl::add_sleeper_tells(SleeperTells& st, const Persistent& p) {
  const Dormancy& d = *p.dormancy;
  for (const auto& [body, vars] : d.tells) {
    if (!d.tells_known && std::find(st.unknown.begin(), st.unknown.end(), body) == st.unknown.end())
      st.unknown.push_back(body);
    for (int u : vars) {
      if (st.in_tells.emplace(u, body).second) st.tells.push_back({u, body});
    }
  }
  for (int u : d.reach) {
    if (st.in_reach.insert(u).second) st.reach.push_back(u);
  }
  st.reach_known = st.reach_known && d.reach_known;
}

void Engine::Impl::rebuild_dormant_index() {
  dormant_index = DormantIndex{};
  for (const auto& p : persistent) {
    if (p.dormant) register_sleeper(p);
  }
}

Persistent* Engine::Impl::persistent_by_id(long id) {
  auto it = std::lower_bound(persistent.begin(), persistent.end(), id,
                             [](const Persistent& p, long x) { return p.id < x; });
  return it != persistent.end() && it->id == id ? &*it : nullptr;
}

bool Engine::Impl::wake_changed() {
  auto& ix = dormant_index;
  std::vector<int> changed;
  for (auto& [v, seen] : ix.seen) {
    if (model.vars[static_cast<size_t>(v)].value != seen) changed.push_back(v);
  }
  if (changed.empty()) return false;
  std::sort(changed.begin(), changed.end());  // the order of the wakes: not the hash's
  std::vector<long> ids;
  for (int v : changed) {
    double now = model.vars[static_cast<size_t>(v)].value;
    ix.seen[v] = now;
    if (auto it = ix.on_change.find(v); it != ix.on_change.end()) {
      ids.insert(ids.end(), it->second.begin(), it->second.end());
      ix.registered -= it->second.size();
      ix.on_change.erase(it);
    }
    if (auto it = ix.on_equal.find(v); it != ix.on_equal.end()) {
      if (auto e = it->second.find(now); e != it->second.end()) {
        ids.insert(ids.end(), e->second.begin(), e->second.end());
        ix.registered -= e->second.size();
        it->second.erase(e);
      }
    }
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  bool woke = false;
  if (!ids.empty()) ix.tells_valid = false;  // a sleeper may leave the sums
  for (long id : ids) {
    Persistent* p = persistent_by_id(id);
    if (p == nullptr || !p->dormant || !alive(p->job.scope)) continue;
    p->dormant = false;
    if (ix.asleep > 0) --ix.asleep;
    if (try_sleep(*p)) continue;  // another witness holds it
    Job job = p->job;             // (expand may add to persistent)
    expand(job);
    woke = true;
  }
  // Stale ids (agents woken, dead or registered again) outnumber the sleepers: rebuild.
  constexpr size_t kStaleSlack = 1024;
  if (ix.registered > 4 * ix.asleep + kStaleSlack) rebuild_dormant_index();
  return woke;
}

const Engine::Impl::SleeperTells& Engine::Impl::sleeper_tells(int v) {
  static const SleeperTells kNone;
  auto& ix = dormant_index;
  if (!ix.tells_valid) {
    ix.tells.clear();
    ix.tells_valid = true;
  }
  auto found = ix.tells.find(v);
  if (found != ix.tells.end()) return found->second;
  std::vector<long> ids;
  if (auto it = ix.on_change.find(v); it != ix.on_change.end()) {
    ids.insert(ids.end(), it->second.begin(), it->second.end());
  }
  if (auto it = ix.on_equal.find(v); it != ix.on_equal.end()) {
    for (const auto& [k, list] : it->second) ids.insert(ids.end(), list.begin(), list.end());
  }
  if (ids.empty()) return kNone;
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  SleeperTells st;
  for (long id : ids) {
    const Persistent* p = persistent_by_id(id);
    if (p == nullptr || !p->dormant || !alive(p->job.scope)) continue;
    add_sleeper_tells(st, *p);
  }
  return ix.tells.emplace(v, std::move(st)).first->second;
}

void Engine::Impl::collect_sleeper(const Persistent& p, ModeParts& parts) {
  if (p.dormancy->live_atoms.empty()) return;
  parts.envs.push_back(p.job.env);
  for (const Expr* a : p.dormancy->live_atoms) parts.atoms.push_back({a, p.job.env.get()});
}

}  // namespace hcc::runtime
