#include "lang/checker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/unit/lang/test_util.h"

namespace hcc::lang {
namespace {

using testing::check_text;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(Checker, AcceptsTheDesignSketchBall) {
  auto c = check_text(
      "class Ball(h0 = 10.0, e = 0.5, g = 9.81) {\n"
      "  var y, v;\n"
      "  y = h0, v = 0,\n"
      "  always { y' = v, v' = -g },\n"
      "  always if (y = 0 && prev(v) < 0) then v = -e * prev(v)\n"
      "}\n"
      "Ball b(h0 = 1.0, e = 0.7);\n");
  EXPECT_TRUE(c.errors().empty()) << c.rendered();
  EXPECT_TRUE(c.result.ok);
  ASSERT_TRUE(c.result.classes.count("Ball"));
  EXPECT_EQ(c.result.classes.at("Ball")->params.size(), 3u);
}

TEST(Checker, ResolvesThroughSubObjectsBasesAndImports) {
  auto c = check_text(
      "import \"lib/wheel.hcc\";\n"
      "class Base { Controller BaseController; }\n"
      "class Rover extends Vehicle { Base Base; }\n"
      "Rover M;\n"
      "wait 1 do M.Base.BaseController.BaseDrive (11, 2.0, 0.0, 2, 5),\n"
      "wait 5 do M.Base.BaseController.BaseDrive (15, 3.0, 1.0, 2, 5), M.speed = 1\n",
      {{"lib/wheel.hcc",
        "class Controller { var v; method BaseDrive(id, tr, rot, t, d) { v = tr } }\n"
        "class Vehicle { var speed; }\n"}});
  EXPECT_TRUE(c.errors().empty()) << c.rendered();
}

TEST(Checker, UnknownNamesGetSuggestions) {
  auto c = check_text("class A { var speed; spead = 1 }");
  EXPECT_THAT(c.errors(), ElementsAre("unknown name 'spead'; did you mean 'speed'?"));
  c = check_text("class A { var speed; } A a; a.sped = 2");
  EXPECT_THAT(c.errors(), ElementsAre("class 'A' has no member 'sped'; did you mean 'speed'?"));
  c = check_text("Bal b;\nclass Ball {}");
  EXPECT_THAT(c.errors(), ElementsAre("unknown class 'Bal'; did you mean 'Ball'?"));
}

TEST(Checker, DuplicatesCarryANoteAtTheFirst) {
  auto c = check_text("class A { var x; var x; }");
  ASSERT_EQ(c.diags->all().size(), 1u);
  const auto& d = c.diags->all()[0];
  EXPECT_EQ(d.message, "duplicate variable 'x'");
  ASSERT_EQ(d.notes.size(), 1u);
  EXPECT_EQ(d.notes[0].range.begin.column, 15);
}

TEST(Checker, TypeMisuse) {
  EXPECT_THAT(check_text("class A { var x; if x then x = 1 }").errors(),
              ElementsAre(HasSubstr("the condition of 'if' must be bool, found real")));
  EXPECT_THAT(check_text("class A { var x; var bool b; x = b + 1 }").errors(),
              ElementsAre("'+' needs numbers, but this operand is bool"));
  EXPECT_THAT(check_text("class A { var int n = 1.5; }").errors(),
              ElementsAre(HasSubstr("initial value of 'n' must be int, found real")));
  EXPECT_THAT(check_text("class A { var x; x + 1 }").errors(),
              ElementsAre(HasSubstr("expected a constraint or a method call, found a real")));
}

TEST(Checker, PrevAndDerivativeMisuse) {
  EXPECT_THAT(check_text("class A(k = 1) { var x; x = prev(k) }").errors(),
              ElementsAre("prev() needs a variable; this is parameter 'k'"));
  EXPECT_THAT(check_text("class A(k = 1) { var x; x = k' }").errors(),
              ElementsAre("cannot take the derivative of parameter 'k': it is a constant"));
  EXPECT_THAT(check_text("class A { discrete n; var x; x = n' }").errors(),
              ElementsAre(HasSubstr("discrete variable 'n' has no derivative")));
  EXPECT_THAT(check_text("class A { var x, y; x = (x + y)' }").errors(),
              ElementsAre(HasSubstr("only a variable can be differentiated")));
}

TEST(Checker, Arity) {
  EXPECT_THAT(check_text("class A(a, b) {} A x(1, 2, 3);").errors(),
              ElementsAre("too many arguments for class 'A': it takes 2, given 3"));
  EXPECT_THAT(check_text("class A(a, b = 1) {} A x;").errors(),
              ElementsAre("missing argument 'a' for class 'A' (it has no default)"));
  EXPECT_THAT(check_text("class A { var x; method m(a) { x = a } m(1, 2) }").errors(),
              ElementsAre("too many arguments for method 'm': it takes 1, given 2"));
  EXPECT_THAT(check_text("class A { var x; x = sin(1, 2) }").errors(),
              ElementsAre("'sin' takes 1 argument, given 2"));
}

TEST(Checker, InheritanceProblems) {
  EXPECT_THAT(check_text("class A extends A {}").errors(), ElementsAre("class 'A' extends itself"));
  auto c = check_text("class A extends B {}\nclass B extends A {}");
  ASSERT_EQ(c.errors().size(), 1u);
  EXPECT_THAT(c.errors()[0], HasSubstr("inheritance cycle: A -> B -> A"));
}

TEST(Checker, ImportsMissingAndCyclic) {
  auto c = check_text("import \"nope.hcc\";");
  EXPECT_THAT(c.errors(), ElementsAre(HasSubstr("cannot find imported file \"nope.hcc\"")));
  c = check_text("import \"a.hcc\";",
                 {{"a.hcc", "import \"b.hcc\";"}, {"b.hcc", "import \"a.hcc\";"}});
  EXPECT_THAT(c.errors(), ElementsAre(HasSubstr("import cycle: a.hcc -> b.hcc -> a.hcc")));
}

TEST(Checker, RecursiveFunctionIsAnError) {
  EXPECT_THAT(check_text("function f(x) = f(x) + 1;").errors(),
              ElementsAre(HasSubstr("function 'f' is recursive")));
}

TEST(Checker, NativeDeclarationsAreVisible) {
  NativeDecls natives;
  natives.functions.push_back({"height", {{"x"}, {"y"}}, TypeKind::kReal, ""});
  auto c = check_text("class A { var z, x, y; z = height(x, y) }", {}, natives);
  EXPECT_TRUE(c.errors().empty()) << c.rendered();
  c = check_text("class A { var z, x; z = height(x) }", {}, natives);
  EXPECT_THAT(c.errors(), ElementsAre(HasSubstr("missing argument 'y' for function 'height'")));
}

TEST(Checker, ClosestName) {
  EXPECT_EQ(closest_name("BaseDriv", {"BaseDrive", "BaseAbort"}), "BaseDrive");
  EXPECT_EQ(closest_name("xyz", {"speed", "time"}), "");
}

}  // namespace
}  // namespace hcc::lang

