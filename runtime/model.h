// The instantiated model: variables, the instance tree and environments.
//
// Instantiation turns checked classes into objects with dotted paths (M.Base.FL.speed):
// parameters are evaluated once (they are constants of the run, overridable with
// --param path=value), arrays and sub-objects are expanded, and each object's agents
// become the initial tasks of the run.
//
// Names are not looked up at run time: the checker resolved every use (Expr::resolution,
// lang/ast.h) to a slot, and bindings are held in vectors indexed by it. An Instance holds
// its members by its class's layout (lang::ClassInfo::layout, bases first, so code of a
// base class finds its members at the same slots in a subclass object; the root holds
// the globals by CheckResult::global_layout); an Env holds the locals of one scope (the
// declarators of a `new`, the parameters of a method or function, a forall or sum index)
// and a use `depth` scopes out walks `depth` parents up. So what checked is what runs.
// Names remain only where they are the point: variable and object paths (CSV columns,
// --param overrides, messages), and the by-name binding of natives when the model loads.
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
  // x'' makes x' a variable of its own (path "b.x'"): x.derivative_var is it, and its
  // derivative_of is x. In equations x' is that variable and x'' its derivative; the
  // interval adds Der(x) = x' (docs/semantics.md).
  int derivative_var = -1;
  int derivative_of = -1;
  lang::SourceRange decl;
  // `var y guess -1` (CheckResult::guesses): `value` starts at the guess, and no equation
  // of the creation instant says so; `init` is where the guess or the initial value is.
  bool guess = false;
  lang::SourceRange init;
  // The order variables were made in (Model::add_var; a `new` local that takes over the
  // slot of a dead one gets a new serial): "declared first" where a rule says so.
  long serial = -1;
  long made = 0;  // a `new` local: the point phase (EngineStats::point_phases) that made it
};

struct Instance;

struct Binding {
  // kNone: a slot not bound (a function parameter whose argument is not a constant while
  // the function is inlined into an equation; a member of a native object).
  enum Kind { kNone, kVar, kConst, kString, kObject, kVarArray, kObjArray, kMethod, kFunction };
  Kind kind = kNone;
  int var = -1;
  double value = 0.0;
  std::string text;    // kString: a string parameter's value (for print, error, natives)
  int text_file = -1;  // kString: the file whose literal the text is (-1: not known)
  Instance* object = nullptr;
  std::vector<int> vars;
  std::vector<Instance*> objects;
  const lang::Node* node = nullptr;  // kMethod, kFunction

  static Binding constant(double v) {
    Binding b;
    b.kind = kConst;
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
struct NativeFunction;

struct Instance {
  std::string path;                      // "" for the top level
  const lang::ClassInfo* cls = nullptr;  // null for the top level
  /// By slot: cls->layout (the top level: CheckResult::global_layout).
  std::vector<Binding> members;
  std::shared_ptr<NativeObject> native;  // an instance of a native class (a terrain)
  /// A native object's functions, by their index in its class's declaration (the slot
  /// the checker gives `terrain.height`), bound once when the object is made.
  std::vector<const NativeFunction*> native_functions;
};

/// The call sites a run error lists ("called from here"): enough to locate it.
inline constexpr size_t kMaxCallNotes = 8;

/// One scope of locals, chained to the scopes around it, and the object the code runs in.
struct Env {
  Instance* self = nullptr;
  std::shared_ptr<const Env> parent;
  /// By slot (Resolution::kLocal): the declarators of a `new`, the parameters of a method
  /// or function, or a forall or sum index.
  std::vector<Binding> locals;
  /// For a method body: where it was called from, innermost first, then where its caller
  /// was called from... (at most kMaxCallNotes). Sites, not environments: a method that
  /// calls itself again after a wait must not keep every earlier call alive.
  std::vector<lang::SourceRange> call_sites;
  /// The locals are stand-ins, not values (the pending-tells analysis binds a forall's
  /// index, a `new`'s declarators and a method's parameters to 0): an element picked by
  /// one (`o[i]`) is not known.
  bool placeholder_locals = false;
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

  /// The native functions by the checker's slot (CheckResult::native_functions), bound to
  /// the registry's when the model is made (null: not available).
  std::vector<const NativeFunction*> native_functions;
  /// A fresh variable (for `new`): returns its index.
  int add_var(Variable v);
  long next_serial = 0;
  /// A fresh variable of declaration `d`, followed by the variables of its derivatives
  /// when the checker asked for them (CheckResult::derivative_variables): returns x's index.
  int add_state(Variable v, const lang::Declarator& d);

  /// The slot of member `name` of `cls` (the top level when null), or -1: how
  /// instantiation places a declaration's binding. It and the binding of natives by name
  /// count their calls in `name_lookups`; a run leaves the count as instantiation left
  /// it (tests/unit/runtime/name_resolution_test.cc checks that). Instantiation also
  /// finds the class of an object declaration, and a native class, by name; nothing
  /// after it looks a model name up.
  int member_slot(const lang::ClassInfo* cls, const std::string& name) const;
  mutable long name_lookups = 0;
};

/// Builds the model. `overrides` maps a parameter path ("b.h0") to its value; unknown
/// paths are a ModelError naming the closest parameter.
Model instantiate(const lang::Compilation& comp, const lang::CheckResult& checked,
                  const std::map<std::string, double>& overrides,
                  const NativeRegistry* natives = nullptr);

}  // namespace hcc::runtime
