#include "runtime/native_registry.h"

#include <stdexcept>

#include "lang/builtins.h"

namespace hcc::runtime {

void NativeRegistry::add_function(NativeFunction f) {
  if (!f.value || !f.gradient) {
    throw std::logic_error("native function '" + f.decl.name + "' needs a value and a gradient");
  }
  if (lang::is_builtin_name(f.decl.name)) {
    throw std::logic_error("native function '" + f.decl.name +
                           "' has the name of a builtin (lang/builtins.h)");
  }
  for (const auto& p : f.decl.params) {
    if (p.has_default) {
      throw std::logic_error("native function '" + f.decl.name + "': parameter '" + p.name +
                             "' has a default; not supported yet (value() takes every argument)");
    }
  }
  std::string name = f.decl.name;
  if (!functions_.emplace(name, std::move(f)).second) {
    throw std::logic_error("native function '" + name + "' registered twice");
  }
}

void NativeRegistry::add_class(NativeClass c) {
  for (const auto& existing : classes_) {
    if (existing.decl.name == c.decl.name) {
      throw std::logic_error("native class '" + c.decl.name + "' registered twice");
    }
  }
  if (!c.make) throw std::logic_error("native class '" + c.decl.name + "' needs a constructor");
  classes_.push_back(std::move(c));
}

const NativeClass* NativeRegistry::find_class(const std::string& name) const {
  for (const auto& c : classes_) {
    if (c.decl.name == name) return &c;
  }
  return nullptr;
}

const NativeFunction* NativeRegistry::find_function(const std::string& name) const {
  auto it = functions_.find(name);
  return it == functions_.end() ? nullptr : &it->second;
}

lang::NativeDecls NativeRegistry::declarations() const {
  lang::NativeDecls d;
  for (const auto& [name, f] : functions_) d.functions.push_back(f.decl);
  for (const auto& c : classes_) d.classes.push_back(c.decl);
  return d;
}

}  // namespace hcc::runtime