namespace hcc::lang {
namespace {

TEST(Checker, SuggestionsForShortNamesKeepTheFirstLetter) {
  EXPECT_EQ(closest_name("t", {"a", "x"}), "");
  EXPECT_EQ(closest_name("rr", {"r", "k"}), "r");
  EXPECT_EQ(closest_name("h1", {"h0"}), "h0");
  EXPECT_EQ(closest_name("trun", {"turn", "time"}), "turn");  // a swap is one edit
}

TEST(Checker, NativeArgumentErrorsCarryNoLocationlessNote) {
  NativeDecls natives;
  natives.functions.push_back({"height", {{"x"}, {"y"}}, TypeKind::kReal, ""});
  auto c = check_text("class A { var z, x; z = height(x) }", {}, natives);
  ASSERT_EQ(c.diags->all().size(), 1u);
  EXPECT_TRUE(c.diags->all()[0].notes.empty());
}

TEST(Checker, BuiltinNamesCannotBeRedeclared) {
  auto c = check_text("class A { var time; }");
  EXPECT_THAT(c.errors(),
              ::testing::ElementsAre("duplicate name 'time': it is the builtin clock and cannot be "
                                     "redeclared"));
}

std::vector<std::string> warnings_of(const testing::Checked& c) {
  std::vector<std::string> v;
  for (const auto& d : c.diags->all()) {
    if (d.severity == Severity::kWarning) v.push_back(d.message);
  }
  return v;
}

TEST(CheckerWarnings, AskAtCreationOnlyWhenTheGuardReadsAVariable) {
  // Inside a method, under always, in a when body or with a parameter guard: no warning.
  auto quiet = check_text(
      "class C(p = 1) { var x; always x' = 1,\n"
      "  if p > 0 then x = 0,\n"
      "  always if x > 1 then print(1),\n"
      "  when x > 2 do { if x > 2 then print(2) },\n"
      "  hence if x > 3 then print(3);\n"
      "  method M() { if x > 1 then print(4) } }\n"
      "C c;");
  EXPECT_TRUE(quiet.errors().empty()) << quiet.rendered();
  EXPECT_TRUE(warnings_of(quiet).empty()) << quiet.rendered();
  // A nested ask is not warned about twice; time and prev count as variables.
  auto loud =
      check_text("var x; if time > 1 then { if x > 1 then x = 2 }, if prev(x) > 0 then x = 1");
  EXPECT_THAT(warnings_of(loud),
              ElementsAre(HasSubstr("reads 'time'"), HasSubstr("reads 'prev(x)'")));
}

TEST(CheckerWarnings, ResetWithoutPrevNeedsTheSameVariableOnBothSides) {
  auto quiet = check_text(
      "var y, v, w, u;\n"
      "always { y' = v, v' = -1 },\n"
      "when y = 0 do { v' = -v, w = -0.5 * prev(w), u = -0.5 * w },\n"
      "always u = 0.5 * u + 1");
  EXPECT_TRUE(warnings_of(quiet).empty()) << quiet.rendered();
  auto loud = check_text("var x; var a[2]; wait 1 do { x = 2 * x, a[1] = a[1] + a[0] }");
  EXPECT_THAT(warnings_of(loud), ElementsAre(HasSubstr("did you mean x = 2 * prev(x)?"),
                                             HasSubstr("did you mean a[1] = prev(a[1]) + a[0]?")));
}

TEST(CheckerWarnings, OverdeterminedOnlyWhenCertain) {
  // Equations over another object's variable, under an ask, or fewer than the unknowns.
  auto quiet = check_text(
      "class A { var x; always x = 1 }\n"
      "class B { var y, z; A a; always { y = a.x, y = 2 }, always if y > 0 then z = 1, "
      "always z = y }\n"
      "B b;");
  EXPECT_TRUE(warnings_of(quiet).empty()) << quiet.rendered();
  // A state counts as two unknowns (x and x'): x' = 1 with x = 2 is not flagged.
  auto state = check_text("var x; always { x' = 1, x = 2 }");
  EXPECT_TRUE(warnings_of(state).empty()) << state.rendered();
  auto loud = check_text("var x, y; always { x + y = 1, x - y = 0, sin(x) = y }");
  EXPECT_THAT(warnings_of(loud), ElementsAre(HasSubstr("3 equations under 'always'")));
}

TEST(CheckerWarnings, BoolFunctionsOfVariablesInWatchedGuards) {
  auto ok = check_text(
      "function above(a) = a > 1; function twice(a) = 2 * a;\n"
      "var x; always x' = 1,\n"
      "when above(3) do print(1),\n"
      "when twice(x) > 1 do print(2),\n"
      "wait 1 do if above(x) then print(3),\n"
      "always print(above(x))");
  EXPECT_TRUE(ok.errors().empty()) << ok.rendered();
  auto bad = check_text(
      "class C { var x; always x' = 1; function big() = x > 1; }\n"
      "function above(a) = a > 1;\n"
      "C c; var bool b;\n"
      "when c.big() do print(1),\n"
      "always b = !above(time)");
  EXPECT_THAT(bad.errors(),
              ElementsAre(HasSubstr("function 'big' used in the condition of 'when'"),
                          HasSubstr("function 'above' used in a constraint that holds over time")));
}

TEST(CheckerWarnings, ClosestKeyword) {
  EXPECT_EQ(closest_keyword("alwyas"), "always");
  EXPECT_EQ(closest_keyword("discrte"), "discrete");
  EXPECT_EQ(closest_keyword("Ball"), "");
}

}  // namespace
}  // namespace hcc::lang
