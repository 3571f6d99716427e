// Types the checker assigns to expressions, and the declarations of native code.
//
// HybridCC has few types: real (the default), int, bool, string (print and labels only),
// objects of a class, and fixed-size arrays of those. int promotes to real wherever a
// real is expected; nothing converts to or from bool, so a real used as a guard or a bool
// in arithmetic is an error the checker names. Native classes and functions (C++ code in
// stdlib/) are declared to the checker as plain data, so lang/ stays independent of the
// layers that implement them.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace hcc::lang {

struct ClassInfo;

enum class TypeKind { kError, kVoid, kReal, kInt, kBool, kString, kObject, kArray };

struct Type {
  TypeKind kind = TypeKind::kError;
  const ClassInfo* cls = nullptr;       // kObject, or the element class of an array
  TypeKind element = TypeKind::kError;  // kArray: element kind (kReal, kInt, kBool, kObject)
  long long size = -1;                  // kArray: element count when known, else -1

  static Type error() { return {}; }
  static Type of(TypeKind k) { return Type{k, nullptr, TypeKind::kError, -1}; }
  static Type object(const ClassInfo* c) {
    return Type{TypeKind::kObject, c, TypeKind::kError, -1};
  }

  bool is_error() const { return kind == TypeKind::kError; }
  bool is_numeric() const { return kind == TypeKind::kReal || kind == TypeKind::kInt; }
  /// The type of one element of an array.
  Type element_type() const;
};

/// The largest int: ints are held in doubles (like every value of a run, so that the
/// solver's slots need one type), which represent every whole number up to 2^53 - 1
/// exactly. An int result beyond it is an error, never a rounded value.
inline constexpr double kMaxInt = 9007199254740991.0;
/// The most elements an array may have, and the most indexes a `forall` or `sum` range may
/// cover: each element costs a variable, an agent or a term of an expression, so past ten
/// million a model would only exhaust memory.
inline constexpr double kMaxElements = 1e7;

/// True when `v` is a whole number in [-kMaxInt, kMaxInt] (a value an int can hold).
bool is_int_value(double v);

/// "real", "bool", "Wheel", "array of real"...
std::string to_string(const Type& t);

/// A parameter of a native function, method or class.
struct NativeParam {
  std::string name;
  TypeKind type = TypeKind::kReal;
  bool has_default = false;
  /// A string naming a file that the native reads when the object is built (a DEM):
  /// `hcc check` warns when a literal path names no file.
  bool input_file = false;
};

/// A function implemented in C++ (value and gradient live in the runtime's registry).
struct NativeFunctionDecl {
  std::string name;
  std::vector<NativeParam> params;
  TypeKind result = TypeKind::kReal;
  std::string doc;
};

/// A class implemented in C++: constructor parameters, value functions, agent methods and
/// readable fields.
struct NativeClassDecl {
  std::string name;
  std::vector<NativeParam> params;
  std::vector<NativeFunctionDecl> functions;  // obj.f(args) in expressions
  std::vector<NativeFunctionDecl> methods;    // obj.m(args) as agents
  std::vector<NativeParam> fields;            // obj.x readable values
  std::string doc;
};

/// Everything native that a program may use, by name.
struct NativeDecls {
  std::vector<NativeFunctionDecl> functions;
  std::vector<NativeClassDecl> classes;
};

}  // namespace hcc::lang
