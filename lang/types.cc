#include "lang/types.h"

#include <cmath>

#include "lang/checker.h"

namespace hcc::lang {

Type Type::element_type() const {
  if (kind != TypeKind::kArray) return error();
  Type t = of(element);
  t.cls = cls;
  return t;
}

bool is_int_value(double v) { return std::floor(v) == v && std::fabs(v) <= kMaxInt; }

std::string to_string(const Type& t) {
  switch (t.kind) {
    case TypeKind::kError:
      return "<error>";
    case TypeKind::kVoid:
      return "an agent (no value)";
    case TypeKind::kReal:
      return "real";
    case TypeKind::kInt:
      return "int";
    case TypeKind::kBool:
      return "bool";
    case TypeKind::kString:
      return "string";
    case TypeKind::kObject:
      return t.cls ? t.cls->name : "object";
    case TypeKind::kArray:
      return "array of " + to_string(t.element_type());
  }
  return "?";
}

}  // namespace hcc::lang
