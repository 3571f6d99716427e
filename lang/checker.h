// The checker: name resolution and typing for a loaded program.
//
// It resolves every name through local scopes (new, forall, sum, block locals), method
// and function parameters, the members of the enclosing class and its bases, and the
// global scope (classes, functions and top-level declarations of every loaded file, then
// native declarations, then builtins such as `time`, `prev` and the math functions).
// Models are declarative, so a name may be used before its declaration in the same scope.
// It reports unknown names (with "did you mean"), duplicates (with a note at the first),
// wrong arity, type misuse, `prev`/derivative misuse, bad inheritance; it keeps going
// after an error (an erroneous expression gets the error type, which silences follow-on
// messages) until Diagnostics' cap.
//
// It records what every name use resolved to on the expression (Expr::resolution: a local's
// scope depth and slot, a member's slot in its class's layout, a global's slot, or a
// builtin, native, `time`, `prev`, `print`, `error`), so the runtime never looks a name up
// by string. The result (ClassInfo per class, with its member layout) is what the
// runtime's instantiator walks later.
#pragma once

#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "lang/ast.h"
#include "lang/diagnostics.h"
#include "lang/loader.h"
#include "lang/types.h"

namespace hcc::lang {

enum class SymbolKind {
  kParam,      // class/method/function parameter: a constant
  kVar,        // var: continuous (or algebraic) variable
  kDiscrete,   // discrete variable
  kObject,     // sub-object field
  kMethod,     // agent method
  kFunction,   // value function
  kClass,      // a class name
  kLoopIndex,  // forall / sum index: an int constant
  kTime,       // the clock
  kBuiltinFunction,
  kNativeFunction,
};

struct Symbol {
  SymbolKind kind;
  std::string name;
  SourceRange range;             // where it is declared (invalid for builtins)
  Type type;                     // value type (for kMethod: kVoid)
  const Node* node = nullptr;    // declaring node (var, object, method, function, class)
  const Param* param = nullptr;  // kParam
  const Declarator* declarator = nullptr;
  const NativeFunctionDecl* native = nullptr;
  const ClassInfo* owner = nullptr;  // the class that declares a member
  /// Where the runtime keeps its binding (see Resolution in lang/ast.h): a member's slot
  /// in its class's layout, a global's in CheckResult::global_layout, a local's in its
  /// scope, a native function's in CheckResult::native_functions; -1 for none.
  int slot = -1;
};

/// A checked class: its members (own and inherited), in one table.
struct ClassInfo {
  std::string name;
  const Node* node = nullptr;               // null for native classes
  const NativeClassDecl* native = nullptr;  // non-null for native classes
  const ClassInfo* base = nullptr;
  std::vector<Symbol> params;             // constructor parameters, in order
  std::map<std::string, Symbol> members;  // own members, including params
  SourceRange range;
  /// The member layout of an object of this class: slot -> the member there, the base
  /// class's slots first (so a base member keeps its slot in every subclass); an override
  /// of a base method or function takes the slot of what it overrides (this table then
  /// holds the override). Empty for native classes (their objects hold no bindings).
  std::vector<const Symbol*> layout;

  /// Looks a member up here, then in the bases.
  const Symbol* find(const std::string& name) const;
  bool is_subclass_of(const ClassInfo* other) const;
};

/// The outcome of checking: class table, global symbols, and what the checker learned
/// about the syntax trees, for the runtime to use as it is (it never re-derives these).
struct CheckResult {
  std::map<std::string, std::unique_ptr<ClassInfo>> classes;
  std::map<std::string, Symbol> globals;
  /// The declarations (var, new) whose variable appears differentiated (`x'`) anywhere:
  /// exactly these are continuous states. Keyed by declaration, never by name.
  std::set<const Declarator*> differentiated;
  /// The declarations whose derivatives are variables of their own, with the highest such
  /// order: k when x^(k+1) appears (x'' makes x' a variable, recorded as `b.x'`) or when
  /// prev(x^(k)) does. The runtime makes variables x', ..., x^(k) for each (docs/language.md).
  struct DerivativeVariables {
    int count = 0;    ///< variables x', ..., x^(count)
    int highest = 1;  ///< the highest derivative written (x'' is 2)
  };
  std::map<const Declarator*, DerivativeVariables> derivative_variables;
  /// The `var` declarations whose value is only a guess (`var y guess -1`): a start value
  /// for the initial point's Newton that does not constrain it (docs/language.md).
  std::set<const Declarator*> guesses;
  /// The top level's layout: slot -> the global there (Resolution::kGlobal).
  std::vector<const Symbol*> global_layout;
  /// The native functions, by slot (Resolution::kNative): the runtime binds each to its
  /// implementation once, when it loads the model.
  std::vector<std::string> native_functions;
  /// Stable copies of the symbols Resolution::symbol points to that live in no table
  /// here: locals (parameters, `new` locals, indexes; the checker's scope tables are gone
  /// after checking), native functions and `time`.
  std::vector<std::unique_ptr<Symbol>> owned_symbols;
  bool ok = false;
};

/// How deeply the checker may recurse: the parser caps one tree at kMaxTreeDepth levels,
/// but typing a call checks the called function's body in place, so a chain of functions
/// (f1 calls f2 calls f3 ...) adds up. Three trees' worth stays well inside the stack.
inline constexpr int kMaxCheckNesting = 3000;
/// Functions typed one inside another (f1's body calls f2, whose body calls f3 ...): each
/// costs the checker a few kilobytes of stack, so such a chain is cut at this length.
inline constexpr int kMaxFunctionChain = 200;

/// Classes in one chain of `extends` (a class and its bases): every member lookup walks
/// the chain, and no design needs more than a handful.
inline constexpr int kMaxInheritanceDepth = 256;

/// The highest derivative a model may write (x'''' is order 4): each order below it is a
/// variable of its own (a CSV column), and physics rarely needs more than the second; the
/// bound keeps a typo (a run of quotes) from making a long chain of variables.
inline constexpr int kMaxDerivativeOrder = 4;

/// Checks every program of `comp` (imports first). Errors go to `diags`.
CheckResult check(const Compilation& comp, const NativeDecls& natives, Diagnostics& diags);

/// The closest candidate to `name` within an edit distance that scales with its length.
std::string closest_name(const std::string& name, const std::vector<std::string>& candidates);
/// The agent or declaration keyword closest to `name` (`alwyas` -> `always`), or empty.
std::string closest_keyword(const std::string& name);

}  // namespace hcc::lang
