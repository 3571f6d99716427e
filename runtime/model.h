// The instantiated model: variables, the instance tree and environments.
//
// Instantiation turns checked classes into objects with dotted paths (M.Base.FL.speed):
// parameters are evaluated once (they are constants of the run, overridable with
// --param path=value), arrays and sub-objects are expanded, and each object's agents
// become the initial tasks of the run. Names are resolved at run time through an Env
// chain (locals of `new`, method parameters, loop indexes) and then the object's members,
// in the same order as the checker, so what checked is what runs.
#pragma once

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "lang/ast.h"
#include "lang/checker.h"
#include "lang/loader.h"

namespace hcc::runtime {

/// A run-time failure that points at model text (exit 70 from `hcc run`).
class RunError : public std::runtime_error {
 public:
  RunError(lang::SourceRange where, const std::string& what)
      : std::runtime_error(what), where_(where) {}
  const lang::SourceRange& where() const { return where_; }
  std::vector<std::pair<lang::SourceRange, std::string>> notes;

 private:
  lang::SourceRange where_;
};

/// A model error found while instantiating (a bad array size, a bad --param): exit 65.
class ModelError : public RunError {
 public:
  using RunError::RunError;
};

struct Variable {
  std::string path;
  lang::TypeKind type = lang::TypeKind::kReal;  // kReal, kInt or kBool
  bool discrete = false;                        // keeps its value unless told
  bool has_derivative = false;                  // appears as x' somewhere in the model: a state
  bool local = false;                           // made by `new`: not recorded
  double value = 0.0;                           // the current value (after the last point or step)
  double left = 0.0;                            // the left limit at the current instant: prev(x)
  double deriv = 0.0;                           // x' (states)
  lang::SourceRange decl;
};

struct Instance;

struct Binding {
  enum Kind { kVar, kConst, kString, kObject, kVarArray, kObjArray, kMethod, kFunction };
  Kind kind = kConst;
  int var = -1;
  double value = 0.0;
  std::string text;  // kString: a string parameter's value (for print, error, natives)
  Instance* object = nullptr;
  std::vector<int> vars;
  std::vector<Instance*> objects;
  const lang::Node* node = nullptr;  // kMethod, kFunction

  static Binding constant(double v) {
    Binding b;
    b.value = v;
    return b;
  }
  static Binding string(std::string t) {
    Binding b;
    b.kind = kString;
    b.text = std::move(t);
    return b;
  }
  static Binding variable(int v) {
    Binding b;
    b.kind = kVar;
    b.var = v;
    return b;
  }
};

class NativeObject;
class NativeRegistry;

struct Instance {
  std::string path;  // "" for the top level
  const lang::ClassInfo* cls = nullptr;
  std::map<std::string, Binding> members;
  std::shared_ptr<NativeObject> native;  // an instance of a native class (a terrain)
};

/// The call sites a run error lists ("called from here"): enough to locate it.
inline constexpr size_t kMaxCallNotes = 8;

/// A scope chain for run-time name resolution.
struct Env {
  Instance* self = nullptr;
  std::shared_ptr<const Env> parent;
  std::map<std::string, Binding> locals;
  /// For a method body: where it was called from, innermost first, then where its caller
  /// was called from... (at most kMaxCallNotes). Sites, not environments: a method that
  /// calls itself again after a wait must not keep every earlier call alive.
  std::vector<lang::SourceRange> call_sites;
};
using EnvPtr = std::shared_ptr<const Env>;

/// A task: an agent to run, in an environment.
struct Task {
  const lang::Node* node = nullptr;
  EnvPtr env;
};

struct Model {
  /// What the checker learned (expression types, differentiated declarations); it outlives
  /// the model (the driver keeps both).
  const lang::CheckResult* checked = nullptr;
  std::vector<Variable> vars;
  std::vector<std::unique_ptr<Instance>> instances;
  Instance* root = nullptr;
  EnvPtr root_env;
  std::vector<Task> initial;  // agents of every object, in creation order
  /// Initial values (`var y = h0`): equations at the creation instant.
  struct Init {
    int var;
    const lang::Expr* value;
    EnvPtr env;
    lang::SourceRange range;
  };
  std::vector<Init> inits;

  /// Resolves a name in `env` (locals, then the object, then the top level). Null: none.
  const Binding* lookup(const Env& env, const std::string& name) const;
  /// A fresh variable (for `new`): returns its index.
  int add_var(Variable v);
};

/// Builds the model. `overrides` maps a parameter path ("b.h0") to its value; unknown
/// paths are a ModelError naming the closest parameter.
Model instantiate(const lang::Compilation& comp, const lang::CheckResult& checked,
                  const std::map<std::string, double>& overrides,
                  const NativeRegistry* natives = nullptr);

}  // namespace hcc::runtime
