// The abstract syntax tree of a HybridCC program.
//
// The parser builds it and nothing else; the checker annotates it (resolved types and
// names: Expr::type, Expr::resolution) but never restructures it, so every node keeps the
// SourceRange of the text it came from. Nodes are plain structs owned through unique_ptr;
// a `kind` tag replaces a visitor so that passes are ordinary switch statements. The tree's depth
// is bounded by the parser (see kMaxTreeDepth in parser.h), so recursive passes cannot overflow the
// stack; the destructors free any tree without recursion.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "lang/source.h"
#include "lang/types.h"

namespace hcc::lang {

// ---------------------------------------------------------------------------------------
// Expressions

enum class ExprKind {
  kNumber,       // 3, 2.5, 1e-3
  kBool,         // true, false
  kString,       // "text" (print arguments, labels)
  kName,         // x (a variable, parameter, object, builtin such as time)
  kMember,       // a.b
  kIndex,        // a[i]
  kCall,         // f(args), obj.method(args)
  kDerivative,   // x'
  kUnary,        // -x, !b
  kBinary,       // a + b, a < b, a && b, a = b
  kConditional,  // c ? a : b
  kSum,          // sum(i in lo..hi, e)
};

enum class UnaryOp { kNeg, kPlus, kNot };
enum class BinaryOp {
  kAdd,
  kSub,
  kMul,
  kDiv,
  kPow,
  kEq,
  kNe,
  kLt,
  kLe,
  kGt,
  kGe,  // kEq is both the equation `=` and the test `==`
  kAnd,
  kOr,
};

const char* to_string(UnaryOp op);
const char* to_string(BinaryOp op);

struct Expr;
using ExprPtr = std::unique_ptr<Expr>;
struct Symbol;           // lang/checker.h
struct BuiltinFunction;  // lang/builtins.h

/// What a name use resolved to, recorded by the checker on the kName or kMember
/// expression (and on every call's callee), so that the runtime finds the binding by index
/// and never by name. Slots are fixed by the checker: a local's slot is its position in
/// the scope that declares it (a `new`'s declarators, a method's or function's parameters,
/// 0 for a forall or sum index); a member's slot is its place in its class's layout
/// (ClassInfo::layout: bases first, so an inherited member has the same slot in every
/// subclass, and an override takes the slot of what it overrides); a global's slot is its
/// place in CheckResult::global_layout.
struct Resolution {
  enum Kind : uint8_t {
    kUnresolved,  // not checked, or an error was reported
    kLocal,       // `depth` environments up the run-time Env chain, at `slot`
    kBlockLocal,  // a declaration inside a block: not supported yet at run time
    kSelf,        // a member of the object the code runs in (inherited ones included)
    kGlobal,      // a top-level declaration
    kMember,      // `a.b`: member `slot` of the object `a` evaluates to (static type)
    kBuiltin,     // a builtin function (`builtin`)
    kNative,      // a native function: `slot` in CheckResult::native_functions
    kTime,        // the clock
    kPrev,        // prev(x)
    kPrint,       // print(...)
    kError,       // error(...)
  };
  Kind kind = kUnresolved;
  int depth = 0;
  int slot = -1;
  const Symbol* symbol = nullptr;  // what it names, owned by the CheckResult (null: prev...)
  const BuiltinFunction* builtin = nullptr;
};

/// A call argument, positional or named (`Ball b(h0 = 1.0)`).
struct Argument {
  std::string name;  // empty when positional
  SourceRange name_range;
  ExprPtr value;
};

struct Expr {
  ExprKind kind;
  SourceRange range;
  int depth = 1;               // height of the subtree; the parser caps it
  bool parenthesized = false;  // written inside ( ): `f((x = 1))` is not a named argument

