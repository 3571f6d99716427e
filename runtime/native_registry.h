// The registry that native (C++) functions and classes join.
//
// stdlib/ registers its natives here by name, each function with its value and its
// gradient, so that Newton and IDA get exact Jacobians when a model calls it. The CLI
// hands `declarations()` to the checker, which is how lang/ learns about natives without
// depending on the layers that implement them.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "lang/types.h"

namespace hcc::runtime {

/// A native scalar function of n real arguments with its gradient.
struct NativeFunction {
  lang::NativeFunctionDecl decl;
  std::function<double(const double* args)> value;
  /// Writes d value / d args[i] into grad[i], for i < arity.
  std::function<void(const double* args, double* grad)> gradient;
  size_t arity() const { return decl.params.size(); }
};

class NativeRegistry {
 public:
  /// Adds a function; a second function of the same name is a programming error (throws).
  void add_function(NativeFunction f);
  void add_class(lang::NativeClassDecl c);

  const NativeFunction* find_function(const std::string& name) const;
  const std::map<std::string, NativeFunction>& functions() const { return functions_; }

  /// What the checker needs to know about every native, by name.
  lang::NativeDecls declarations() const;

 private:
  std::map<std::string, NativeFunction> functions_;
  std::vector<lang::NativeClassDecl> classes_;
};

}  // namespace hcc::runtime
