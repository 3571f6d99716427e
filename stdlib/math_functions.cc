#include "stdlib/math_functions.h"

#include <cmath>
#include <numbers>

namespace hcc::stdlib {

namespace {

runtime::NativeFunction make(std::string name, std::vector<std::string> params, std::string doc,
                             std::function<double(const double*)> value,
                             std::function<void(const double*, double*)> gradient) {
  runtime::NativeFunction f;
  f.decl.name = std::move(name);
  for (auto& p : params) f.decl.params.push_back({std::move(p), lang::TypeKind::kReal, false});
  f.decl.result = lang::TypeKind::kReal;
  f.decl.doc = std::move(doc);
  f.value = std::move(value);
  f.gradient = std::move(gradient);
  return f;
}

}  // namespace

void register_math_functions(runtime::NativeRegistry& registry) {
  constexpr double kPi = std::numbers::pi;
  registry.add_function(make(
      "clamp", {"x", "lo", "hi"}, "x limited to [lo, hi]",
      [](const double* a) { return a[0] < a[1] ? a[1] : (a[0] > a[2] ? a[2] : a[0]); },
      [](const double* a, double* g) {
        g[0] = (a[0] >= a[1] && a[0] <= a[2]) ? 1.0 : 0.0;
        g[1] = a[0] < a[1] ? 1.0 : 0.0;
        g[2] = a[0] > a[2] ? 1.0 : 0.0;
      }));
  registry.add_function(make(
      "deg2rad", {"x"}, "degrees to radians", [kPi](const double* a) { return a[0] * kPi / 180.0; },
      [kPi](const double*, double* g) { g[0] = kPi / 180.0; }));
  registry.add_function(make(
      "rad2deg", {"x"}, "radians to degrees", [kPi](const double* a) { return a[0] * 180.0 / kPi; },
      [kPi](const double*, double* g) { g[0] = 180.0 / kPi; }));
  registry.add_function(make(
      "wrap_angle", {"x"}, "an angle wrapped to [-pi, pi)",
      [kPi](const double* a) { return a[0] - 2.0 * kPi * std::floor((a[0] + kPi) / (2.0 * kPi)); },
      [](const double*, double* g) { g[0] = 1.0; }));
}

}  // namespace hcc::stdlib
