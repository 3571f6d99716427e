// The builtin functions of the language: one table for the checker, lowering and evaluation.
//
// Design: a builtin is a row (name, parameters with names and types, result type, what it
// computes), so the checker's arity and type rules, the runtime's direct evaluation and its
// lowering to the solver's expression graph read the same facts and cannot drift apart.
// lang/ knows nothing of the solver, so a row names its operation by `BuiltinFn`; the
// runtime maps each `BuiltinFn` to solver::Op in one exhaustive switch (runtime/evaluator.cc),
// and evaluates it with solver/ops.h, the semantics folding and tapes use too.
//
// Not in the table: the special forms `prev(x)`, `print(...)`, `error(...)` (the checker
// and the engine handle them), and the natives of stdlib/ (clamp, deg2rad, ...), which
// come with their own gradients through runtime::NativeRegistry.
#pragma once

#include <string>
#include <vector>

#include "lang/types.h"

namespace hcc::lang {

enum class BuiltinFn {
  kSin,
  kCos,
  kTan,
  kAsin,
  kAcos,
  kAtan,
  kExp,
  kLog,
  kLog10,
  kSqrt,
  kAbs,
  kFloor,
  kCeil,
  kSign,
  kSinh,
  kCosh,
  kTanh,
  kAtan2,
  kMin,
  kMax,
  kHypot,
  kPow,
  kDiv,  // floor division of ints: div(7, 2) = 3, div(-7, 2) = -4
  kMod,  // the remainder of div: a - b * div(a, b), with the sign of b
};

struct BuiltinFunction {
  std::string name;
  BuiltinFn fn;
  std::vector<NativeParam> params;  // names and types (no builtin has defaults)
  TypeKind result = TypeKind::kReal;
  /// The result is an int when every argument is an int (abs, min, max, sign).
  bool int_when_int_args = false;
  std::string doc;
};

/// Every builtin function, in the order the documentation lists them.
const std::vector<BuiltinFunction>& builtin_functions();
/// The builtin called `name`, or null.
const BuiltinFunction* find_builtin(const std::string& name);
/// A name no declaration may take: `time`, `prev`, `print`, `error` and the builtins.
bool is_builtin_name(const std::string& name);

}  // namespace hcc::lang
