#include "runtime/engine.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <tuple>

#include "runtime/evaluator.h"
#include "solver/ida_solver.h"
#include "solver/index_check.h"
#include "solver/point_solver.h"
#include "solver/structure.h"

namespace hcc::runtime {

using lang::BinaryOp;
using lang::Expr;
using lang::ExprKind;
using lang::Node;
using lang::NodeKind;

namespace {

// A `do ... watching` scope: once aborted, everything started inside it stops.
struct Scope {
  bool aborted = false;
  std::shared_ptr<Scope> parent;
  bool alive() const {
    for (const Scope* s = this; s != nullptr; s = s->parent.get()) {
      if (s->aborted) return false;
    }
    return true;
  }
};
using ScopePtr = std::shared_ptr<Scope>;

bool alive(const ScopePtr& s) { return !s || s->alive(); }

struct Job {
  const Node* node = nullptr;
  EnvPtr env;
  ScopePtr scope;
};

struct Persistent {
  Job job;
  // The instant (EngineStats::point_phases) that started it: it runs at every later instant,
  // including later instants at the same time, and in every interval after it.
  long since;
};

struct Watcher {
  enum Kind { kWhen, kEvery, kWatching } kind;
  const Expr* cond;
  EnvPtr env;
  ScopePtr scope;    // the watcher itself dies with this scope
  const Node* body;  // kWhen, kEvery
  ScopePtr target;   // kWatching: the scope to abort
  bool done = false;
  bool last = false;  // kEvery: the condition's value on the right limit of the last instant
  bool fired_now = false;
  // The condition is false at the instant but true on its right limit (an edge right after
  // the instant): the watcher fires at an instant of its own at the same time.
  bool pending = false;
  bool at_instant = false;  // the condition's value at the end of the last instant
};

struct Ask {
  const Node* node;  // kIf (then, else?) or kUnless (else only)
  EnvPtr env;
  ScopePtr scope;
  bool fired = false;
  bool default_fired = false;
  bool skipped = false;  // the search assumed its guard holds at quiescence
};

struct Equation {
  const Expr* expr;  // a kEq binary, or an initial value (then `init_var` >= 0)
  EnvPtr env;
  lang::SourceRange range;
  int init_var = -1;
};

struct BoolTell {
  int var;
  const Expr* value;  // null: true
  bool negate = false;
  EnvPtr env;
  lang::SourceRange range;
  bool initial = false;  // a declared initial value: the weakest tell, any other one wins
};

struct Call {
  const Expr* expr;
  EnvPtr env;
  ScopePtr scope;
  bool done = false;
};

std::string where(const lang::SourceRange& r) {
  return r.valid() ? fmt::format("line {}:{}", r.begin.line, r.begin.column) : "?";
}

}  // namespace

// Notes after a run error: enough to locate it, not a listing of the whole model.
constexpr size_t kMaxNotes = 8;
// Method calls at one instant: a fleet of a hundred rovers takes a few hundred; past this a
// method calls itself without letting time pass (`method go() { go() }`).
constexpr long kMaxCallsPerInstant = 100000;
// Rounds to settle the plain bools, and the watchers, at the start of an interval.
constexpr int kMaxSettleRounds = 20;
// The search over the defaults of one instant (point_phase) stops after this many attempts:
// each is a full replay of the instant, and independent defaults need one attempt in all.
constexpr int kMaxDefaultAttempts = 64;
// Two times closer than this (relative to max(1, |t|)) are one: an output time that close to
// an instant is that instant's row (IDA cannot step a distance of a few ulps anyway).
constexpr double kSameTime = 1e-12;
// The root filter (interval_phase) uses on_boundary and kCatchUpTime (evaluator.h): a root
// of an atom that started on its boundary, within kCatchUpTime of the start, is its value
// catching up with its right limit, not an event.

struct Engine::Impl {
  Model& model;
  const NativeRegistry& natives;
  EngineOptions opt;
  Recorder& rec;
  std::ostream& out;
  EngineStats stats;
  double t = 0.0;

  std::vector<Persistent> persistent;
  std::vector<Watcher> watchers;
  std::multimap<double, Job> timers;
  std::map<Atom, RootAtom> zero_atoms;  // the roots that caused the current point
  std::vector<lang::SourceRange> recent_guards;
  long local_counter = 0;

  // The point-phase expression pool: Var(i) is variable i, Var(n + i) its derivative.
  solver::ExprPool point_pool;
  std::map<std::vector<int>, std::unique_ptr<solver::PointSolver>> point_cache;
  struct Decision {
    std::vector<int> kept;  // positions of the equations kept
    std::set<int> unknown;
  };
  std::map<std::vector<int>, Decision> decisions;

  struct Mode {
    std::unique_ptr<solver::ExprPool> pool;
    std::unique_ptr<solver::IntervalSolver> ida;
    std::vector<int> unknowns;  // model variable of each DAE unknown
    std::vector<int> params;    // model variable of each parameter slot
    std::vector<Atom> atoms;    // root function k is atom k
    std::vector<EnvPtr> envs;   // the environments of the atoms, kept alive
    std::vector<solver::ExprId> residuals;
  };
  std::map<std::string, std::unique_ptr<Mode>> modes;

  // Per-instant state.
  std::vector<Equation> eqs;
  std::vector<BoolTell> bools;
  std::vector<Ask> asks;
  std::vector<Call> calls;
  std::vector<Job> prints;

  Impl(Model& m, const NativeRegistry& n, EngineOptions o, Recorder& r, std::ostream& p)
      : model(m), natives(n), opt(o), rec(r), out(p) {}

  // Point-phase evaluation: roots that fired hold with equality; inequalities on their
  // boundary are judged by the direction of the crossing.
  std::function<double(const Expr&, const Env&)> slope_fn = [this](const Expr& e, const Env& en) {
    return slope(e, en);
  };
  // At an instant a comparison is judged on the values there: a root's own atom is exactly
  // on its boundary (so `>=` holds and `>` does not); right limits are judged separately.
  // At an instant of its own for edges right after the last one (edge_instant), the
  // instant stands for t+: comparisons on their boundary are judged on the right limit, so
  // the condition that fired a watcher there holds there too.
  EvalContext ctx() {
    if (right_limit_instant)
      return EvalContext{model, &natives, t, false, nullptr, &slope_fn, true};
    return EvalContext{model, &natives, t, false, &zero_atoms, nullptr};
  }
  bool right_limit_instant = false;
  size_t nvars() const { return model.vars.size(); }

  // ------------------------------------------------------------------ expanding agents

  void expand(const Job& job) {
    const Node& n = *job.node;
    switch (n.kind) {
      case NodeKind::kTell:
        tell(job);
        break;
      case NodeKind::kBlock:
        for (const auto& item : n.items) {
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
        persistent.push_back({{n.body.get(), job.env, job.scope}, stats.point_phases});
        break;
      case NodeKind::kHence:
        persistent.push_back({{n.body.get(), job.env, job.scope}, stats.point_phases});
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
        auto c = ctx();
        double d = eval(*n.expr, *job.env, c);
        if (!(d >= 0.0) || !std::isfinite(d)) {
          RunError err(n.expr->range, fmt::format("wait needs a finite delay >= 0, got {}", d));
          err.notes = call_notes(job.env.get());
          throw err;
        }
        if (d == 0.0) {
          expand({n.body.get(), job.env, job.scope});
        } else {
          timers.emplace(t + d, Job{n.body.get(), job.env, job.scope});
        }
        break;
      }
      case NodeKind::kNew: {
        bool made = false;
        EnvPtr env = local_env(job, &made);
        for (const auto& d : n.declarators) {
          const Binding& b = env->locals.at(d.name);
          if (d.init) eqs.push_back({d.init.get(), env, d.init->range, b.var});
        }
        expand({n.body.get(), env, job.scope});
        break;
      }
      case NodeKind::kForall:
        for_each_index(job, [&](const Job& body) { expand(body); });
        break;
      default:
        throw RunError(n.range, "internal error: a declaration in agent position");
    }
  }

