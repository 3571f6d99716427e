// Events and time: the Zeno monitor and the accumulation of events, slopes and guards on
// the right limit, roots IDA located a rounding error apart, and the output times.
#include "runtime/engine_impl.h"

namespace hcc::runtime {

void Engine::Impl::check_zeno() {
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

void Engine::Impl::check_accumulation(const std::map<Atom, int>& fired) {
  constexpr size_t kGaps = 20;
  for (const Atom& a : atoms_in_order(fired)) {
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

double Engine::Impl::later(const std::function<double(EvalContext&)>& g) {
  return later(g, slope_step(t));
}

double Engine::Impl::later(const std::function<double(EvalContext&)>& g, double h) {
  // Every variable extrapolated by its rate, g evaluated, the values restored.
  std::vector<double> saved(nvars());
  for (size_t i = 0; i < nvars(); ++i) {
    saved[i] = model.vars[i].value;
    model.vars[i].value += h * model.vars[i].deriv;
  }
  EvalContext c{model, &natives, t + h, false, nullptr, nullptr};
  const double g1 = g(c);
  for (size_t i = 0; i < nvars(); ++i) model.vars[i].value = saved[i];
  return g1;
}

bool Engine::Impl::only_touches(const Atom& atom, int direction) {
  auto g = [&](EvalContext& c) {
    return eval(*atom.first->a, *atom.second, c) - eval(*atom.first->b, *atom.second, c);
  };
  EvalContext now{model, &natives, t, false, nullptr, nullptr};
  const double lhs = eval(*atom.first->a, *atom.second, now);
  const double rhs = eval(*atom.first->b, *atom.second, now);
  const double g0 = lhs - rhs;
  // A crossing IDA located stands a root-location error past zero, on the new side; a
  // touch it stopped on (an output time) is zero to rounding.
  if (std::abs(g0) > kBoundaryTolerance * (1.0 + std::abs(lhs) + std::abs(rhs))) return false;
  if (g0 * direction > 0.0) return false;  // already on the side it crossed to
  // Far below any window a run resolves (a guard true for 2e-8 s at t = 5 is a crossing),
  // far above rounding of t.
  const double h = kTouchStepTime * (1.0 + std::abs(t));
  const double g1 = later(g, h);
  return (g1 - g0) * direction < 0.0;
}

double Engine::Impl::forward_rate(const std::function<double(EvalContext&)>& g, double g0,
                                  double scale) {
  const double h = slope_step(t);
  const double rate = (later(g, h) - g0) / h;
  // A function that turns within the slope step (a kink 5e-7 s away: abs(x - 10) < 5e-7
  // entered at x = 10 - 5e-7) moves, just after, the way a step kSlopeFineFactor as long
  // says, when that step's change stands above rounding.
  const double hf = kSlopeFineFactor * h;
  const double fine = later(g, hf) - g0;
  if (std::abs(fine) > kRoundingTolerance * scale && (fine > 0.0) != (rate > 0.0)) return fine / hf;
  return rate;
}

double Engine::Impl::slope(const Expr& cmp, const Env& env) {
  // dg/dt for g = a - b, by a forward extrapolation.
  auto g = [&](EvalContext& c) { return eval(*cmp.a, env, c) - eval(*cmp.b, env, c); };
  EvalContext now{model, &natives, t, false, nullptr, nullptr};
  const double a = eval(*cmp.a, env, now), b = eval(*cmp.b, env, now);
  return forward_rate(g, a - b, 1.0 + std::abs(a) + std::abs(b));
}

double Engine::Impl::right_slope(const Expr& cmp, const Env& env) {
  // As slope, from g's right limit: a step that jumps here (floor(x) - 1 at x = 1) is
  // taken after its jump, so the slope is the new branch's, not the jump over h.
  auto g = [&](EvalContext& c) { return eval(*cmp.a, env, c) - eval(*cmp.b, env, c); };
  EvalContext now{model, &natives, t, false, nullptr, nullptr};
  now.right_value_after = &value_after_fn;
  now.after_envs = &right_after_envs;
  const double a = eval(*cmp.a, env, now), b = eval(*cmp.b, env, now);
  return forward_rate(g, a - b, 1.0 + std::abs(a) + std::abs(b));
}

double Engine::Impl::value_after(const Expr& e, const Env& env) {
  // In a user function's body, its parameters a slope step later too (after_envs).
  const Env* at = &env;
  for (auto it = right_after_envs.rbegin(); it != right_after_envs.rend(); ++it) {
    if (it->first == &env) {
      at = it->second;
      break;
    }
  }
  return later([&](EvalContext& c) { return eval(e, *at, c); });
}

EvalContext Engine::Impl::right_limit_ctx() {
  EvalContext c{model, &natives, t, false, &right_roots, &right_slope_fn, true};
  c.right_value_after = &value_after_fn;
  c.after_envs = &right_after_envs;
  return c;
}

bool Engine::Impl::guard_right(const Expr& g, const Env& env) {
  EvalContext c = right_limit_ctx();
  return eval_bool(g, env, c);
}

void Engine::Impl::advance_output_past(double from) {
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

void Engine::Impl::add_simultaneous_roots(const Mode& mode, std::map<Atom, int>& fired) {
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

}  // namespace hcc::runtime
