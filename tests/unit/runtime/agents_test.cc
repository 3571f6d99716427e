// runtime/agents.cc: what expanding each kind of agent at an instant leaves in the engine's
// bookkeeping (equations, bool tells, asks, watchers, persistent agents, timers, calls,
// prints, the locals of `new` and the indexes of `forall`), that the result of an instant
// does not depend on the order its agents are expanded in, and what collecting an
// interval's agents gathers (its equations, root atoms and bool tells).
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "tests/unit/runtime/impl_util.h"

namespace hcc::runtime {
namespace {

using lang::NodeKind;
using testing::EngineParts;
using testing::Impl;
using testing::thrown_by;

constexpr const char* kDecls = R"(
var x, y, w[3];
var bool b;
discrete int n = 0;
)";

// Expands the model's top-level agents at t = 1, as an instant does.
struct Expanded {
  EngineParts parts;
  explicit Expanded(const std::string& agents) : parts(std::string(kDecls) + agents) {
    if (!parts.ok()) return;
    Impl& impl = parts.impl();
    impl.t = 1.0;
    impl.stats.point_phases = 7;
    for (const auto& job : parts.initial_jobs()) impl.expand(job);
  }
  Impl& impl() { return parts.impl(); }
  // The source lines of the equations told.
  std::vector<int> equation_lines() {
    std::vector<int> v;
    for (const auto& q : impl().eqs) v.push_back(q.range.begin.line);
    return v;
  }
};

TEST(Expand, ATellIsAnEquationOrABoolTell) {
  Expanded e("x = 1,\nb,\n!b,\nb = (x > 2)");
  ASSERT_EQ(e.impl().eqs.size(), 1u);
  EXPECT_EQ(e.impl().eqs[0].range.begin.line, 5);
  ASSERT_EQ(e.impl().bools.size(), 3u);
  const int b = e.parts.var("b");
  for (const auto& t : e.impl().bools) EXPECT_EQ(t.var, b);
  EXPECT_EQ(e.impl().bools[0].value, nullptr);  // b: true
  EXPECT_FALSE(e.impl().bools[0].negate);
  EXPECT_TRUE(e.impl().bools[1].negate);        // !b: false
  EXPECT_NE(e.impl().bools[2].value, nullptr);  // b = (x > 2): told from the comparison
  EXPECT_TRUE(e.impl().asks.empty());
  EXPECT_TRUE(e.impl().watchers.empty());
}

TEST(Expand, CallsAndPrintsWaitForTheInstantToRunThem) {
  Expanded e("print(\"hi\", x)");
  EXPECT_EQ(e.impl().prints.size(), 1u);
  EXPECT_TRUE(e.impl().calls.empty());
  EXPECT_TRUE(e.impl().eqs.empty());
}

TEST(Expand, AMethodCallRunsItsBodyWithTheArgumentsValuesAtTheInstant) {
  EngineParts parts(R"(
class A() {
  var x;
  method set(v, w = 2) { x = v + w }
}
A a;
var y = 5;
a.set(y * 2)
)");
  ASSERT_TRUE(parts.ok());
  Impl& impl = parts.impl();
  for (const auto& job : parts.initial_jobs()) impl.expand(job);
  ASSERT_EQ(impl.calls.size(), 1u);
  EXPECT_TRUE(impl.eqs.empty());  // the call runs at the fixed point, not when expanded
  Call call = impl.calls[0];
  impl.fire_call(call);
  // The body's equation, in the method's environment: v = 5 * 2 (y's value now), w = 2.
  ASSERT_EQ(impl.eqs.size(), 1u);
  const Env& env = *impl.eqs[0].env;
  // The parameters are the method scope's slots 0 and 1, in declaration order.
  ASSERT_EQ(env.locals.size(), 2u);
  EXPECT_EQ(env.locals.at(0).value, 10.0);  // v
  EXPECT_EQ(env.locals.at(1).value, 2.0);   // w
  EXPECT_EQ(env.self->path, "a");
}

TEST(Expand, AlwaysRunsNowAndPersistsHenceOnlyPersists) {
  Expanded e("always x = 1,\nhence y = 2");
  // always: its body now (x = 1, line 5) and at every later instant; hence: later only.
  EXPECT_EQ(e.equation_lines(), (std::vector<int>{5}));
  ASSERT_EQ(e.impl().persistent.size(), 2u);
  for (const auto& p : e.impl().persistent) {
    EXPECT_EQ(p.since, 7);  // started by this instant: runs from the next one on
    EXPECT_EQ(p.job.node->kind, NodeKind::kTell);
  }
}

TEST(Expand, WhenAndEveryBecomeWatchersWithTheirBodies) {
  Expanded e("when b do n = 1,\nevery x > 0 do n = 2");
  ASSERT_EQ(e.impl().watchers.size(), 2u);
  EXPECT_EQ(e.impl().watchers[0].kind, Watcher::kWhen);
  EXPECT_EQ(e.impl().watchers[1].kind, Watcher::kEvery);
  for (const auto& w : e.impl().watchers) {
    EXPECT_NE(w.body, nullptr);
    EXPECT_FALSE(w.done);
    EXPECT_FALSE(w.pending);
  }
  EXPECT_TRUE(e.impl().eqs.empty());  // nothing runs until the condition holds
}

TEST(Expand, WatchingRunsItsBodyInANewScopeThatItCanAbort) {
  Expanded e("do { y = 3, always x = 1, wait 2 do n = 1 } watching b");
  ASSERT_EQ(e.impl().watchers.size(), 1u);
  const Watcher& w = e.impl().watchers[0];
  EXPECT_EQ(w.kind, Watcher::kWatching);
  ASSERT_NE(w.target, nullptr);
  EXPECT_EQ(w.scope, nullptr);  // the watcher itself lives in the top-level scope
  EXPECT_EQ(e.equation_lines(), (std::vector<int>{5, 5}));  // y = 3 and x = 1 now
  ASSERT_EQ(e.impl().persistent.size(), 1u);
  ASSERT_EQ(e.impl().timers.size(), 1u);
  // What the body started lives in the watcher's scope and dies with it.
  EXPECT_EQ(e.impl().persistent[0].job.scope, w.target);
  EXPECT_EQ(e.impl().timers.begin()->second.scope, w.target);
  EXPECT_TRUE(alive(e.impl().persistent[0].job.scope));
  w.target->aborted = true;
  EXPECT_FALSE(alive(e.impl().persistent[0].job.scope));
  EXPECT_FALSE(alive(e.impl().timers.begin()->second.scope));
}

TEST(Expand, WaitSetsATimerAtNowPlusItsDelayAndZeroRunsNow) {
  Expanded e("wait 2.5 do n = 1,\nwait 0 do y = 4");
  ASSERT_EQ(e.impl().timers.size(), 1u);
  EXPECT_EQ(e.impl().timers.begin()->first, 3.5);  // t = 1 plus 2.5
  EXPECT_EQ(e.equation_lines(), (std::vector<int>{6}));
}

TEST(Expand, ANegativeWaitIsARunError) {
  // x is 0 at the start: the delay is -2 (a constant one the checker refuses already). A
  // delay that reads a variable is taken with the instant's values: the wait is pending
  // after the expansion, and starting it is the error.
  EngineParts parts(std::string(kDecls) + "wait x - 2 do n = 1");
  ASSERT_TRUE(parts.ok());
  for (const auto& job : parts.initial_jobs()) parts.impl().expand(job);
  EXPECT_EQ(parts.impl().pending_waits.size(), 1u);
  auto r = thrown_by([&] { parts.impl().start_pending_waits(false); });
  EXPECT_TRUE(r.thrown);
  EXPECT_NE(r.message.find("wait needs a finite delay >= 0, got -2"), std::string::npos)
      << r.message;
  EXPECT_EQ(r.line, 5);
}

TEST(Expand, AsksAndDefaultsWaitForTheFixedPoint) {
  Expanded e("if b then x = 1 else x = 2,\nunless b then y = 1");
  ASSERT_EQ(e.impl().asks.size(), 2u);
  EXPECT_EQ(e.impl().asks[0].node->kind, NodeKind::kIf);
  EXPECT_EQ(e.impl().asks[1].node->kind, NodeKind::kUnless);
  EXPECT_TRUE(e.impl().eqs.empty());
}

TEST(Expand, NewMakesLocalsOnceAndReusesThemWhenItRunsAgain) {
  Expanded e("always new z in { z = 5, y = z + 1 }");
  const size_t vars = e.parts.model.vars.size();
  ASSERT_EQ(e.impl().eqs.size(), 2u);
  const Variable& z = e.parts.model.vars.back();
  EXPECT_TRUE(z.local);
  EXPECT_EQ(z.path, "#1.z");
  // The always body again (the next instant): the same local, no new variable.
  e.impl().eqs.clear();
  e.impl().expand(e.impl().persistent.at(0).job);
  EXPECT_EQ(e.parts.model.vars.size(), vars);
  EXPECT_EQ(e.impl().eqs.size(), 2u);
}

TEST(Expand, ForallRunsItsBodyOncePerIndex) {
  Expanded e("forall i in 1..3 do w[i] = 10 * i");
  ASSERT_EQ(e.impl().eqs.size(), 3u);
  // The index is bound in each body's environment: w[1] = 10, w[2] = 20, w[3] = 30.
  std::vector<double> idx;
  for (const auto& q : e.impl().eqs) idx.push_back(q.env->locals.at(0).value);  // slot of i
  EXPECT_EQ(idx, (std::vector<double>{1, 2, 3}));
}

// The result of an instant does not depend on the order its agents are expanded in.
constexpr const char* kInstant = R"(
var x, y;
discrete int n = 0;
var bool armed;
always if armed then x = 1 else x = 2,
when x > 0 do n = prev(n) + 1,
armed,
new z in { z = 3, y = z + 1 }
)";

