// runtime/instant_solver.cc: the held-variable policy of an instant's solve (continuous and
// discrete variables keep their left limit unless the equations need them; which one an
// over-determined system frees), its structure errors (naming the equations involved), and
// the bool tells (closed world for plain bools, discrete bools keep, contradictions).
// The expected values are worked out by hand from the rules in docs/semantics.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "tests/unit/runtime/impl_util.h"

namespace hcc::runtime {
namespace {

using testing::EngineParts;
using testing::thrown_by;

TEST(HeldVariables, ADiscreteVariableKeepsItsValueUnlessTold) {
  EngineParts p(R"(
discrete real d = 5;
var x;
always x = 2 * time,
wait 2 do d = prev(d) + 1
)");
  ASSERT_TRUE(p.ok());
  p.start();
  EXPECT_EQ(p.value("d"), 5.0);
  p.instant_at(1.0);  // an instant where nothing tells d: x = 2, d keeps 5
  EXPECT_EQ(p.value("x"), 2.0);
  EXPECT_EQ(p.value("d"), 5.0);
  p.instant_at(2.0);  // told: 5 + 1
  EXPECT_EQ(p.value("d"), 6.0);
  EXPECT_EQ(p.value("x"), 4.0);
  p.instant_at(3.0);  // and kept again
  EXPECT_EQ(p.value("d"), 6.0);
}

TEST(HeldVariables, AResetFreesTheStateItIsWrittenFor) {
  // At the instant: y' = v, v' = -10, and v = -0.5 prev(v): three equations for the two
  // derivatives, so the held v is freed for the reset. prev(v) = -4: v = 2, y' = 2.
  EngineParts p(R"(
var y = 1, v = -4;
always { y' = v, v' = -10 },
wait 1 do v = -0.5 * prev(v)
)");
  ASSERT_TRUE(p.ok());
  p.start();
  EXPECT_EQ(p.value("v"), -4.0);
  p.instant_at(1.0);
  EXPECT_EQ(p.value("v"), 2.0);
  EXPECT_EQ(p.value("y"), 1.0);  // held: no equation needs it
  EXPECT_EQ(p.model.vars[static_cast<size_t>(p.var("y"))].deriv, 2.0);
}

TEST(HeldVariables, TheVariableTheEquationIsWrittenForIsFreedFirst) {
  // `a = b + 1` over two held discrete variables: a, the one it is written for, is freed.
  EngineParts p(R"(
discrete real b = 0, a = 0;
wait 1 do a = b + 1
)");
  ASSERT_TRUE(p.ok());
  p.start();
  p.instant_at(1.0);
  EXPECT_EQ(p.value("a"), 1.0);
  EXPECT_EQ(p.value("b"), 0.0);
}

TEST(HeldVariables, ElseTheOneDeclaredFirst) {
  // `a - 1 = b` is written for no variable: b, declared first, is freed: b = 0 - 1.
  EngineParts p(R"(
discrete real b = 0, a = 0;
wait 1 do a - 1 = b
)");
  ASSERT_TRUE(p.ok());
  p.start();
  p.instant_at(1.0);
  EXPECT_EQ(p.value("b"), -1.0);
  EXPECT_EQ(p.value("a"), 0.0);
}

TEST(HeldVariables, AnInitialValueGivesWayToACommandAtTheCreationInstant) {
  EngineParts p(R"(
discrete int n = 3;
var a = 1;
n = 5,
a = 7
)");
  ASSERT_TRUE(p.ok());
  p.start();
  EXPECT_EQ(p.value("n"), 5.0);
  EXPECT_EQ(p.value("a"), 7.0);
}

TEST(HeldVariables, AStatesInitialValueDoesNotGiveWay) {
  EngineParts p(R"(
var y = 1;
always y' = 0,
y = 2
)");
  ASSERT_TRUE(p.ok());
  auto r = thrown_by([&] { p.start(); });
  ASSERT_TRUE(r.thrown);
  EXPECT_NE(r.message.find("the fixed initial value is inconsistent: y = 1 does not satisfy"),
            std::string::npos)
      << r.message;
}

TEST(StructureErrors, AnOverDeterminedInstantNamesBothAsks) {
  EngineParts p(R"(
discrete real d = 0;
discrete int n = 0;
wait 1 do {
  if n >= 0 then d = 1,
  if n >= 0 then d = 2
}
)");
  ASSERT_TRUE(p.ok());
  p.start();
  auto r = thrown_by([&] { p.instant_at(1.0); });
  ASSERT_TRUE(r.thrown);
  EXPECT_NE(r.message.find("over-determined system at t = 1: 2 equations for the variables {d}"),
            std::string::npos)
      << r.message;
  std::vector<int> lines = r.note_lines;
  std::sort(lines.begin(), lines.end());
  EXPECT_EQ(lines, (std::vector<int>{5, 6}));  // the two asks' equations
}

TEST(StructureErrors, AnUnderDeterminedInstantNamesItsVariables) {
  EngineParts p(R"(
var p, q;
always p + q = 1
)");
  ASSERT_TRUE(p.ok());
  auto r = thrown_by([&] { p.start(); });
  ASSERT_TRUE(r.thrown);
  EXPECT_NE(r.message.find("under-determined system at t = 0: 1 equation for the variables {p, q}"),
            std::string::npos)
      << r.message;
  EXPECT_EQ(r.line, 3);
}

TEST(StructureErrors, ACoupledBlockIsSolvedTogether) {
  // x + y = 3, x - y = 1: x = 2, y = 1 (one 2x2 block).
  EngineParts p(R"(
var x, y;
always { x + y = 3, x - y = 1 }
)");
  ASSERT_TRUE(p.ok());
  p.start();
  EXPECT_NEAR(p.value("x"), 2.0, 1e-12);
  EXPECT_NEAR(p.value("y"), 1.0, 1e-12);
}

TEST(BoolTells, APlainBoolIsFalseUnlessToldADiscreteOneKeeps) {
  EngineParts p(R"(
var bool plain;
discrete bool kept;
plain,
kept
)");
  ASSERT_TRUE(p.ok());
  p.start();
  EXPECT_EQ(p.value("plain"), 1.0);
  EXPECT_EQ(p.value("kept"), 1.0);
  p.instant_at(1.0);  // nothing tells either now
  EXPECT_EQ(p.value("plain"), 0.0);
  EXPECT_EQ(p.value("kept"), 1.0);
}

TEST(BoolTells, ABoolToldFromAComparisonFollowsTheReals) {
  // big = (x > 1) with x = 2 * 1: true; the bool is solved after the real.
  EngineParts p(R"(
var x;
var bool big;
always { x = 2 * time, big = (x > 1) }
)");
  ASSERT_TRUE(p.ok());
  p.start();
  EXPECT_EQ(p.value("big"), 0.0);
  p.instant_at(1.0);
  EXPECT_EQ(p.value("big"), 1.0);
}

TEST(BoolTells, ContradictoryTellsAreAnError) {
  EngineParts p(R"(
var bool b;
b,
!b
)");
  ASSERT_TRUE(p.ok());
  auto r = thrown_by([&] { p.start(); });
  ASSERT_TRUE(r.thrown);
  EXPECT_NE(r.message.find("contradictory tells: bool b is told both true and false"),
            std::string::npos)
      << r.message;
}

TEST(BoolTells, ADeclaredInitialValueGivesWay) {
  EngineParts p(R"(
discrete bool armed = true;
!armed
)");
  ASSERT_TRUE(p.ok());
  p.start();
  EXPECT_EQ(p.value("armed"), 0.0);
}

}  // namespace
}  // namespace hcc::runtime
