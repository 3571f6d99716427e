// Scalar semantics of every `Op`, shared by direct evaluation, constant folding and tapes.
//
// Design: one inline definition per operator, so folding at build time, `evaluate()` and the
// compiled tape cannot disagree (0/1 for comparisons, `sign(0) = 0`, select on `c != 0`).
// These are header-only so the tape's switch inlines them.
#pragma once

#include <cmath>

#include "solver/expr.h"

namespace hcc::solver {

/// x^n by repeated squaring (exact for small n, no `std::pow` call).
inline double powi(double x, int n) {
  bool invert = n < 0;
  unsigned int e = invert ? 0u - static_cast<unsigned int>(n) : static_cast<unsigned int>(n);
  double result = 1.0;
  double base = x;
  while (e != 0u) {
    if ((e & 1u) != 0u) result *= base;
    base *= base;
    e >>= 1u;
  }
  return invert ? 1.0 / result : result;
}

/// Integer exponents up to this magnitude are computed by `powi` (x^2 as x * x): exact
/// for small powers and the same in folding, evaluation and tapes (ExprPool::pow lowers
/// them to kPowInt).
inline constexpr double kPowiMaxExponent = 1024.0;

/// x^y as the language computes it everywhere: `powi` for an integer exponent up to
/// kPowiMaxExponent, `sqrt` for 0.5, else std::pow (ExprPool::pow makes the same choice).
inline double power(double x, double y) {
  if (std::nearbyint(y) == y && std::fabs(y) <= kPowiMaxExponent) {
    return powi(x, static_cast<int>(y));
  }
  if (y == 0.5) return std::sqrt(x);
  return std::pow(x, y);
}

inline double sign_of(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
inline double truth(bool b) { return b ? 1.0 : 0.0; }

/// Value of a unary op (kNeg ... kNot). kPowInt is handled by `powi`.
inline double apply_unary(Op op, double x) {
  switch (op) {
    case Op::kNeg:
      return -x;
    case Op::kSin:
      return std::sin(x);
    case Op::kCos:
      return std::cos(x);
    case Op::kTan:
      return std::tan(x);
    case Op::kAsin:
      return std::asin(x);
    case Op::kAcos:
      return std::acos(x);
    case Op::kAtan:
      return std::atan(x);
    case Op::kExp:
      return std::exp(x);
    case Op::kLog:
      return std::log(x);
    case Op::kLog10:
      return std::log10(x);
    case Op::kSqrt:
      return std::sqrt(x);
    case Op::kAbs:
      return std::fabs(x);
    case Op::kSinh:
      return std::sinh(x);
    case Op::kCosh:
      return std::cosh(x);
    case Op::kTanh:
      return std::tanh(x);
    case Op::kFloor:
      return std::floor(x);
    case Op::kCeil:
      return std::ceil(x);
    case Op::kSign:
      return sign_of(x);
    case Op::kNot:
      return truth(x == 0.0);
    default:
      return std::nan("");
  }
}

/// Value of a binary op (kAdd ... kOr).
inline double apply_binary(Op op, double x, double y) {
  switch (op) {
    case Op::kAdd:
      return x + y;
    case Op::kSub:
      return x - y;
    case Op::kMul:
      return x * y;
    case Op::kDiv:
      return x / y;
    case Op::kPow:
      return std::pow(x, y);
    case Op::kAtan2:
      return std::atan2(x, y);
    case Op::kMin:
      return y < x ? y : x;
    case Op::kMax:
      return y > x ? y : x;
    case Op::kHypot:
      return std::hypot(x, y);
    case Op::kLt:
      return truth(x < y);
    case Op::kLe:
      return truth(x <= y);
    case Op::kGt:
      return truth(x > y);
    case Op::kGe:
      return truth(x >= y);
    case Op::kEq:
      return truth(x == y);
    case Op::kNe:
      return truth(x != y);
    case Op::kAnd:
      return truth(x != 0.0 && y != 0.0);
    case Op::kOr:
      return truth(x != 0.0 || y != 0.0);
    default:
      return std::nan("");
  }
}

inline double apply_select(double c, double a, double b) { return c != 0.0 ? a : b; }

inline bool is_unary(Op op) { return op >= Op::kNeg && op <= Op::kNot; }
inline bool is_binary(Op op) { return op >= Op::kAdd && op <= Op::kOr; }
inline bool is_commutative(Op op) {
  switch (op) {
    case Op::kAdd:
    case Op::kMul:
    case Op::kMin:
    case Op::kMax:
    case Op::kHypot:
    case Op::kEq:
    case Op::kNe:
    case Op::kAnd:
    case Op::kOr:
      return true;
    default:
      return false;
  }
}

}  // namespace hcc::solver
