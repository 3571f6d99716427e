// The model class of the generated oracle: a small syntax tree of HybridCC models whose
// trajectories are exactly computable.
//
// Every real variable moves with a piecewise-constant rate (`x' = c` chosen by modes),
// every guard is linear (`x >= a`, `time >= t0`, `m == k`), every reset is `x = prev(x) + d`
// or `x = c`. Event times are then roots of linear functions. The generator builds this
// tree, `print_model` writes it as HybridCC text for the engine, and the reference
// (reference.h) interprets the tree itself: the engine's parser and code are not shared.
// All generated constants are dyadic (multiples of 1/64, rates powers of two), so event
// times and values are exact in double arithmetic.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hcc::oracle {

enum class VarKind {
  kCont,       // `var x = x0` with a derivative somewhere (a state)
  kAlg,        // `var v` told by an equation under always (algebraic)
  kDiscInt,    // `discrete int m = 0`
  kPlainBool,  // `var bool f`, told under always (closed world: false when untold)
  kDiscBool    // `discrete bool b = false`, keeps its value unless told
};

struct VarDecl {
  std::string name;
  VarKind kind = VarKind::kCont;
  bool has_init = false;
  double init = 0.0;
};

enum class TermKind { kVar, kPrev, kTime, kParam };

struct Term {
  TermKind kind = TermKind::kVar;
  int id = -1;  // variable index in the class (kVar, kPrev) or parameter index (kParam)
  double coef = 1.0;
};

/// c + sum(coef * term).
struct Lin {
  double c = 0.0;
  std::vector<Term> terms;
};

enum class CmpOp { kGe, kLe, kGt, kLt, kEq };

struct Cond {
  enum Kind { kCmp, kBool, kNotBool, kTrue, kFalse };
  Kind kind = kCmp;
  Lin lhs;  // kCmp: lhs op rhs
  CmpOp op = CmpOp::kGe;
  Lin rhs;
  int var = -1;  // kBool, kNotBool
  int id = -1;   // unique per class (numbered by number_conds): a root function's identity
};

struct Agent {
  enum Kind {
    kDeriv,     // var' = rhs (rhs constant: numbers and parameters)
    kAssign,    // var = rhs
    kBoolTell,  // var = cond
    kBlock,     // { kids }
    kAsk,       // if cond then kids[0]
    kIfElse,    // if cond then kids[0] else kids[1]
    kUnless,    // unless cond then kids[0]
    kAlways,    // always kids[0]
    kWhen,      // when cond do kids[0]
    kEvery,     // every cond do kids[0]
    kWatching,  // do kids[0] watching cond
    kWait,      // wait delay do kids[0]
    kPrint      // print("text", args...)
  };
  Kind kind = kBlock;
  int var = -1;
  Lin rhs;
  Cond cond;
  double delay = 0.0;
  std::string text;
  std::vector<Lin> args;
  std::vector<Agent> kids;
};

struct ClassDecl {
  std::string name;
  std::vector<std::string> params;     // real parameters
  std::vector<double> param_defaults;  // one per parameter
  std::vector<VarDecl> vars;
  std::vector<Agent> body;
};

struct ObjectDecl {
  std::string name;
  int cls = 0;
  std::vector<std::pair<int, double>> args;  // named arguments: parameter index, value
};

struct Model {
  std::vector<ClassDecl> classes;
  std::vector<ObjectDecl> objects;
  double until = 4.0;
  double dt = 0.08;
};

/// Gives every comparison of each class a distinct id (in tree order).
void number_conds(Model& m);

/// The model as HybridCC source text.
std::string print_model(const Model& m);

/// A copy with the agents of every body and block, the object declarations and the
/// classes in an order drawn from `seed` (the meaning must not change: the fixed point is
/// order-independent).
Model shuffled(const Model& m, uint64_t seed);

}  // namespace hcc::oracle
