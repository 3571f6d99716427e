// Binding call arguments to parameters: the one rule for every kind of call.
//
// Design: classes, methods, functions, natives and builtins all bind the same way, so one
// function decides it and both the checker (which reports) and the runtime (which
// evaluates) call it; the runtime never re-derives which argument feeds which parameter.
// The rule: positional arguments first, bound in order; then named arguments, bound by
// name; a parameter left without an argument takes its default. A positional argument
// after a named one, an unknown name (with "did you mean"), a parameter given twice, too
// many arguments and a missing argument without a default are errors located at the
// argument (or at the call), with a note at the declaration when it has one.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "lang/ast.h"
#include "lang/types.h"

namespace hcc::lang {

/// What the binder needs to know of a parameter.
struct ParamSpec {
  std::string name;
  bool has_default = false;
  SourceRange range;  // the declaration; invalid for natives and builtins
};

std::vector<ParamSpec> param_specs(const std::vector<Param>& params);
std::vector<ParamSpec> param_specs(const std::vector<NativeParam>& params);

/// The callee, for messages: "function 'clamp'", its declaration, the whole call.
struct CallSite {
  std::string what;
  SourceRange call;
  SourceRange decl;
  bool allow_named = true;
};

struct ArgumentError {
  SourceRange where;
  std::string message;
  std::vector<std::pair<SourceRange, std::string>> notes;
};

struct BoundArguments {
  /// For each parameter, the argument that feeds it; null means "use the default" (or,
  /// after a missing-argument error, nothing).
  std::vector<const Argument*> by_param;
  /// Arguments that feed no parameter (each has an error).
  std::vector<const Argument*> unbound;
  std::vector<ArgumentError> errors;
  bool ok() const { return errors.empty(); }
};

BoundArguments bind_arguments(const std::vector<ParamSpec>& params,
                              const std::vector<Argument>& args, const CallSite& site);

}  // namespace hcc::lang