TEST(Expand, TheInstantDoesNotDependOnTheOrderOfItsAgents) {
  // armed is told, so the ask takes x = 1; x > 0 then fires the when: n = 0 + 1; y = 3 + 1.
  for (bool reversed : {false, true}) {
    EngineParts parts(kInstant);
    auto jobs = parts.initial_jobs();
    if (reversed) std::reverse(jobs.begin(), jobs.end());
    parts.impl().point_phase(jobs, "start", parts.initial_equations());
    EXPECT_EQ(parts.value("x"), 1.0) << reversed;
    EXPECT_EQ(parts.value("n"), 1.0) << reversed;
    EXPECT_EQ(parts.value("y"), 4.0) << reversed;
    EXPECT_EQ(parts.value("armed"), 1.0) << reversed;
  }
}

// Collecting an interval: the branches that hold on the right limit, the atoms of every
// guard (they are its root functions) and the bool tells.
TEST(Collect, TakesTheBranchesThatHoldAndEveryGuardsAtoms) {
  EngineParts parts(std::string(kDecls) +
                    "always if x > 0 then y = 1 else y = 2,\n"  // line 5
                    "always when y < 3 do n = 1,\n"
                    "always b = (x >= 4),\n"
                    "always print(x),\n"
                    "always wait 1 do n = 2");
  ASSERT_TRUE(parts.ok());
  Impl& impl = parts.impl();
  parts.model.vars[static_cast<size_t>(parts.var("x"))].value = -1.0;  // x > 0 does not hold
  Impl::ModeParts mp;
  for (const auto& job : parts.initial_jobs()) impl.collect(job, mp);
  ASSERT_EQ(mp.eqs.size(), 1u);  // y = 2, the else branch
  const lang::Expr& eq = *mp.eqs[0].expr;
  ASSERT_EQ(eq.b->kind, lang::ExprKind::kNumber);
  EXPECT_EQ(eq.b->number, 2.0);
  // Atoms: x > 0, y < 3, x >= 4 (inside the bool tell). print and wait give nothing.
  EXPECT_EQ(mp.atoms.size(), 3u);
  EXPECT_EQ(mp.bool_tells.size(), 1u);
  // x > 0 on the right limit: the then branch.
  parts.model.vars[static_cast<size_t>(parts.var("x"))].value = 1.0;
  Impl::ModeParts mp2;
  for (const auto& job : parts.initial_jobs()) impl.collect(job, mp2);
  ASSERT_EQ(mp2.eqs.size(), 1u);
  EXPECT_EQ(mp2.eqs[0].expr->b->number, 1.0);
}

}  // namespace
}  // namespace hcc::runtime