  // The environments an agent makes for its body (`new` locals, `forall` indexes) are made
  // once per (agent, environment, index) and reused each time the agent runs again (under
  // always, at every instant and in every interval): the same local variable keeps its slot,
  // so the model does not grow and a recurring mode is found in the cache. Dropped when
  // their scope is aborted.
  struct ChildEnv {
    EnvPtr env;
    ScopePtr scope;
  };
  std::map<std::tuple<const Node*, const Env*, long long>, ChildEnv> child_envs;

  EnvPtr child_env(const Job& job, long long index, bool* made) {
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

  void drop_dead_child_envs() {
    std::erase_if(child_envs, [](const auto& kv) { return !alive(kv.second.scope); });
  }

  // The locals of a `new`: fresh variables the first time, the same ones after.
  EnvPtr local_env(const Job& job, bool* made) {
    const Node& n = *job.node;
    EnvPtr cenv = child_env(job, 0, made);
    if (!*made) return cenv;
    auto* env = const_cast<Env*>(cenv.get());  // ours: just made, not yet shared
    for (const auto& d : n.declarators) {
      if (d.array_size) throw RunError(d.range, "not supported yet: arrays in 'new'");
      Variable v;
      v.path = fmt::format("{}#{}.{}", job.env->self ? job.env->self->path : "", ++local_counter,
                           d.name);
      v.local = true;
      v.type = n.type.base == lang::BaseType::kBool  ? lang::TypeKind::kBool
               : n.type.base == lang::BaseType::kInt ? lang::TypeKind::kInt
                                                     : lang::TypeKind::kReal;
      // A state exactly when the checker saw it differentiated, as for `var`.
      v.has_derivative = v.type == lang::TypeKind::kReal && model.checked != nullptr &&
                         model.checked->differentiated.count(&d) > 0;
      v.decl = d.range;
      int id = model.add_var(std::move(v));
      env->locals[d.name] = Binding::variable(id);
    }
    return cenv;
  }

  // The body of `forall i in lo..hi do A`, once per index, with i bound.
  void for_each_index(const Job& job, const std::function<void(const Job&)>& f) {
    const Node& n = *job.node;
    auto c = ctx();
    auto [lo, hi] = range_bounds(*n.expr, *n.expr2, *job.env, c, n.range);
    for (double i = lo; i <= hi; i += 1.0) {
      bool made = false;
      EnvPtr env = child_env(job, static_cast<long long>(i), &made);
      if (made) const_cast<Env*>(env.get())->locals[n.name] = Binding::constant(i);
      f({n.body.get(), env, job.scope});
    }
  }

  void tell(const Job& job) {
    const Expr& e = *job.node->expr;
    if (e.kind == ExprKind::kCall) {
      if (e.a->kind == ExprKind::kName && (e.a->text == "print" || e.a->text == "error")) {
        prints.push_back(job);
      } else {
        calls.push_back({&e, job.env, job.scope});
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

  // `a = b` between numbers (not bools) is an equation.
  bool is_equation(const Expr& e, const Env& env) {
    if (e.kind != ExprKind::kBinary || e.binary_op != BinaryOp::kEq) return false;
    auto c = ctx();
    return !is_bool(*e.a, env, c) && !is_bool(*e.b, env, c);
  }

  void bool_tell(const Expr& e, const EnvPtr& env, bool negate) {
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

  // ------------------------------------------------------------------ solving an instant

  // Lowers into the point pool. At a point prev(x) is the left limit, read as parameter x
  // (the solve passes the left limits as the parameter vector); within an interval
  // (`interval` true) it is x itself.
  solver::ExprId lower_point(const Expr& e, const Env& env, bool interval = false) {
    auto c = ctx();
    LowerContext lc{point_pool,
                    c,
                    [&](int v) { return point_pool.var(v); },
                    [&](int v) { return point_pool.var(static_cast<int>(nvars()) + v); },
                    [&](int v) { return interval ? point_pool.var(v) : point_pool.param(v); },
                    {}};
    return lower(e, env, lc);
  }

  RunError structure_error(const std::string& what, const std::vector<int>& eq_idx,
                           const std::vector<int>& var_slots) {
    lang::SourceRange first =
        eq_idx.empty() ? lang::SourceRange{} : eqs[static_cast<size_t>(eq_idx[0])].range;
    std::string vars_text;
    for (int s : var_slots) {
      size_t n = nvars();
      std::string name = static_cast<size_t>(s) >= n
                             ? model.vars[static_cast<size_t>(s) - n].path + "'"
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

  // The variable an equation is written for: `x = ...` (or the initial value's variable).
  int lhs_var(const Equation& q) {
    if (q.init_var >= 0) return q.init_var;
    auto c = ctx();
    Ref r = resolve(*q.expr->a, *q.env, c);
    return r.kind == Ref::kVar ? r.var : -1;
  }

  int first_fresh = 0;  // variables from this index on were made at this instant

  // An under-determined part found while the instant is still growing: defaults may yet
  // supply its equations, so it is an error only if it survives to quiescence.
  std::optional<RunError> incomplete;

  // Solves the real equations told at this instant. Continuous and discrete variables keep
  // their left limit unless the equations need them (then they are reset). An
  // under-determined part is set aside (see `incomplete`) and the rest is solved.
  void solve_reals() {
    incomplete.reset();
    size_t n = nvars();
    std::vector<solver::ExprId> res;
    std::vector<int> eq_of;  // res index -> eqs index
    std::vector<std::set<int>> mentions;
    for (size_t k = 0; k < eqs.size(); ++k) {
      const auto& q = eqs[k];
      solver::ExprId r;
      if (q.init_var >= 0) {
        r = point_pool.sub(point_pool.var(q.init_var), lower_point(*q.expr, *q.env));
      } else {
        r = point_pool.sub(lower_point(*q.expr->a, *q.env), lower_point(*q.expr->b, *q.env));
      }
      res.push_back(r);
      eq_of.push_back(static_cast<int>(k));
      auto inc = solver::incidence(point_pool, r);
      mentions.emplace_back(inc.vars.begin(), inc.vars.end());
    }
    std::set<int> unknown;
    std::set<int> fixed_candidates;
    for (const auto& m : mentions) {
      for (int s : m) {
        if (static_cast<size_t>(s) >= n) {
          unknown.insert(s);  // a derivative
          continue;
        }
        const Variable& v = model.vars[static_cast<size_t>(s)];
        if (v.type == lang::TypeKind::kBool) continue;  // bools are set by bool tells
        if (v.discrete || v.has_derivative) {
          fixed_candidates.insert(s);
        } else {
          unknown.insert(s);
        }
      }
    }
    auto to_eqs = [&](const std::vector<int>& local) {
      std::vector<int> v;
      for (int k : local) v.push_back(eq_of[static_cast<size_t>(k)]);
      return v;
    };
    // The structural decisions below (which held variables to free, which equations to set
    // aside) depend only on the equations and the first unknowns: remember them.
    std::vector<int> key0;
    for (auto r : res) key0.push_back(r.index);
    key0.push_back(-1);
    key0.insert(key0.end(), unknown.begin(), unknown.end());
    // Keeps only the equations at the positions `keep` says yes to.
    auto filter = [&](const std::function<bool(int)>& keep) {
      std::vector<solver::ExprId> res2;
      std::vector<int> eq2;
      std::vector<std::set<int>> men2;
      for (size_t k = 0; k < res.size(); ++k) {
        if (!keep(static_cast<int>(k))) continue;
        res2.push_back(res[k]);
        eq2.push_back(eq_of[k]);
        men2.push_back(mentions[k]);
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
    for (int round = 0; round < 10000; ++round) {
      if (res.empty()) return;
      std::vector<int> unk(unknown.begin(), unknown.end());
      std::vector<int> key;
      for (auto r : res) key.push_back(r.index);
      key.push_back(-1);
      key.insert(key.end(), unk.begin(), unk.end());
      auto it = point_cache.find(key);
      if (it == point_cache.end()) {
        try {
          // Residuals read prev(x) as parameters, so a recurring instant structure finds
          // its solver here.
          auto ps = std::make_unique<solver::PointSolver>(point_pool, res, unk);
          it = point_cache.emplace(key, std::move(ps)).first;
        } catch (const solver::StructureError& se) {
          const auto& sr = se.result();
          if (!sr.overdetermined_equations.empty()) {
            // Free as many held variables as there are surplus equations, by priority: made
            // at this instant, then written for by an equation (`v = -e * prev(v)`), then
            // the others in the order the equations mention them.
            size_t surplus =
                sr.overdetermined_equations.size() - sr.overdetermined_variables.size();
            std::vector<int> fresh, lhs, other;
            for (int k : sr.overdetermined_equations) {
              int l = lhs_var(eqs[static_cast<size_t>(eq_of[static_cast<size_t>(k)])]);
              for (int sl : mentions[static_cast<size_t>(k)]) {
                if (!fixed_candidates.count(sl) || unknown.count(sl)) continue;
                auto& bucket = sl >= first_fresh ? fresh : (sl == l ? lhs : other);
                if (std::find(bucket.begin(), bucket.end(), sl) == bucket.end())
                  bucket.push_back(sl);
              }
            }
            std::vector<int> order = fresh;
            for (int v : lhs) {
              if (std::find(order.begin(), order.end(), v) == order.end()) order.push_back(v);
            }
            for (int v : other) {
              if (std::find(order.begin(), order.end(), v) == order.end()) order.push_back(v);
            }
            if (!order.empty() && surplus > 0) {
              for (size_t i = 0; i < order.size() && i < surplus; ++i) unknown.insert(order[i]);
              continue;
            }
            // The initial value of a discrete or algebraic variable is the weakest tell: when
            // it over-determines its variable (a command at t = 0 sets it too), it gives way.
            // (A state's initial value stays: a constraint on states is reported below.)
            {
              std::vector<int> inits;
              for (int k : sr.overdetermined_equations) {
                int v = eqs[static_cast<size_t>(eq_of[static_cast<size_t>(k)])].init_var;
                if (v >= 0 && !model.vars[static_cast<size_t>(v)].has_derivative)
                  inits.push_back(k);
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
              throw structure_error(
                  std::string(t == 0.0 ? "the initial values over-determine the differential "
                                         "variables, or "
                                       : "") +
                      "an equation constrains differential variables directly (a DAE of index "
                      "2 or more; not supported yet: index reduction; differentiate the "
                      "constraint, e.g. to the acceleration level): over-determined system",
                  to_eqs(sr.overdetermined_equations), states);
            }
            throw structure_error("over-determined system", to_eqs(sr.overdetermined_equations),
                                  slots);
          }
          std::vector<int> slots;
          for (int p : sr.underdetermined_variables) slots.push_back(unk[static_cast<size_t>(p)]);
          if (!incomplete) {
            incomplete = structure_error("under-determined system",
                                         to_eqs(sr.underdetermined_equations), slots);
          }
          // Solve the rest without the under-determined part.
          for (int s : slots) unknown.erase(s);
          set_aside(std::set<int>(sr.underdetermined_equations.begin(),
                                  sr.underdetermined_equations.end()));
          continue;
        }
      }
      std::vector<double> y(2 * n);
      for (size_t i = 0; i < n; ++i) {
        y[i] = model.vars[i].value;
        y[n + i] = model.vars[i].deriv;
      }
      if (!incomplete && !decisions.count(key0)) {
        Decision d;
        for (int q : eq_of) {
          d.kept.push_back(
              static_cast<int>(std::find(eq_of0.begin(), eq_of0.end(), q) - eq_of0.begin()));
        }
        d.unknown = unknown;
        decisions.emplace(key0, std::move(d));
      }
      std::vector<double> left(n);
      for (size_t i = 0; i < n; ++i) left[i] = model.vars[i].left;
      auto result = it->second->solve(y.data(), nullptr, left.data(), t);
      if (!result.ok()) {
        auto where_eqs = to_eqs(result.equations);
        RunError err(
            where_eqs.empty() ? lang::SourceRange{} : eqs[static_cast<size_t>(where_eqs[0])].range,
            fmt::format("the point solve failed at t = {}: {}", t, result.newton.message()));
        for (int k : where_eqs)
          err.notes.push_back({eqs[static_cast<size_t>(k)].range, "in this equation"});
        throw err;
      }
      for (int s : unk) {
        double v = y[static_cast<size_t>(s)];
        if (static_cast<size_t>(s) >= n) {
          model.vars[static_cast<size_t>(s) - n].deriv = v;
        } else {
          model.vars[static_cast<size_t>(s)].value = v;
        }
      }
      return;
    }
  }

  // The value each bool tell in `bools` gives its variable (1 or 0), -1 for a bool no tell
  // mentions. Two tells that disagree are an error at the second.
  // At the start of an interval (`right_limit`) comparisons on their boundary are judged on
  // the right limit, as the interval's guards are.
  std::vector<double> told_bool_values(bool right_limit = false) {
    std::vector<double> next(nvars(), -1.0);
    for (const auto& b : bools) {
      double v = 1.0;
      if (b.value) {
        EvalContext c =
            right_limit ? EvalContext{model, &natives, t, false, nullptr, &slope_fn, true} : ctx();
        v = eval_bool(*b.value, *b.env, c) ? 1.0 : 0.0;
      }
      if (b.negate) v = 1.0 - v;
      double& slot = next[static_cast<size_t>(b.var)];
      if (b.initial) {
        // As for reals, a declared initial value gives way to what the instant tells.
        auto other = std::find_if(bools.begin(), bools.end(),
                                  [&](const BoolTell& o) { return o.var == b.var && !o.initial; });
        if (other != bools.end()) continue;
      }
      if (slot >= 0 && slot != v) {
        throw RunError(b.range, fmt::format("at t = {}: contradictory tells: bool {} is told both "
                                            "true and false",
                                            t, model.vars[static_cast<size_t>(b.var)].path));
      }
      slot = v;
    }
    return next;
  }

  // Real solve and bool tells, to a fixed point (a bool may depend on a real and back).
  void solve_instant() {
    for (int iter = 0; iter < 50; ++iter) {
      solve_reals();
      std::vector<double> next = told_bool_values();
      bool changed = false;
      for (size_t i = 0; i < nvars(); ++i) {
        Variable& v = model.vars[i];
        if (v.type != lang::TypeKind::kBool) continue;
        // Closed world: a plain bool that nothing tells is false; a discrete one keeps.
        double want = next[i] >= 0 ? next[i] : (v.discrete ? v.left : 0.0);
        if (want != v.value) {
          v.value = want;
          changed = true;
        }
      }
      if (!changed) return;
    }
    throw RunError({}, fmt::format("at t = {}: boolean variables keep changing while the instant "
                                   "is solved (a bool defined through its own negation?)",
                                   t));
  }

  // ------------------------------------------------------------------ point phase

  void fire_call(Call& call) {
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
    auto bound = bind_call(lang::param_specs(method.params), e.args,
                           {fmt::format("method '{}'", method.name), e.range, method.name_range});
    for (size_t i = 0; i < method.params.size(); ++i) {
      const lang::Param& p = method.params[i];
      const Expr* arg = bound[i];
      if (arg != nullptr && p.type.base == lang::BaseType::kClass) {
        Ref r = resolve(*arg, *call.env, c);  // an object argument binds the object
        Binding b;
        b.kind = Binding::kObject;
        b.object = r.object;
        env->locals[p.name] = b;
        continue;
      }
      if (auto text = string_value(arg ? *arg : *p.default_value, arg ? *call.env : *env, c)) {
        env->locals[p.name] = Binding::string(*text);
        continue;
      }
      double v = arg ? eval(*arg, *call.env, c) : eval(*p.default_value, *env, c);
      env->locals[p.name] = Binding::constant(v);
    }
    expand({method.block.get(), env, call.scope});
  }

  // The method calls that led to `env` (innermost first), as notes for an error.
  static std::vector<std::pair<lang::SourceRange, std::string>> call_notes(const Env* env) {
    std::vector<std::pair<lang::SourceRange, std::string>> notes;
    for (const Env* e = env; e != nullptr; e = e->parent.get()) {
      if (e->call_sites.empty()) continue;
      for (const auto& r : e->call_sites) notes.push_back({r, "called from here"});
      break;
    }
    return notes;
  }

  void do_print(const Job& job) {
    const Expr& e = *job.node->expr;
    std::string line;
    auto c = ctx();
    for (size_t i = 0; i < e.args.size(); ++i) {
      if (i > 0) line += " ";
      line += print_text(*e.args[i].value, *job.env, c);
    }
    if (e.a->text == "error") {
      RunError err(job.node->range, fmt::format("at t = {}: {}", t, line));
      err.notes = call_notes(job.env.get());
      throw err;
    }
    out << line << "\n";
  }

  // What the bodies still pending at this instant could tell (see attempt_instant): per
  // variable, the bodies that could tell it; and the bodies whose tells are unknown.
  struct PendingTells {
    std::map<int, std::vector<const Node*>> by_var;
    std::vector<const Node*> unknown;
  };
  std::map<std::pair<const Node*, const Env*>, std::pair<bool, std::set<int>>> tells_cache;

  const std::pair<bool, std::set<int>>& tells_of(const Node* body, const EnvPtr& env) {
    auto key = std::make_pair(body, env.get());
    auto it = tells_cache.find(key);
    if (it != tells_cache.end()) return it->second;
    std::set<int> vars;
    bool known = body_tells(*body, env, vars);
    return tells_cache.emplace(key, std::make_pair(known, std::move(vars))).first->second;
  }

  // The bodies that could still run at this instant, and what they could tell: the asks,
  // defaults and watchers whose guards allow them to fire now, closed over those whose
  // guards read something an enabled body could tell.
  PendingTells pending_tells() {
    struct Candidate {
      const Node* body;
      EnvPtr env;
      const Expr* guard;
      bool enabled;
    };
    std::vector<Candidate> cands;
    for (const auto& a : asks) {
      if (a.fired || a.default_fired || a.skipped) continue;
      auto c = ctx();
      bool holds = eval_bool(*a.node->expr, *a.env, c);
      if (a.node->kind == NodeKind::kIf)
        cands.push_back({a.node->body.get(), a.env, a.node->expr.get(), holds});
      const Node* d =
          a.node->kind == NodeKind::kUnless ? a.node->body.get() : a.node->else_body.get();
      if (d) cands.push_back({d, a.env, a.node->expr.get(), !holds});
    }
    for (const auto& w : watchers) {
      if (w.kind == Watcher::kWatching || w.done || w.fired_now || !alive(w.scope)) continue;
      auto c = ctx();
      bool ready =
          w.pending || (eval_bool(*w.cond, *w.env, c) && (w.kind == Watcher::kWhen || !w.last));
      cands.push_back({w.body, w.env, w.cond, ready});
    }
    PendingTells p;
    std::set<int> told;
    bool any_unknown = false;
    std::vector<bool> added(cands.size(), false);
    auto add = [&](size_t k) {
      added[k] = true;
      const auto& [known, vars] = tells_of(cands[k].body, cands[k].env);
      if (!known) {
        p.unknown.push_back(cands[k].body);
        any_unknown = true;
      }
      for (int v : vars) {
        p.by_var[v].push_back(cands[k].body);
        told.insert(v);
      }
    };
    for (size_t k = 0; k < cands.size(); ++k) {
      if (cands[k].enabled) add(k);
    }
    for (bool grew = true; grew;) {
      grew = false;
      for (size_t k = 0; k < cands.size(); ++k) {
        if (added[k]) continue;
        std::set<int> reads;
        bool known = mentioned_vars(*cands[k].guard, *cands[k].env, reads);
        bool meets = any_unknown || (!known && !told.empty());
        for (int v : reads) meets = meets || told.count(v) > 0;
        if (!meets) continue;
        add(k);
        grew = true;
      }
    }
    return p;
  }

  // No pending body but the guard's own (`own`) could tell what the guard reads.
  bool settled(const Expr& guard, const EnvPtr& env, std::initializer_list<const Node*> own,
               const PendingTells& p) {
    auto is_own = [&](const Node* b) { return std::find(own.begin(), own.end(), b) != own.end(); };
    for (const Node* b : p.unknown) {
      if (!is_own(b)) return false;
    }
    std::set<int> reads;
    if (!mentioned_vars(guard, *env, reads)) return p.unknown.empty() && p.by_var.empty();
    for (int v : reads) {
      auto it = p.by_var.find(v);
      if (it == p.by_var.end()) continue;
      for (const Node* b : it->second) {
        if (!is_own(b)) return false;
      }
    }
    return true;
  }

  // A default could fire now (its guard does not hold).
  bool can_default(const PendingTells&) {
    for (auto& a : asks) {
      bool has_default = a.node->kind == NodeKind::kUnless || a.node->else_body;
      if (!has_default || a.fired || a.default_fired || a.skipped) continue;
      auto c = ctx();
      if (!eval_bool(*a.node->expr, *a.env, c)) return true;
    }
    return false;
  }

  // One attempt at the instant from its start (see point_phase): expand what is due, then
  // solve, call, ask, watch and take defaults to a fixed point. Throws when the point it
  // reaches is inconsistent (a paradox, an over-determined system, ...).
  long calls_this_instant = 0;

  void attempt_instant(const std::vector<Job>& due, const std::vector<Equation>& extra) {
    tells_cache.clear();
    calls_this_instant = 0;
    eqs.clear();
    bools.clear();
    asks.clear();
    calls.clear();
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
      if (guard > 100000)
        throw RunError({}, fmt::format("at t = {}: the instant does not reach a fixed point", t));
      solve_instant();
      bool progress = false;
      for (size_t i = 0; i < calls.size(); ++i) {
        if (calls[i].done) continue;
        calls[i].done = true;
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
      PendingTells pending = pending_tells();
      for (int pass = 0; pass < 2 && !progress; ++pass) {
        bool settled_only = pass == 0;
        for (size_t i = 0; i < asks.size() && !progress; ++i) {
          if (asks[i].fired || asks[i].default_fired || asks[i].node->kind == NodeKind::kUnless)
            continue;
          auto c = ctx();
          if (!eval_bool(*asks[i].node->expr, *asks[i].env, c)) continue;
          if (settled_only &&
              !settled(*asks[i].node->expr, asks[i].env,
                       {asks[i].node->body.get(), asks[i].node->else_body.get()}, pending))
            continue;
          asks[i].fired = true;
          recent_guards.push_back(asks[i].node->expr->range);
          Ask copy = asks[i];
          expand({copy.node->body.get(), copy.env, copy.scope});
          progress = true;  // re-solve before judging the next guard: this body may change it
        }
        for (size_t i = 0; i < watchers.size() && !progress; ++i) {
          Watcher& w = watchers[i];
          if (w.kind == Watcher::kWatching || w.done || w.fired_now || !alive(w.scope)) continue;
          auto c = ctx();
          bool now = w.pending || eval_bool(*w.cond, *w.env, c);
          if (!(now && (w.pending || w.kind == Watcher::kWhen || !w.last))) continue;
          if (settled_only && !w.pending && !settled(*w.cond, w.env, {w.body, nullptr}, pending))
            continue;
          w.pending = false;
          w.fired_now = true;
          if (w.kind == Watcher::kWhen) w.done = true;
          recent_guards.push_back(w.cond->range);
          Job body{w.body, w.env, w.scope};
          expand(body);
          progress = true;
        }
        if (settled_only && !progress && can_default(pending)) break;  // defaults first
      }
      if (progress) continue;
      for (size_t i = 0; i < asks.size(); ++i) {
        Ask& a = asks[i];
        bool has_default = a.node->kind == NodeKind::kUnless || a.node->else_body;
        if (!has_default || a.fired || a.default_fired || a.skipped) continue;
        auto c = ctx();
        if (!eval_bool(*a.node->expr, *a.env, c)) {
          if (!decide_default(a)) {
            a.skipped = true;  // assumed to hold at quiescence (checked below)
            progress = true;
            break;
          }
          a.default_fired = true;
          const Node* body =
              a.node->kind == NodeKind::kUnless ? a.node->body.get() : a.node->else_body.get();
          Ask copy = a;
          expand({body, copy.env, copy.scope});
          progress = true;
          break;  // one default at a time, then back to the asks
        }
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

  // ------------------------------------------------------------------ defaults (Default cc)
  //
  // A default (`if c then A else B`, `unless c then B`) fires B when c is not entailed at
  // quiescence. A choice of defaults stands only if the quiescent point it leads to is
  // consistent with its assumptions: every default that fired still does not entail its
  // guard, and every default assumed to be entailed (skipped) does entail it. The instant
  // is a search over these choices: each attempt replays the instant from its start with a
  // list of decisions (fire or skip, in the order the defaults come up); a default can be
  // skipped only if something else in the instant could still make its guard hold (its
  // guard reads a variable that a body not yet run, or a method call, could tell). The
  // result must be the only consistent point: none is a paradox, several an ambiguity,
  // both errors naming the defaults. The order in which defaults come up (textual) decides
  // only how the search proceeds, never which result stands.

  // The mutable state an attempt at the instant changes, to replay it from the start.
  struct InstantSnapshot {
    std::vector<Persistent> persistent;
    std::vector<Watcher> watchers;
    std::multimap<double, Job> timers;
    std::vector<Variable> vars;
    std::map<std::tuple<const Node*, const Env*, long long>, ChildEnv> child_envs;
    long local_counter = 0;
    size_t recent_guards = 0;
  };
  InstantSnapshot snapshot() const {
    return {persistent,          watchers, timers, model.vars, child_envs, local_counter,
            recent_guards.size()};
  }
  void restore(const InstantSnapshot& s) {
    persistent = s.persistent;
    watchers = s.watchers;
    timers = s.timers;
    model.vars = s.vars;
    child_envs = s.child_envs;
    local_counter = s.local_counter;
    if (recent_guards.size() > s.recent_guards) recent_guards.resize(s.recent_guards);
  }

  // One decision of the search: the default, what was chosen, and whether skipping it is
  // worth trying.
  struct DefaultDecision {
    const Node* node;
    const Env* env;
    bool fire;
    bool can_skip;
  };
  std::vector<DefaultDecision> decisions_made;  // this attempt's, in order
  const std::vector<DefaultDecision>* decisions_given = nullptr;

  // The variables an expression mentions at this instant, conservatively: an element of an
  // array whose index is not a constant stands for the whole array; prev(x) is fixed at the
  // instant, so it does not count. False when something cannot be resolved (unknown).
  bool mentioned_vars(const Expr& e, const Env& env, std::set<int>& vars_out) {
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
              r.kind == Ref::kTime || r.kind == Ref::kObject)
            return e.kind == ExprKind::kName || mentioned_vars(*e.a, env, vars_out);
        } catch (const RunError&) {
        }
        return e.kind == ExprKind::kName && e.text == "time";
      }
      case ExprKind::kIndex: {
        try {
          Ref base = resolve(*e.a, env, c);
          if (base.kind == Ref::kVarArray && base.binding) {
            vars_out.insert(base.binding->vars.begin(), base.binding->vars.end());
            return mentioned_vars(*e.b, env, vars_out);
          }
        } catch (const RunError&) {
        }
        return false;
      }
      case ExprKind::kCall:
        if (e.a->kind == ExprKind::kName && e.a->text == "prev") return true;
        break;
      case ExprKind::kSum:
        return false;
      case ExprKind::kDerivative:
        return true;  // x' is not x: telling x' = v leaves x as it is at the instant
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

  // The variables a body could tell (every branch, nested agents, the bodies of the methods
  // it calls). False when that cannot be known (a native method, calls nested too deeply).
  bool body_tells(const Node& n, const EnvPtr& env, std::set<int>& vars_out, int depth = 0) {
    constexpr int kMaxCallDepth = 16;
    if (depth > kMaxCallDepth) return false;
    auto scratch = [&](const std::string& name) {
      auto e = std::make_shared<Env>();
      e->self = env->self;
      e->parent = env;
      e->locals[name] = Binding::constant(0.0);  // fresh locals and indexes: not variables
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
        if (e.a->kind == ExprKind::kName && (e.a->text == "print" || e.a->text == "error"))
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
        for (const auto& p : method.params) menv->locals[p.name] = Binding::constant(0.0);
        return body_tells(*method.block, menv, vars_out, depth + 1);
      }
      case NodeKind::kNew: {
        EnvPtr cur = env;
        for (const auto& d : n.declarators) {
          auto e = std::make_shared<Env>();
          e->self = cur->self;
          e->parent = cur;
          e->locals[d.name] = Binding::constant(0.0);
          cur = e;
        }
        return body_tells(*n.body, cur, vars_out, depth);
      }
      case NodeKind::kForall:
        return body_tells(*n.body, scratch(n.name), vars_out, depth);
      default:
        break;
    }
    bool known = true;
    for (const auto& i : n.items) known = body_tells(*i, env, vars_out, depth) && known;
    if (n.body) known = body_tells(*n.body, env, vars_out, depth) && known;
    if (n.else_body) known = body_tells(*n.else_body, env, vars_out, depth) && known;
    return known;
  }

  // Could something not yet run at this instant make the guard of default `a` hold? Only a
  // body that can still run (pending_tells) and tells what the guard reads.
  bool guard_could_change(const Ask& a) {
    return !settled(*a.node->expr, a.env, {a.node->body.get(), a.node->else_body.get()},
                    pending_tells());
  }

  // The next default decision: the given one when replaying, else fire.
  bool decide_default(const Ask& a) {
    size_t k = decisions_made.size();
    bool fire = true;
    if (decisions_given != nullptr && k < decisions_given->size()) {
      fire = (*decisions_given)[k].fire;
    }
    decisions_made.push_back({a.node, a.env.get(), fire, fire && guard_could_change(a)});
    return fire;
  }

  // ------------------------------------------------------------------ point phase

  // One instant: runs `due` plus the persistent agents, to a fixed point, searching over
  // the defaults' choices (above).
  void point_phase(std::vector<Job> due, const std::string& cause,
                   const std::vector<Equation>& extra = {}) {
    ++stats.point_phases;
    check_zeno();
    for (auto& v : model.vars) v.left = v.value;
    first_fresh = stats.point_phases == 1 ? 0 : static_cast<int>(nvars());
    rec.row(t, model, true);
    for (auto& p : persistent) {
      if (p.since < stats.point_phases && alive(p.job.scope)) due.push_back(p.job);
    }
    std::erase_if(persistent, [](const Persistent& p) { return !alive(p.job.scope); });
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
        throw RunError(next.back().node->expr->range,
                       fmt::format("at t = {}: the defaults of this instant have more than {} "
                                   "combinations to search; not supported yet: a model whose "
                                   "defaults depend on each other this much",
                                   t, kMaxDefaultAttempts));
      }
      next.back().fire = false;
      given = std::move(next);
    }
    if (found.size() > 1) {
      RunError err(found[0].decisions.empty() ? lang::SourceRange{}
                                              : found[0].decisions[0].node->expr->range,
                   fmt::format("at t = {}: the defaults of this instant allow more than one "
                               "consistent outcome, so the model does not say what happens",
                               t));
      for (size_t k = 0; k < 2; ++k) {
        for (const auto& d : found[k].decisions) {
          err.notes.push_back(
              {d.node->expr->range, fmt::format("outcome {}: {}", k + 1,
                                                d.fire ? "this condition does not hold, so its "
                                                         "default fires"
                                                       : "this condition holds")});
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
    for (const auto& p : prints) do_print(p);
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
    zero_atoms.clear();
    std::vector<int> changed;
    for (size_t i = 0; i < nvars(); ++i) {
      if (!model.vars[i].local && model.vars[i].value != model.vars[i].left) {
        changed.push_back(static_cast<int>(i));
      }
    }
    rec.event(t, cause, changed, model);
    rec.row(t, model, false);
    advance_output_past(t);  // the point's rows stand for an output time that falls on it
  }

  // Zeno guard: `zeno_points` point phases in a row, each within `zeno_window` seconds of
  // the one before (a guard chattering at one instant, or events accumulating).
  void check_zeno() {
    if (have_last_point && t - last_point <= opt.zeno_window) {
      ++close_points;
    } else {
      close_points = 0;
      recent_guards.clear();
    }
    have_last_point = true;
    last_point = t;
    if (close_points < opt.zeno_points) return;
    std::set<std::string> guards;
    for (const auto& r : recent_guards) guards.insert(where(r));
    std::string list;
    for (const auto& g : guards) list += (list.empty() ? "" : ", ") + g;
    throw RunError(recent_guards.empty() ? lang::SourceRange{} : recent_guards.back(),
                   fmt::format("Zeno behaviour at t = {}: {} point phases in a row, each within "
                               "{} s of the last (time does not advance); guards that kept "
                               "firing: {}",
                               t, opt.zeno_points, opt.zeno_window, list.empty() ? "none" : list));
  }
  bool have_last_point = false;
  double last_point = 0.0;
  int close_points = 0;

  // Accumulating events (the bouncing ball's impacts): a guard whose last 20 firings are
  // separated by gaps that shrink geometrically (each at most 0.9 of the one before) has an
  // accumulation point t* = t + d r / (1 - r). A geometric run alone proves nothing (a rest
  // rule may end it a few events later), so the run stops only when the gaps have shrunk
  // to the integrator's resolution (opt.zeno_gap, relative to max(1, t)) with t* before the
  // end: integrating on would only meet rounding error (the ball falls through the floor).
  struct Firings {
    std::vector<double> times;  // the last kGaps + 2
    long count = 0;
  };
  std::map<Atom, Firings> firings;
  void check_accumulation(const std::map<Atom, int>& fired) {
    constexpr size_t kGaps = 20;
    for (const auto& [a, direction] : fired) {
      auto& f = firings[a];
      auto& v = f.times;
      ++f.count;
      v.push_back(t);
      if (v.size() > kGaps + 2) v.erase(v.begin());
      if (v.size() < kGaps + 2) continue;
      double worst = 0.0, last_gap = 0.0;
      bool shrinking = true;
      for (size_t i = 2; i < v.size(); ++i) {
        double g0 = v[i - 1] - v[i - 2], g1 = v[i] - v[i - 1];
        if (!(g0 > 0) || g1 > 0.9 * g0) {
          shrinking = false;
          break;
        }
        worst = std::max(worst, g1 / g0);
        last_gap = g1;
      }
      if (!shrinking || last_gap > opt.zeno_gap * std::max(1.0, std::abs(t))) continue;
      double t_star = t + last_gap * worst / (1.0 - worst);
      if (t_star >= opt.t_end) continue;
      std::string object = a.second && a.second->self && !a.second->self->path.empty()
                               ? fmt::format(" (object {})", a.second->self->path)
                               : "";
      throw RunError(a.first->range,
                     fmt::format("Zeno behaviour: this guard{} fired {} times with gaps shrinking "
                                 "geometrically (ratio <= {:.3g}) down to {:.3g} s; its events "
                                 "accumulate near t = {:.6f}, before the end of the run. The "
                                 "model needs a rule for what happens there (e.g. stop bouncing "
                                 "when the rebound speed is small)",
                                 object, f.count, worst, last_gap, t_star));
    }
  }

  // ------------------------------------------------------------------ interval phase

  struct ModeParts {
    std::vector<Equation> eqs;
    std::vector<Atom> atoms;
    std::vector<EnvPtr> envs;  // keeps the environments the atoms point into alive
    std::vector<std::pair<const Expr*, EnvPtr>> bool_tells;
  };

  double slope(const Expr& cmp, const Env& env) {
    // dg/dt for g = a - b along the current trajectory, by a forward extrapolation.
    EvalContext c{model, &natives, t, false, nullptr, nullptr};
    double g0 = eval(*cmp.a, env, c) - eval(*cmp.b, env, c);
    double h = 1e-7 * (1.0 + std::abs(t));
    std::vector<double> saved(nvars());
    for (size_t i = 0; i < nvars(); ++i) {
      saved[i] = model.vars[i].value;
      model.vars[i].value += h * model.vars[i].deriv;
    }
    EvalContext c2{model, &natives, t + h, false, nullptr, nullptr};
    double g1 = eval(*cmp.a, env, c2) - eval(*cmp.b, env, c2);
    for (size_t i = 0; i < nvars(); ++i) model.vars[i].value = saved[i];
    return (g1 - g0) / h;
  }

  bool guard_right(const Expr& g, const Env& env) {
    EvalContext c{model, &natives, t, false, nullptr, &slope_fn, true};
    return eval_bool(g, env, c);
  }

  void collect(const Job& job, ModeParts& parts) {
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
        for (const auto& i : n.items) collect({i.get(), job.env, job.scope}, parts);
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
        for_each_index(job, [&](const Job& body) { collect(body, parts); });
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

  Mode& mode_for(ModeParts& parts) {
    // Lower into a scratch pool first to find the unknowns and a key for the cache.
    size_t n = nvars();
    std::set<int> mentioned;
    std::vector<solver::ExprId> scratch;
    for (const auto& q : parts.eqs) {
      auto r = point_pool.sub(lower_point(*q.expr->a, *q.env, true),
                              lower_point(*q.expr->b, *q.env, true));
      scratch.push_back(r);
      for (int s : solver::incidence(point_pool, r).vars) {
        mentioned.insert(static_cast<size_t>(s) >= n ? s - static_cast<int>(n) : s);
      }
    }
    std::set<int> derived;  // variables whose derivative an equation of the mode mentions
    for (auto r : scratch) {
      for (int s : solver::incidence(point_pool, r).vars) {
        if (static_cast<size_t>(s) >= n) derived.insert(s - static_cast<int>(n));
      }
    }
    std::vector<int> unknowns;
    std::set<int> unknown_set;
    for (int v : mentioned) {
      const Variable& var = model.vars[static_cast<size_t>(v)];
      if (var.discrete || var.type == lang::TypeKind::kBool) continue;
      // A continuous variable whose derivative no active equation gives is held at its
      // value for the interval (its motion was stopped, e.g. by `watching`).
      if (var.has_derivative && !derived.count(v)) continue;
      unknowns.push_back(v);
      unknown_set.insert(v);
    }
    // Equations over held, discrete or bool variables only are constant during the
    // interval: they must already hold (then they are dropped), else say which.
    {
      std::vector<double> y(2 * n);
      for (size_t i = 0; i < n; ++i) {
        y[i] = model.vars[i].value;
        y[n + i] = model.vars[i].deriv;
      }
      std::vector<Equation> kept;
      std::vector<solver::ExprId> kept_scratch;
      for (size_t k = 0; k < parts.eqs.size(); ++k) {
        bool has_unknown = false;
        for (int s : solver::incidence(point_pool, scratch[k]).vars) {
          int v = static_cast<size_t>(s) >= n ? s - static_cast<int>(n) : s;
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
    std::string key;
    for (auto r : scratch) key += fmt::format("{},", r.index);
    key += "|";
    for (int v : unknowns) key += fmt::format("{},", v);
    key += "|";
    for (const auto& a : parts.atoms) {
      auto g = point_pool.sub(lower_point(*a.first->a, *a.second, true),
                              lower_point(*a.first->b, *a.second, true));
      key += fmt::format("{},", g.index);
    }
    auto it = modes.find(key);
    if (it != modes.end()) {
      it->second->atoms = parts.atoms;
      it->second->envs = parts.envs;
      return *it->second;
    }
    ++stats.modes_compiled;
    auto mode = std::make_unique<Mode>();
    mode->pool = std::make_unique<solver::ExprPool>();
    mode->unknowns = unknowns;
    mode->atoms = parts.atoms;
    mode->envs = parts.envs;
    std::map<int, int> slot;
    for (size_t k = 0; k < unknowns.size(); ++k) slot[unknowns[k]] = static_cast<int>(k);
    std::map<int, int> pslot;
    auto& pool = *mode->pool;
    auto value = [&](int v) {
      auto s = slot.find(v);
      if (s != slot.end()) return pool.var(s->second);
      auto p = pslot.find(v);
      if (p == pslot.end()) {
        p = pslot.emplace(v, static_cast<int>(mode->params.size())).first;
        mode->params.push_back(v);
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
    solver::DaeSystem sys;
    for (const auto& q : parts.eqs) {
      sys.residuals.push_back(
          pool.sub(lower(*q.expr->a, *q.env, lc), lower(*q.expr->b, *q.env, lc)));
    }
    for (const auto& a : parts.atoms) {
      sys.roots.push_back(
          pool.sub(lower(*a.first->a, *a.second, lc), lower(*a.first->b, *a.second, lc)));
    }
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
    // variable to absorb it, as in the plain Cartesian pendulum) is reported by name.
    auto index = solver::check_structural_index(pool, sys.residuals);
    if (!index.index_at_most_one) {
      std::string names;
      for (int k : index.variables) {
        int v = mode->unknowns[static_cast<size_t>(k)];
        if (v >= 0) names += (names.empty() ? "" : ", ") + model.vars[static_cast<size_t>(v)].path;
      }
      RunError err(
          parts.eqs.empty()
              ? lang::SourceRange{}
              : parts.eqs[static_cast<size_t>(index.equations.empty() ? 0 : index.equations[0])]
                    .range,
          fmt::format("the equations of the interval from t = {} form a DAE of index "
                      "2 or more (variables {{{}}}); not supported yet: index "
                      "reduction. Differentiate the constraint (e.g. to the "
                      "acceleration level) so each algebraic variable appears in an "
                      "equation it can be solved from",
                      t, names));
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
    mode->ida = std::make_unique<solver::IntervalSolver>(pool, sys, io, mode->params.size());
    return *modes.emplace(key, std::move(mode)).first->second;
  }

  // Makes the current values consistent with a mode's equations: the differential
  // variables keep their values; algebraic variables and all derivatives are solved.
  bool repair_with_newton(const ModeParts& parts, Mode& mode) {
    size_t n = nvars();
    std::vector<solver::ExprId> res;
    for (const auto& q : parts.eqs) {
      res.push_back(point_pool.sub(lower_point(*q.expr->a, *q.env, true),
                                   lower_point(*q.expr->b, *q.env, true)));
    }
    const auto& differential = mode.ida->differential();
    std::vector<int> unk;
    for (size_t k = 0; k < mode.unknowns.size(); ++k) {
      int v = mode.unknowns[k];
      if (v < 0) continue;
      unk.push_back(k < differential.size() && differential[k] ? static_cast<int>(n) + v : v);
    }
    std::sort(unk.begin(), unk.end());
    try {
      solver::PointSolver ps(point_pool, res, unk);
      std::vector<double> y(2 * n), left(n);
      for (size_t i = 0; i < n; ++i) {
        y[i] = model.vars[i].value;
        y[n + i] = model.vars[i].deriv;
        left[i] = model.vars[i].value;
      }
      if (!ps.solve(y.data(), nullptr, left.data(), t).ok()) return false;
      for (int s : unk) {
        if (static_cast<size_t>(s) >= n) {
          model.vars[static_cast<size_t>(s) - n].deriv = y[static_cast<size_t>(s)];
        } else {
          model.vars[static_cast<size_t>(s)].value = y[static_cast<size_t>(s)];
        }
      }
      return true;
    } catch (const solver::StructureError&) {
      return false;
    }
  }

  // Output times are k * dt for whole k (never accumulated, never t + dt): the next one is
  // the first strictly after `from`. Computed from an integer so that it always advances,
  // however large t / dt is.
  long long output_k = 1;
  double output_time(long long k) const { return static_cast<double>(k) * opt.dt; }
  void advance_output_past(double from) {
    double target = from + kSameTime * std::max(1.0, std::abs(from));
    double kd = std::floor(target / opt.dt);
    // Past 2^62 output steps there is no next output time before the end of any run.
    if (!(kd < 4.6e18)) {
      output_k = std::numeric_limits<long long>::max() / 2;
      return;
    }
    long long k = std::max(0LL, static_cast<long long>(kd));
    while (output_time(k) <= target) ++k;
    output_k = std::max(output_k, k);
  }

  // Roots that IDA located a rounding error apart are one event: an atom of the mode within
  // its boundary at the root (on_boundary), moving across it, crossed at this
  // instant too (x reaches 0.25 at t = 1.25 but sits 6e-17 short when another guard's
  // root stops the interval there).
  void add_simultaneous_roots(const Mode& mode, std::map<Atom, int>& fired) {
    for (const auto& atom : mode.atoms) {
      if (fired.count(atom)) continue;
      EvalContext c{model, &natives, t, false, nullptr, nullptr};
      double lhs = eval(*atom.first->a, *atom.second, c);
      double rhs = eval(*atom.first->b, *atom.second, c);
      double g = lhs - rhs;
      if (std::abs(g) > kBoundaryTolerance * (1.0 + std::abs(lhs) + std::abs(rhs))) continue;
      double sl = slope(*atom.first, *atom.second);
      if (!on_boundary(lhs, rhs, sl, t)) continue;
      if (sl == 0.0 || (g != 0.0 && (g > 0) == (sl > 0))) continue;  // not crossing here
      fired[atom] = sl > 0 ? 1 : -1;
    }
  }

  // The interval's agents with the plain bools settled on the right limit (interval_phase).
  void collect_settled(ModeParts& parts) {
    for (int pass = 0;; ++pass) {
      parts = ModeParts{};
      for (const auto& p : persistent) {
        if (alive(p.job.scope)) collect(p.job, parts);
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
      if (!changed) {
        hold_still_states(parts);
        return;
      }
      if (pass > kMaxSettleRounds)
        throw RunError(
            {}, fmt::format(
                    "at t = {}: boolean variables do not settle at the start of the interval", t));
    }
  }
  bool edge_after = false;  // interval_phase stopped for an edge right after the instant

  // A continuous variable whose derivative no equation of the interval mentions is held
  // (its motion was stopped, e.g. by watching): its rate on the right limit is 0, which is
  // what guards judged there must see (not the rate it had before).
  void hold_still_states(const ModeParts& parts) {
    std::set<int> moving;
    std::function<void(const Expr&, const Env&)> walk = [&](const Expr& e, const Env& env) {
      if (e.kind == ExprKind::kDerivative) {
        auto c = ctx();
        try {
          Ref r = resolve(*e.a, env, c);
          if (r.kind == Ref::kVar) moving.insert(r.var);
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
      if (v.has_derivative && !moving.count(static_cast<int>(i))) v.deriv = 0.0;
    }
  }

  // Integrates until a root, a timer or the end. Returns the atoms whose roots fired.
  std::map<Atom, int> interval_phase(double stop) {
    ++stats.intervals;
    for (auto& v : model.vars) v.left = v.value;
    // Closed world within the interval too: a plain bool holds only while an active
    // agent tells it. Collect, set the bools, and collect again until they settle. Then the
    // watchers are judged on this right limit: a `watching` whose condition holds aborts
    // its body (and the interval is collected again without it); a `when` or `every`
    // whose condition is false at the instant and true here fires at an instant of its own
    // at t+ (edge_after), before any time passes.
    ModeParts parts;
    for (int round = 0;; ++round) {
      if (round > kMaxSettleRounds)
        throw RunError({}, fmt::format("at t = {}: the watchers do not settle at the start of "
                                       "the interval",
                                       t));
      collect_settled(parts);
      bool aborted = false;
      for (auto& w : watchers) {
        if (w.kind != Watcher::kWatching || w.done || !alive(w.scope)) continue;
        if (guard_right(*w.cond, *w.env)) {
          w.target->aborted = true;
          w.done = true;
          aborted = true;
        }
      }
      if (!aborted) break;
    }
    bool edge = false;
    for (auto& w : watchers) {
      if (w.kind == Watcher::kWatching || w.done || !alive(w.scope)) continue;
      bool right = guard_right(*w.cond, *w.env);
      if (right && !w.at_instant && !w.fired_now) {
        w.pending = true;
        edge = true;
      }
      if (w.kind == Watcher::kEvery) w.last = right;
    }
    std::erase_if(watchers, [](const Watcher& w) { return w.done || !alive(w.scope); });
    if (edge) {
      edge_after = true;
      return {};
    }
    for (const auto& w : watchers) {
      if (alive(w.scope) && !w.done) {
        parts.envs.push_back(w.env);
        for_each_atom(*w.cond, [&](const Expr& a) { parts.atoms.push_back({&a, w.env.get()}); });
      }
    }
    zero_atoms.clear();
    Mode& mode = mode_for(parts);
    std::vector<double> p(mode.params.size()), y(mode.unknowns.size()), yp(mode.unknowns.size());
    for (size_t k = 0; k < mode.params.size(); ++k)
      p[k] = model.vars[static_cast<size_t>(mode.params[k])].value;
    for (size_t k = 0; k < mode.unknowns.size(); ++k) {
      int v = mode.unknowns[k];
      y[k] = v < 0 ? t : model.vars[static_cast<size_t>(v)].value;
      yp[k] = v < 0 ? 1.0 : model.vars[static_cast<size_t>(v)].deriv;
    }
    auto& ida = *mode.ida;
    ida.set_params(p);
    auto copy_back = [&]() {
      auto yy = ida.y();
      auto yyp = ida.yp();
      for (size_t k = 0; k < mode.unknowns.size(); ++k) {
        int v = mode.unknowns[k];
        if (v < 0) continue;
        model.vars[static_cast<size_t>(v)].value = yy[k];
        model.vars[static_cast<size_t>(v)].deriv = yyp[k];
      }
    };
    ida.init(t, y, yp);
    // The interval's mode can differ from the point's (a plain bool no longer told, a guard
    // judged on the right limit): then (y, y') is not consistent and IDA must repair it.
    {
      double worst = 0.0;
      solver::EvalPoint at{y.data(), yp.data(), p.data(), t};
      for (auto r : mode.residuals)
        worst = std::max(worst, std::abs(solver::evaluate(*mode.pool, r, at)));
      if (!(worst <= 1e-9)) {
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
          ida.init(t, y, yp);
        }
      }
    }
    ida.set_stop_time(stop);

    // Root filter. An atom that starts on its boundary (a guard that just fired: y = 0
    // after a bounce) can sit a rounding error on the wrong side of it (y = -1e-16, moving
    // up); IDA then reports a crossing right after the start that is only the value
    // catching up with its right limit. Such a root is ignored when all of these hold: the
    // atom starts on its boundary (on_boundary), moving towards the other side, and the
    // root comes within kCatchUpTime of the start. Any other root is real (the sawtooth's
    // `c >= 0.5` starts at c - 0.5 = -0.5: its next root is a real event).
    const double t0 = t;
    std::vector<int> catch_up(mode.atoms.size(), 0);
    for (size_t k = 0; k < mode.atoms.size(); ++k) {
      EvalContext c{model, &natives, t, false, nullptr, nullptr};
      const Expr& a = *mode.atoms[k].first;
      double lhs = eval(*a.a, *mode.atoms[k].second, c);
      double rhs = eval(*a.b, *mode.atoms[k].second, c);
      double g0 = lhs - rhs;
      if (g0 == 0.0 || std::abs(g0) > kBoundaryTolerance * (1.0 + std::abs(lhs) + std::abs(rhs)))
        continue;
      double s0 = slope(a, *mode.atoms[k].second);
      if (on_boundary(lhs, rhs, s0, t) && s0 != 0.0 && (g0 < 0) != (s0 < 0)) {
        catch_up[k] = s0 > 0 ? 1 : -1;
      }
    }
    const double catch_up_until = t0 + kCatchUpTime * (1.0 + std::abs(t0));
    std::map<Atom, int> fired;  // the atoms whose roots end the interval, and their direction
    try {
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
        auto r = ida.advance(tout);
        copy_back();
        t = ida.t();
        if (r.outcome == solver::StepOutcome::kRoot) {
          bool real = false;
          for (size_t k = 0; k < r.roots.size(); ++k) {
            if (r.roots[k] == 0) continue;
            if (catch_up[k] != 0 && r.roots[k] == catch_up[k] && t <= catch_up_until) {
              catch_up[k] = 0;
              continue;
            }
            catch_up[k] = 0;
            fired[mode.atoms[k]] = r.roots[k];
            real = true;
          }
          if (real) {
            add_simultaneous_roots(mode, fired);
            break;
          }
          if (t < tout) continue;  // only catch-up roots: go on to the output time
        }
        if (r.outcome == solver::StepOutcome::kStopTime || t >= stop) {
          t = stop;
          break;
        }
        rec.row(t, model, false);
        ++output_k;
      }
    } catch (const solver::IdaError& e) {
      auto s = ida.stats();
      stats.ida_steps += s.steps;
      stats.residual_evals += s.residual_evals;
      std::string names;
      size_t listed = 0;
      for (int v : mode.unknowns) {
        if (v < 0) continue;
        if (listed++ == 12) {
          names += fmt::format(", ... ({} in all)", mode.unknowns.size());
          break;
        }
        names += (names.empty() ? "" : ", ") + model.vars[static_cast<size_t>(v)].path;
      }
      RunError err(parts.eqs.empty() ? lang::SourceRange{} : parts.eqs[0].range,
                   fmt::format("the interval solve failed at t = {} ({}; unknowns {{{}}})",
                               e.time(), e.what(), names));
      for (size_t k = 0; k < parts.eqs.size() && k < kMaxNotes; ++k) {
        err.notes.push_back({parts.eqs[k].range, "equation of this mode"});
      }
      if (parts.eqs.size() > kMaxNotes) {
        err.notes.push_back(
            {parts.eqs[kMaxNotes].range,
             fmt::format("... and {} more equations", parts.eqs.size() - kMaxNotes)});
      }
      throw err;
    }
    auto s = ida.stats();
    stats.ida_steps += s.steps;
    stats.residual_evals += s.residual_evals;
    return fired;
  }

  // ------------------------------------------------------------------ the run

  // Watchers whose condition turned true right after the last instant fire now, at an
  // instant of its own at the same time that stands for t+ (right_limit_instant).
  void edge_instant() {
    std::string cause = "right limit of";
    for (const auto& w : watchers) {
      if (w.pending) cause += " " + where(w.cond->range);
    }
    right_limit_instant = true;
    try {
      point_phase({}, cause);
    } catch (...) {
      right_limit_instant = false;
      throw;
    }
    right_limit_instant = false;
  }

  void run() {
    rec.begin(model);
    std::vector<Job> due;
    // Initial values are equations of the creation instant only.
    std::vector<Equation> initial_eqs;
    for (const auto& init : model.inits) {
      initial_eqs.push_back({init.value, init.env, init.range, init.var});
    }
    for (const auto& task : model.initial) due.push_back({task.node, task.env, nullptr});
    point_phase(due, "start", initial_eqs);
    while (t < opt.t_end) {
      // A wait whose scope was aborted (by watching) makes no instant.
      std::erase_if(timers, [](const auto& kv) { return !alive(kv.second.scope); });
      double stop = opt.t_end;
      if (!timers.empty()) stop = std::min(stop, timers.begin()->first);
      std::map<Atom, int> fired;
      // An interval shorter than rounding (a tiny --until or wait) is a step in time only.
      if (stop - t <= 1e-14 * std::max(1.0, std::abs(t))) {
        t = stop;
      } else {
        fired = interval_phase(stop);
        if (edge_after) {
          edge_after = false;
          edge_instant();
          continue;
        }
      }
      std::vector<Job> now;
      std::string cause;
      if (!fired.empty()) {
        check_accumulation(fired);
        zero_atoms.clear();
        for (const auto& [a, direction] : fired) {
          EvalContext c{model, &natives, t, false, nullptr, nullptr};
          zero_atoms[a] = {eval(*a.first->a, *a.second, c) - eval(*a.first->b, *a.second, c),
                           direction};
        }
        cause = "root of ";
        for (const auto& [a, direction] : fired) cause += where(a.first->range) + " ";
      } else if (t >= opt.t_end && (timers.empty() || timers.begin()->first > t)) {
        rec.row(t, model, false);
        break;
      } else {
        cause = "wait";
      }
      while (!timers.empty() && timers.begin()->first <= t) {
        now.push_back(timers.begin()->second);
        timers.erase(timers.begin());
      }
      point_phase(now, cause);
    }
    rec.end();
  }
};

Engine::Engine(Model& model, const NativeRegistry& natives, EngineOptions options,
               Recorder& recorder, std::ostream& print_out)
    : impl_(std::make_unique<Impl>(model, natives, options, recorder, print_out)) {}
Engine::~Engine() = default;
void Engine::run() {
  try {
    impl_->run();
  } catch (const RunError&) {
    throw;
  } catch (const std::exception& e) {
    // A native function's error (a terrain query off the map) or a solver's own: say when.
    throw RunError({}, fmt::format("at t = {}: {}", impl_->t, e.what()));
  }
}
const EngineStats& Engine::stats() const { return impl_->stats; }
double Engine::time() const { return impl_->t; }

}  // namespace hcc::runtime
