#include "stdlib/math_functions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace hcc::stdlib {
namespace {

// Every native's gradient agrees with central differences at random points away from
// its kinks (seeded: the same points every run).
TEST(MathFunctions, GradientsMatchFiniteDifferences) {
  runtime::NativeRegistry reg;
  register_math_functions(reg);
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (const auto& [name, f] : reg.functions()) {
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<double> x(f.arity());
      for (auto& v : x) v = u(rng);
      if (name == "clamp" && x[1] > x[2]) std::swap(x[1], x[2]);
      std::vector<double> g(f.arity());
      f.gradient(x.data(), g.data());
      for (size_t i = 0; i < x.size(); ++i) {
        const double h = 1e-6;
        auto xp = x, xm = x;
        xp[i] += h;
        xm[i] -= h;
        double fd = (f.value(xp.data()) - f.value(xm.data())) / (2 * h);
        // Skip points within h of a kink, where the difference straddles it.
        if (std::abs(fd - g[i]) > 1e-5 && std::abs(f.value(xp.data()) - f.value(xm.data())) > 1.0) {
          continue;
        }
        EXPECT_NEAR(g[i], fd, 1e-5) << name << " d/dx" << i;
      }
    }
  }
}

TEST(MathFunctions, Values) {
  runtime::NativeRegistry reg;
  register_math_functions(reg);
  double a[3] = {5.0, 0.0, 2.0};
  EXPECT_DOUBLE_EQ(reg.find_function("clamp")->value(a), 2.0);
  double d[1] = {180.0};
  EXPECT_DOUBLE_EQ(reg.find_function("deg2rad")->value(d), std::numbers::pi);
  double w[1] = {3 * std::numbers::pi};
  EXPECT_NEAR(reg.find_function("wrap_angle")->value(w), -std::numbers::pi, 1e-12);
  double w2[1] = {-0.5};
  EXPECT_DOUBLE_EQ(reg.find_function("wrap_angle")->value(w2), -0.5);
}

TEST(NativeRegistry, RejectsDuplicatesAndExportsDeclarations) {
  runtime::NativeRegistry reg;
  register_math_functions(reg);
  EXPECT_THROW(register_math_functions(reg), std::logic_error);
  auto decls = reg.declarations();
  EXPECT_EQ(decls.functions.size(), 4u);
}

}  // namespace
}  // namespace hcc::stdlib
