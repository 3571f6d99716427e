#include "lang/arguments.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hcc::lang {
namespace {

using ::testing::ElementsAre;

// Arguments with distinct source ranges (the column is the argument's position), so a
// test can tell which one was bound where.
std::vector<Argument> args_of(const std::vector<std::string>& names) {
  std::vector<Argument> args;
  int col = 1;
  for (const auto& n : names) {
    SourceRange r{0, {1, col}, {1, col + 1}};
    Argument a;
    a.name = n;
    a.name_range = r;
    a.value = std::make_unique<Expr>(ExprKind::kNumber, r);
    a.value->number = col;
    args.push_back(std::move(a));
    col += 10;
  }
  return args;
}

const std::vector<ParamSpec> kClamp = {{"x", false, {}}, {"lo", false, {}}, {"hi", false, {}}};
const CallSite kSite{"function 'clamp'", {}, {}, true};

// The number carried by the argument bound to each parameter (0: none).
std::vector<double> bound_numbers(const BoundArguments& b) {
  std::vector<double> v;
  for (const Argument* a : b.by_param) v.push_back(a ? a->value->number : 0.0);
  return v;
}

std::vector<std::string> messages(const BoundArguments& b) {
  std::vector<std::string> v;
  for (const auto& e : b.errors) v.push_back(e.message);
  return v;
}

TEST(BindArguments, NamedArgumentsBindByNameNotPosition) {
  auto args = args_of({"x", "hi", "lo"});  // clamp(x = ., hi = ., lo = .)
  auto b = bind_arguments(kClamp, args, kSite);
  ASSERT_TRUE(b.ok());
  EXPECT_THAT(bound_numbers(b), ElementsAre(1, 21, 11));  // x, lo <- 3rd, hi <- 2nd
}

TEST(BindArguments, PositionalThenNamed) {
  auto args = args_of({"", "hi", "lo"});
  auto b = bind_arguments(kClamp, args, kSite);
  ASSERT_TRUE(b.ok());
  EXPECT_THAT(bound_numbers(b), ElementsAre(1, 21, 11));
}

TEST(BindArguments, MissingParameterWithDefaultUsesDefault) {
  std::vector<ParamSpec> params = {{"h0", false, {}}, {"e", true, {}}};
  auto args = args_of({""});
  auto b = bind_arguments(params, args, kSite);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b.by_param[1], nullptr);
}

TEST(BindArguments, ReportsEachMistake) {
  EXPECT_THAT(messages(bind_arguments(kClamp, args_of({"x", "high", "lo"}), kSite)),
              ElementsAre("function 'clamp' has no parameter 'high'; did you mean 'hi'?"));
  EXPECT_THAT(messages(bind_arguments(kClamp, args_of({"", "", "speed"}), kSite)),
              ElementsAre("function 'clamp' has no parameter 'speed'"));
  EXPECT_THAT(messages(bind_arguments(kClamp, args_of({"x", "loo", "hi"}), kSite)),
              ElementsAre("function 'clamp' has no parameter 'loo'; did you mean 'lo'?"));
  EXPECT_THAT(messages(bind_arguments(kClamp, args_of({"", "", "", ""}), kSite)),
              ElementsAre("too many arguments for function 'clamp': it takes 3, given 4"));
  EXPECT_THAT(messages(bind_arguments(kClamp, args_of({"", "x", "hi"}), kSite)),
              ElementsAre("parameter 'x' of function 'clamp' is given twice"));
  EXPECT_THAT(
      messages(bind_arguments(kClamp, args_of({"lo", ""}), kSite)),
      ElementsAre("a positional argument cannot follow a named one (in the call of function "
                  "'clamp')"));
  EXPECT_THAT(messages(bind_arguments(kClamp, args_of({"", "hi"}), kSite)),
              ElementsAre("missing argument 'lo' for function 'clamp' (it has no default)"));
}

TEST(BindArguments, NamedArgumentsCanBeRefused) {
  CallSite site{"print", {}, {}, false};
  auto b = bind_arguments(kClamp, args_of({"x"}), site);
  EXPECT_THAT(messages(b), ElementsAre("print takes no named arguments"));
  EXPECT_EQ(b.unbound.size(), 1u);
}

}  // namespace
}  // namespace hcc::lang
