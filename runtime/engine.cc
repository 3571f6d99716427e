// The engine's entry points: Engine's public methods, Impl's constructor, the evaluation
// context of an instant (ctx) and the run's main loop, alternating point phases and
// interval phases until the end time (docs/semantics.md).
#include <algorithm>

#include "runtime/engine_impl.h"

namespace hcc::runtime {

Engine::Impl::Impl(Model& m, const NativeRegistry& n, EngineOptions o, Recorder& r, std::ostream& p)
    : model(m), natives(n), opt(o), rec(r), out(p) {}

EvalContext Engine::Impl::ctx() {
  EvalContext c{model, &natives, t, false, &zero_atoms, nullptr, false, &slope_fn};
  c.root_located = root_located;
  return c;
}

void Engine::Impl::run() {
  try {
    run_loop();
  } catch (...) {
    flush_deferred_row();  // a failed run keeps every row it computed
    throw;
  }
}

void Engine::Impl::run_loop() {
  rec.begin(model);
  std::vector<Job> due;
  // Initial values are equations of the creation instant only.
  std::vector<Equation> initial_eqs;
  for (const auto& init : model.inits) {
    initial_eqs.push_back({init.value, init.env, init.range, init.var});
  }
  for (const auto& task : model.initial) due.push_back({task.node, task.env, nullptr});
  if (opt.agent_order_seed != 0 && due.size() > 1) {
    std::mt19937_64 rng(opt.agent_order_seed);
    for (size_t k = due.size() - 1; k > 0; --k) {
      std::swap(due[k], due[static_cast<size_t>(rng() % (k + 1))]);
    }
  }
  for (const auto& v : model.vars) start_values.push_back(v.value);
  point_phase(due, "start", initial_eqs);
  note_initial_values();
  while (t < opt.t_end) {
    // A wait whose scope was aborted (by watching) makes no instant.
    std::erase_if(timers, [](const auto& kv) { return !alive(kv.second.scope); });
    double stop = opt.t_end;
    if (!timers.empty()) stop = std::min(stop, timers.begin()->first);
    std::map<Atom, int> fired;
    // An interval shorter than rounding (a tiny --until or wait) is a step in time only.
    if (stop - t <= 1e-14 * std::max(1.0, std::abs(t))) {
      // No interval runs, so an every remembers its condition's value at the end of the
      // instant, which is what the interval's start would have found: it does not fire
      // again at the next instant for a condition that merely stayed true.
      for (auto& w : watchers) {
        if (w.kind == Watcher::kEvery && !w.done && alive(w.scope)) w.last = w.at_instant;
      }
      flush_deferred_row();
      t = stop;
    } else {
      double t_before = t;
      consistency_restart = false;
      fired = interval_phase(stop);
      if (edge_after) {
        edge_after = false;
        after_switch_restart = false;
        switch_restarts_here = consistency_restarts_here = 0;
        edge_instant();
        continue;
      }
      if (!switched || !fired.empty()) {
        after_switch_restart = false;
        switch_restarts_here = consistency_restarts_here = 0;
      }
      if (switched && fired.empty()) {
        const bool advanced = t - t_before > kSameTime * std::max(1.0, std::abs(t));
        if (consistency_restart) {
          if (++consistency_restarts_here > kMaxConsistencyRestarts) {
            throw RunError({}, fmt::format("at t = {}: the algebraic values at the start of the "
                                           "interval do not settle (each consistent start "
                                           "moves them again: {} restarts)",
                                           t, kMaxConsistencyRestarts));
          }
        } else {
          // A discontinuity, not an event: the next interval starts on the new branch.
          switch_restarts_here = advanced ? 0 : switch_restarts_here + 1;
          if (switch_restarts_here > kMaxSwitchRestarts) {
            throw RunError({}, fmt::format("at t = {}: a function with a kink or a jump (abs, "
                                           "min, max, sign, floor, a comparison or ?:) switches "
                                           "back and forth without time advancing (a sliding "
                                           "mode); not supported yet",
                                           t));
          }
          if (advanced) {
            // No instant since the last one: the watchers' judgment of it is not this time's
            // (an `every` that fired at t+ and was reset below its guard fires again at the
            // switch where the guard jumps back).
            after_switch_restart = true;
            for (auto& w : watchers) {
              w.fired_now = false;
              w.at_instant = w.kind == Watcher::kEvery && w.last;
            }
          }
        }
        // Unless the interval also reached its stop (a wait, or the end of the run, at
        // the very time of the switch): then that is due now, like any stop.
        if (stop - t > kSameTime * std::max(1.0, std::abs(t))) continue;
        t = stop;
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
      for (const Atom& a : atoms_in_order(fired)) cause += where(a.first->range) + " ";
    } else if (t >= opt.t_end && (timers.empty() || timers.begin()->first > t)) {
      flush_deferred_row();
      rec.row(t, model, false);
      break;
    } else {
      cause = "wait";
    }
    while (!timers.empty() && timers.begin()->first <= t) {
      now.push_back(timers.begin()->second);
      timers.erase(timers.begin());
    }
    root_located = !fired.empty();
    point_phase(now, cause);
  }
  // An instant at the end of the run that left values to an interval (none comes) still
  // prints, and its row is written, with the values it has: its prints were lost (exit 0).
  flush_deferred_row();
  rec.end();
}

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

std::vector<PendingWait> Engine::pending_waits() const {
  std::vector<PendingWait> out;
  auto same = [](const lang::SourceRange& a, const lang::SourceRange& b) {
    return a.file == b.file && a.begin.line == b.begin.line && a.begin.column == b.begin.column;
  };
  for (const auto& [when, job] : impl_->timers) {  // a multimap: in time order
    if (when <= impl_->t || !alive(job.scope)) continue;
    lang::SourceRange where = job.node ? job.node->range : lang::SourceRange{};
    for (const Env* e = job.env.get(); e != nullptr; e = e->parent.get()) {
      if (e->call_sites.empty()) continue;
      where = e->call_sites.back();
      break;
    }
    bool seen = std::any_of(out.begin(), out.end(),
                            [&](const PendingWait& p) { return same(p.where, where); });
    if (!seen) out.push_back({when, where});
  }
  return out;
}
double Engine::time() const { return impl_->t; }

}  // namespace hcc::runtime