  // kNumber
  double number = 0.0;
  bool is_integer = false;
  // kBool
  bool boolean = false;
  // kString, kName, kMember (the member name), kSum (the index name)
  std::string text;
  SourceRange name_range;  // kMember, kSum: range of the name alone
  // operators
  UnaryOp unary_op = UnaryOp::kNeg;
  BinaryOp binary_op = BinaryOp::kAdd;
  bool double_equals = false;  // kBinary kEq written as `==`
  // children: kMember/kIndex/kDerivative/kUnary: a; kBinary: a, b; kConditional: a ? b : c;
  // kSum: a..b, c is the body; kCall: a is the callee
  ExprPtr a, b, c;
  std::vector<Argument> args;  // kCall
  int derivative_order = 1;    // kDerivative: x' is 1, x'' is 2
  // Set by the checker: the expression's type (kError until checked). The runtime uses it
  // as it is (bool or number, and int values checked to be whole numbers within
  // lang::kMaxInt instead of rounded silently).
  mutable TypeKind type = TypeKind::kError;
  bool int_typed() const { return type == TypeKind::kInt; }
  // Set by the checker for kName and kMember (and a kCall's callee): what the name is.
  mutable Resolution resolution;
  // Set by the checker for a kCall of a function, method, builtin or native whose
  // arguments bind (lang/arguments.h): the argument for each parameter of the called
  // declaration, in order (null: the parameter's default).
  mutable std::vector<const Expr*> bound_args;
  mutable bool args_bound = false;

  Expr(ExprKind k, SourceRange r) : kind(k), range(r) {}
  /// Frees the subtree without recursion, so that even a tree deeper than the parser's
  /// cap (built before the cap stopped the parse) cannot overflow the stack.
  ~Expr();
  Expr(const Expr&) = delete;
  Expr& operator=(const Expr&) = delete;
};

// ---------------------------------------------------------------------------------------
// Types written in declarations

enum class BaseType { kReal, kInt, kBool, kString, kClass, kInferred };

struct TypeName {
  BaseType base = BaseType::kInferred;
  std::string class_name;  // kClass
  SourceRange range;
};

// ---------------------------------------------------------------------------------------
// Agents and declarations share one node type: a block holds both, in source order.

enum class NodeKind {
  // declarations
  kImport,    // import "file.hcc";
  kClass,     // class C(params) extends B(args) { ... }
  kVar,       // var x, y = 1;   discrete int n = 0;
  kObject,    // Wheel FL(radius = 0.2);  Wheel W[6];
  kMethod,    // method Drive(a, b) { ... }
  kFunction,  // function f(x) = x * x;
  // agents
  kTell,      // an expression in agent position: a constraint, or a method call
  kBlock,     // { items }: parallel composition with local declarations
  kIf,        // if c then A [else B]
  kUnless,    // unless c then A
  kAlways,    // always A
  kHence,     // hence A
  kWhen,      // when c do A
  kEvery,     // every c do A
  kWatching,  // do A watching c
  kWait,      // wait d do A
  kNew,       // new x, y in A
  kForall,    // forall i in lo..hi do A
};

struct Node;
using NodePtr = std::unique_ptr<Node>;

/// A parameter of a class, method or function.
struct Param {
  std::string name;
  SourceRange range;
  TypeName type;
  ExprPtr default_value;  // may be null
};

/// One name in a `var`/`discrete`/`new` declaration or an object field.
struct Declarator {
  std::string name;
  SourceRange range;
  ExprPtr array_size;          // `x[N]`; null for a scalar
  ExprPtr init;                // `x = 0`: the initial value at creation; may be null
  bool guess = false;          // `x guess 0`: init is only a start value (docs/language.md)
  std::vector<Argument> args;  // object fields: `Wheel FL(radius = 0.2)`
};

struct Node {
  NodeKind kind;
  SourceRange range;
  int depth = 1;  // nesting height of agents below; the parser caps it

  // kImport: path; kClass/kMethod/kFunction: name; kObject: class name; kForall: index
  std::string name;
  SourceRange name_range;
  // kClass, kMethod, kFunction
  std::vector<Param> params;
  // kClass: `extends Base(args)`
  std::string base_name;
  SourceRange base_range;
  std::vector<Argument> base_args;
  // kVar
  bool discrete = false;
  TypeName type;
  // kVar, kObject, kNew: the declared names
  std::vector<Declarator> declarators;
  // kBlock (and a class/method body): items in source order
  std::vector<NodePtr> items;
  // agents: guard / delay / range lower bound; kFunction: its expression; kTell: the expr
  ExprPtr expr;
  ExprPtr expr2;  // kForall: upper bound
  // agent children: kIf then/else; unary combinators use `body`
  NodePtr body;
  NodePtr else_body;
  // kClass/kMethod: the body block
  NodePtr block;

  Node(NodeKind k, SourceRange r) : kind(k), range(r) {}
  ~Node();  // without recursion, like ~Expr
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;
};

/// One parsed file: its top-level items (imports, classes, declarations, agents).
struct Program {
  int file = -1;
  std::vector<NodePtr> items;
};

bool is_declaration(NodeKind k);

}  // namespace hcc::lang
