#include "lang/builtins.h"

namespace hcc::lang {

namespace {

std::vector<BuiltinFunction> make_table() {
  const NativeParam x{"x", TypeKind::kReal, false};
  const NativeParam y{"y", TypeKind::kReal, false};
  const NativeParam a{"a", TypeKind::kReal, false};
  const NativeParam b{"b", TypeKind::kReal, false};
  const NativeParam ia{"a", TypeKind::kInt, false};
  const NativeParam ib{"b", TypeKind::kInt, false};
  auto unary = [&](const char* name, BuiltinFn fn, const char* doc) {
    return BuiltinFunction{name, fn, {x}, TypeKind::kReal, false, doc};
  };
  return {
      unary("sin", BuiltinFn::kSin, "sine (radians)"),
      unary("cos", BuiltinFn::kCos, "cosine (radians)"),
      unary("tan", BuiltinFn::kTan, "tangent (radians)"),
      unary("asin", BuiltinFn::kAsin, "arc sine"),
      unary("acos", BuiltinFn::kAcos, "arc cosine"),
      unary("atan", BuiltinFn::kAtan, "arc tangent"),
      unary("exp", BuiltinFn::kExp, "e^x"),
      unary("log", BuiltinFn::kLog, "natural logarithm"),
      unary("log10", BuiltinFn::kLog10, "base-10 logarithm"),
      unary("sqrt", BuiltinFn::kSqrt, "square root"),
      {"abs", BuiltinFn::kAbs, {x}, TypeKind::kReal, true, "absolute value"},
      {"floor", BuiltinFn::kFloor, {x}, TypeKind::kInt, false, "the largest int <= x"},
      {"ceil", BuiltinFn::kCeil, {x}, TypeKind::kInt, false, "the smallest int >= x"},
      {"sign", BuiltinFn::kSign, {x}, TypeKind::kReal, true, "-1, 0 or 1"},
      unary("sinh", BuiltinFn::kSinh, "hyperbolic sine"),
      unary("cosh", BuiltinFn::kCosh, "hyperbolic cosine"),
      unary("tanh", BuiltinFn::kTanh, "hyperbolic tangent"),
      {"atan2", BuiltinFn::kAtan2, {y, x}, TypeKind::kReal, false, "the angle of (x, y)"},
      {"min", BuiltinFn::kMin, {a, b}, TypeKind::kReal, true, "the smaller of a and b"},
      {"max", BuiltinFn::kMax, {a, b}, TypeKind::kReal, true, "the larger of a and b"},
      {"hypot", BuiltinFn::kHypot, {x, y}, TypeKind::kReal, false, "sqrt(x^2 + y^2)"},
      {"pow", BuiltinFn::kPow, {x, y}, TypeKind::kReal, false, "x^y"},
      {"div",
       BuiltinFn::kDiv,
       {ia, ib},
       TypeKind::kInt,
       false,
       "int division rounding down: div(7, 2) = 3, div(-7, 2) = -4"},
      {"mod",
       BuiltinFn::kMod,
       {ia, ib},
       TypeKind::kInt,
       false,
       "a - b * div(a, b): mod(7, 2) = 1, mod(-7, 2) = 1"},
  };
}

}  // namespace

const std::vector<BuiltinFunction>& builtin_functions() {
  static const std::vector<BuiltinFunction> table = make_table();
  return table;
}

const BuiltinFunction* find_builtin(const std::string& name) {
  for (const auto& b : builtin_functions()) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

bool is_builtin_name(const std::string& name) {
  return name == "time" || name == "prev" || name == "print" || name == "error" ||
         find_builtin(name) != nullptr;
}

}  // namespace hcc::lang
