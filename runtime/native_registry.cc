#include "runtime/native_registry.h"

#include <stdexcept>

namespace hcc::runtime {

void NativeRegistry::add_function(NativeFunction f) {
  if (!f.value || !f.gradient) {
    throw std::logic_error("native function '" + f.decl.name + "' needs a value and a gradient");
  }
  std::string name = f.decl.name;
  if (!functions_.emplace(name, std::move(f)).second) {
    throw std::logic_error("native function '" + name + "' registered twice");
  }
}

void NativeRegistry::add_class(lang::NativeClassDecl c) {
  for (const auto& existing : classes_) {
    if (existing.name == c.name) {
      throw std::logic_error("native class '" + c.name + "' registered twice");
    }
  }
  classes_.push_back(std::move(c));
}

const NativeFunction* NativeRegistry::find_function(const std::string& name) const {
  auto it = functions_.find(name);
  return it == functions_.end() ? nullptr : &it->second;
}

lang::NativeDecls NativeRegistry::declarations() const {
  lang::NativeDecls d;
  for (const auto& [name, f] : functions_) d.functions.push_back(f.decl);
  d.classes = classes_;
  return d;
}

}  // namespace hcc::runtime
