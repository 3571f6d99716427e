#include "runtime/model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "runtime/evaluator.h"
#include "runtime/native_registry.h"

namespace hcc::runtime {

int Model::member_slot(const lang::ClassInfo* cls, const std::string& name) const {
  ++name_lookups;
  if (cls == nullptr) {
    if (checked == nullptr) return -1;
    auto it = checked->globals.find(name);
    return it == checked->globals.end() ? -1 : it->second.slot;
  }
  const lang::Symbol* s = cls->find(name);
  return s != nullptr ? s->slot : -1;
}

int Model::add_var(Variable v) {
  if (v.serial < 0) v.serial = next_serial++;
  vars.push_back(std::move(v));
  return static_cast<int>(vars.size()) - 1;
}

int Model::add_state(Variable v, const lang::Declarator& d) {
  int id = add_var(v);  // a copy stays in v for the derivatives' names
  if (checked == nullptr || v.type != lang::TypeKind::kReal || v.discrete) return id;
  auto it = checked->derivative_variables.find(&d);
  if (it == checked->derivative_variables.end()) return id;
  bool differentiated = checked->differentiated.count(&d) > 0;
  int below = id;
  std::string path = v.path;
  for (int k = 1; k <= it->second.count; ++k) {
    path += "'";
    Variable x;
    x.made = v.made;
    x.path = path;
    x.local = v.local;
    x.decl = v.decl;
    x.derivative_of = below;
    // x^(k) is differentiated when x^(k+1) appears; the top one only when it is below the
    // highest order written (prev(x') alone makes x' a variable, not a state).
    x.has_derivative = differentiated && it->second.highest > k;
    int xid = add_var(std::move(x));
    vars[static_cast<size_t>(below)].derivative_var = xid;
    below = xid;
  }
  return id;
}

namespace {

// Objects nested inside objects at instantiation: the checker refuses recursive classes,
// so this only bounds the recursion (and its stack) for a model no design needs.
constexpr int kMaxObjectDepth = 10000;

std::string join(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

class Instantiator {
 public:
  Instantiator(Model& m, const lang::CheckResult& c, const std::map<std::string, double>& o,
               const NativeRegistry* n)
      : model_(m), checked_(c), overrides_(o), natives_(n) {}

  void run(const lang::Compilation& comp) {
    comp_ = &comp;
    model_.checked = &checked_;
    auto root = std::make_unique<Instance>();
    root->members.resize(checked_.global_layout.size());
    model_.root = root.get();
    model_.instances.push_back(std::move(root));
    auto env = std::make_shared<Env>();
    env->self = model_.root;
    model_.root_env = env;
    // The native functions the checker resolved calls to, bound by name once, here.
    for (const auto& name : checked_.native_functions) {
      ++model_.name_lookups;
      model_.native_functions.push_back(natives_ != nullptr ? natives_->find_function(name)
                                                            : nullptr);
    }
    for (const auto& prog : comp.programs) {
      for (const auto& item : prog.items) {
        if (item->kind == lang::NodeKind::kClass || item->kind == lang::NodeKind::kImport) continue;
        member(*model_.root, nullptr, *item, env);
      }
    }
    for (const auto& [path, value] : overrides_) {
      if (used_overrides_.count(path) == 0) {
        std::vector<std::string> names(params_seen_.begin(), params_seen_.end());
        std::string hint = lang::closest_name(path, names);
        throw ModelError({}, hint.empty()
                                 ? fmt::format("--param {}: no such parameter", path)
                                 : fmt::format("--param {}: no such parameter; did you mean "
                                               "'{}'?",
                                               path, hint));
      }
    }
  }

 private:
  double constant(const lang::Expr& e, const Env& env) {
    EvalContext ctx{model_, nullptr, 0.0, true, nullptr};
    return eval(e, env, ctx);
  }

  size_t array_size(const lang::Expr& e, const Env& env) {
    double v = constant(e, env);
    if (std::floor(v) != v || v < 1 || v > lang::kMaxElements) {
      throw ModelError(e.range, fmt::format("array size must be a whole number from 1 to "
                                            "10000000, found {}",
                                            v));
    }
    return static_cast<size_t>(v);
  }

  int new_var(const std::string& path, const lang::Node& decl, const lang::Declarator& d) {
    Variable v;
    v.path = path;
    v.discrete = decl.discrete;
    switch (decl.type.base) {
      case lang::BaseType::kBool:
        v.type = lang::TypeKind::kBool;
        break;
      case lang::BaseType::kInt:
        v.type = lang::TypeKind::kInt;
        break;
      default:
        v.type = lang::TypeKind::kReal;
    }
    // A state exactly when the checker saw this declaration differentiated (not a name).
    v.has_derivative =
        v.type == lang::TypeKind::kReal && !v.discrete && checked_.differentiated.count(&d) > 0;
    v.decl = d.range;
    return model_.add_state(std::move(v), d);
  }

  // A variable whose initial value is a constant (numbers and parameters) starts the run
  // at it, so prev(x) at the creation instant is that value (docs/semantics.md). An
  // initial value that reads variables or time is only known once the creation instant
  // is solved: the variable starts at 0 (false) and the initial value's equation sets it.
  // A declaration's initial value is an equation of the creation instant; a guess only
  // starts the variable there (a constant, so that it is known before anything runs).
  void initial_value(int var, const lang::Declarator& d, const EnvPtr& env) {
    if (!d.init) return;
    Variable& x = model_.vars[static_cast<size_t>(var)];
    x.init = d.init->range;
    if (checked_.guesses.count(&d) == 0) {
      model_.inits.push_back({var, d.init.get(), env, d.init->range});
      start_at_initial_value(var, *d.init, *env);
      return;
    }
    x.guess = true;
    try {
      x.value = x.left = constant(*d.init, *env);
    } catch (const RunError& e) {
      throw ModelError(d.init->range,
                       fmt::format("a guess must be known when the object is made (literals "
                                   "and parameters): {}",
                                   e.what()));
    }
  }

  void start_at_initial_value(int var, const lang::Expr& init, const Env& env) {
    double v = 0.0;
    try {
      v = constant(init, env);
    } catch (const RunError&) {
      return;  // not a constant; the creation instant evaluates (and reports) it
    }
    Variable& x = model_.vars[static_cast<size_t>(var)];
    if (x.type == lang::TypeKind::kBool) v = v != 0.0 ? 1.0 : 0.0;
    x.value = v;
    x.left = v;
  }

  // The binding of member `name` of `cls` (the top level when null) in `inst`, by the
  // checker's layout.
  Binding& member_binding(Instance& inst, const lang::ClassInfo* cls, const std::string& name,
                          const lang::SourceRange& where) {
    int slot = model_.member_slot(cls, name);
    if (slot < 0 || static_cast<size_t>(slot) >= inst.members.size()) {
      throw ModelError(where,
                       fmt::format("internal error: '{}' has no slot in the layout of {}", name,
                                   cls ? "class '" + cls->name + "'" : "the top level"));
    }
    return inst.members[static_cast<size_t>(slot)];
  }

  // The checker's type of parameter `name` of `cls` (through its slot in the layout).
  lang::TypeKind param_type(const lang::ClassInfo& cls, const std::string& name) {
    int slot = model_.member_slot(&cls, name);
    if (slot < 0 || static_cast<size_t>(slot) >= cls.layout.size()) return lang::TypeKind::kError;
    return cls.layout[static_cast<size_t>(slot)]->type.kind;
  }

  // The class a parameter of class type names (through its slot in the layout), or null.
  const lang::ClassInfo* param_class(const lang::ClassInfo& cls, const std::string& name) {
    int slot = model_.member_slot(&cls, name);
    if (slot < 0 || static_cast<size_t>(slot) >= cls.layout.size()) return nullptr;
    return cls.layout[static_cast<size_t>(slot)]->type.cls;
  }

  // Binds a class's parameters in `inst` from `args` evaluated in `caller`.
  void bind_params(Instance& inst, const lang::ClassInfo& cls,
                   const std::vector<lang::Argument>& args, const Env& caller,
                   const EnvPtr& inst_env, int depth) {
    const lang::Node& n = *cls.node;
    auto bound = bind_call(lang::param_specs(n.params), args,
                           {fmt::format("class '{}'", cls.name), {}, cls.range, true},
                           /*model_error=*/true);
    for (size_t i = 0; i < n.params.size(); ++i) {
      const lang::Param& p = n.params[i];
      const lang::Expr* arg = bound[i];
      std::string path = join(inst.path, p.name);
      params_seen_.insert(path);
      Binding b;
      if (p.type.base == lang::BaseType::kClass) {
        // An object parameter (terrain: Ground) binds the object passed, else an object
        // its default makes (terrain: Ground = FlatGround()).
        const lang::ClassInfo* want = param_class(cls, p.name);
        b.kind = Binding::kObject;
        if (arg == nullptr) {
          if (p.default_value == nullptr) {
            throw ModelError(p.range, fmt::format("missing object for '{}'", path));
          }
          b.object = default_object(path, *p.default_value, inst_env, depth);
        } else {
          EvalContext ctx{model_, nullptr, 0.0, true, nullptr};
          Ref r = resolve(*arg, caller, ctx);
          if (r.kind != Ref::kObject) throw ModelError(arg->range, "an object is expected here");
          b.object = r.object;
        }
        // A native object given for a class of functions (lang/checker.cc,
        // native_provides): its functions laid out by that class's slots.
        if (b.object != nullptr && b.object->native && want != nullptr && want->native == nullptr) {
          b.object = native_as(*b.object, *want);
        }
      } else if (auto text =
                     string_argument(arg ? *arg : *p.default_value, arg ? caller : *inst_env)) {
        if (overrides_.count(path)) {
          throw ModelError(p.range, fmt::format("--param {}: '{}' is a string parameter; --param "
                                                "sets numbers only",
                                                path, p.name));
        }
        b = Binding::string(*text);
        b.text_file = string_file(arg ? *arg : *p.default_value, arg ? caller : *inst_env);
      } else {
        b.kind = Binding::kConst;
        auto ov = overrides_.find(path);
        const lang::Expr* from = arg ? arg : p.default_value.get();
        if (ov != overrides_.end()) {
          b.value = ov->second;
          used_overrides_.insert(path);
        } else {
          b.value = constant(*from, arg ? caller : *inst_env);
        }
        if (param_type(cls, p.name) == lang::TypeKind::kInt && !lang::is_int_value(b.value)) {
          throw ModelError(
              ov != overrides_.end() ? p.range : from->range,
              fmt::format("int parameter '{}' is given {}, which is not an int{}", path, b.value,
                          ov != overrides_.end() ? " (by --param)" : ""));
        }
      }
      member_binding(inst, &cls, p.name, p.range) = b;
    }
  }

  // The object an object parameter's default makes (`FlatGround(z0 = 1)`: a call of a
  // class, its arguments read where the parameter's default is, among the parameters
  // bound before), named like the parameter.
  Instance* default_object(const std::string& path, const lang::Expr& def, const EnvPtr& env,
                           int depth) {
    const lang::Expr* callee = def.kind == lang::ExprKind::kCall ? def.a.get() : nullptr;
    auto it = callee != nullptr && callee->kind == lang::ExprKind::kName
                  ? checked_.classes.find(callee->text)
                  : checked_.classes.end();
    if (it == checked_.classes.end()) {
      throw ModelError(def.range,
                       "the default of an object parameter must make an object "
                       "(a class name with arguments: FlatGround())");
    }
    return make_object(path, *it->second, def.args, *env, depth);
  }

  // A new object of `ocls` at `path`, its arguments read in `caller`, built (members,
  // agents) and owned by the model.
  Instance* make_object(const std::string& path, const lang::ClassInfo& ocls,
                        const std::vector<lang::Argument>& args, const Env& caller, int depth) {
    auto child = std::make_unique<Instance>();
    child->path = path;
    child->cls = &ocls;
    child->members.resize(ocls.layout.size());
    auto cenv = std::make_shared<Env>();
    cenv->self = child.get();
    Instance* raw = child.get();
    model_.instances.push_back(std::move(child));
    build(*raw, ocls, args, caller, cenv, depth + 1);
    return raw;
  }

  // A native object seen as an object of the function-only class `want`: the same native
  // object, with its functions at `want`'s slots (where calls through `want` look).
  Instance* native_as(const Instance& obj, const lang::ClassInfo& want) {
    auto key = std::make_pair(obj.native.get(), &want);
    if (auto it = adapters_.find(key); it != adapters_.end()) return it->second;
    auto a = std::make_unique<Instance>();
    a->path = obj.path;
    a->cls = obj.cls;
    a->native = obj.native;
    a->native_functions.assign(want.layout.size(), nullptr);
    for (size_t s = 0; s < want.layout.size(); ++s) {
      const lang::Symbol* m = want.layout[s];
      if (m == nullptr || m->kind != lang::SymbolKind::kFunction) continue;
      ++model_.name_lookups;
      a->native_functions[s] = obj.native->function(m->name);
    }
    Instance* raw = a.get();
    model_.instances.push_back(std::move(a));
    adapters_[key] = raw;
    return raw;
  }

  // The file whose string literal a string argument's text is (a literal's own file, or
  // the file of the literal a string parameter was given), for relative file names.
  int string_file(const lang::Expr& e, const Env& env) {
    if (e.kind == lang::ExprKind::kString) return e.range.file;
    EvalContext ctx{model_, nullptr, 0.0, true, nullptr};
    Ref r = resolve(e, env, ctx);
    if (r.kind == Ref::kString && r.binding != nullptr && r.binding->text_file >= 0) {
      return r.binding->text_file;
    }
    return e.range.file;
  }

  // The text of a string-valued argument (a literal or a string parameter), else nullopt.
  std::optional<std::string> string_argument(const lang::Expr& e, const Env& env) {
    EvalContext ctx{model_, nullptr, 0.0, true, nullptr};
    return string_value(e, env, ctx);
  }

  // Creates the members of `cls` (bases first) in `inst`.
  void build(Instance& inst, const lang::ClassInfo& cls, const std::vector<lang::Argument>& args,
             const Env& caller, const EnvPtr& env, int depth) {
    if (depth > kMaxObjectDepth)
      throw ModelError(cls.range, "objects nested too deeply (recursive class?)");
    if (cls.native != nullptr) {
      build_native(inst, cls, args, caller);
      return;
    }
    bind_params(inst, cls, args, caller, env, depth);
    if (cls.base != nullptr) build(inst, *cls.base, cls.node->base_args, *env, env, depth + 1);
    for (const auto& item : cls.node->block->items) member(inst, &cls, *item, env, depth);
  }

  // A native object (a terrain): its arguments are constants or string literals.
  void build_native(Instance& inst, const lang::ClassInfo& cls,
                    const std::vector<lang::Argument>& args, const Env& caller) {
    const NativeClass* nc = natives_ ? natives_->find_class(cls.name) : nullptr;
    if (nc == nullptr)
      throw ModelError(cls.range, fmt::format("native class '{}' is not available", cls.name));
    NativeArgs na;
    std::string relative_note;             // how a relative file name was read, for the error
    const auto& params = nc->decl.params;  // the registry outlives the check result
    auto bound = bind_call(lang::param_specs(params), args,
                           {fmt::format("class '{}'", cls.name), {}, {}, true},
                           /*model_error=*/true);
    for (size_t i = 0; i < params.size(); ++i) {
      const lang::Expr* arg = bound[i];
      if (arg == nullptr) continue;  // the class's default
      const std::string& name = params[i].name;
      if (params[i].type == lang::TypeKind::kString) {
        auto text = string_argument(*arg, caller);
        if (!text) {
          throw ModelError(arg->range, fmt::format("'{}' needs a string (a literal or a string "
                                                   "parameter)",
                                                   name));
        }
        if (params[i].input_file && comp_ != nullptr) {
          std::string path = comp_->input_path(string_file(*arg, caller), *text);
          if (path != *text) {
            relative_note = fmt::format(
                " (\"{}\" is relative to the folder of the model file "
                "that names it)",
                *text);
          }
          na.strings[name] = path;
        } else {
          na.strings[name] = *text;
        }
      } else {
        na.numbers[name] = constant(*arg, caller);
      }
    }
    for (const auto& p : params) {
      std::string path = join(inst.path, p.name);
      params_seen_.insert(path);
      auto ov = overrides_.find(path);
      if (ov != overrides_.end()) {
        na.numbers[p.name] = ov->second;
        used_overrides_.insert(path);
      }
    }
    try {
      inst.native = nc->make(na);
    } catch (const std::exception& e) {
      lang::SourceRange where = args.empty() ? cls.range : args.front().value->range;
      throw ModelError(where, fmt::format("cannot create {} '{}': {}{}", cls.name, inst.path,
                                          e.what(), relative_note));
    }
    // Its functions by the checker's slots (their order in the class's declaration), bound
    // by name once, here.
    for (const auto& f : nc->decl.functions) {
      ++model_.name_lookups;
      inst.native_functions.push_back(inst.native ? inst.native->function(f.name) : nullptr);
    }
  }

  // Creates the members `item` declares in `inst` (for class `cls`; null: the top level).
  void member(Instance& inst, const lang::ClassInfo* cls, const lang::Node& item, const EnvPtr& env,
              int depth = 0) {
    switch (item.kind) {
      case lang::NodeKind::kVar:
        for (const auto& d : item.declarators) {
          std::string path = join(inst.path, d.name);
          Binding b;
          if (d.array_size) {
            b.kind = Binding::kVarArray;
            size_t n = array_size(*d.array_size, *env);
            for (size_t i = 0; i < n; ++i) {
              int v = new_var(fmt::format("{}[{}]", path, i), item, d);
              b.vars.push_back(v);
              initial_value(v, d, env);
            }
          } else {
            b.kind = Binding::kVar;
            b.var = new_var(path, item, d);
            initial_value(b.var, d, env);
          }
          member_binding(inst, cls, d.name, d.range) = b;
        }
        break;
      case lang::NodeKind::kObject: {
        auto it = checked_.classes.find(item.name);
        if (it == checked_.classes.end()) throw ModelError(item.name_range, "unknown class");
        const lang::ClassInfo& ocls = *it->second;
        for (const auto& d : item.declarators) {
          std::string path = join(inst.path, d.name);
          Binding b;
          size_t n = d.array_size ? array_size(*d.array_size, *env) : 1;
          for (size_t i = 0; i < n; ++i) {
            b.objects.push_back(make_object(d.array_size ? fmt::format("{}[{}]", path, i) : path,
                                            ocls, d.args, *env, depth));
          }
          if (d.array_size) {
            b.kind = Binding::kObjArray;
          } else {
            b.kind = Binding::kObject;
            b.object = b.objects[0];
            b.objects.clear();
          }
          member_binding(inst, cls, d.name, d.range) = b;
        }
        break;
      }
      case lang::NodeKind::kMethod:
      case lang::NodeKind::kFunction: {
        Binding b;
        b.kind = item.kind == lang::NodeKind::kMethod ? Binding::kMethod : Binding::kFunction;
        b.node = &item;
        b.object = &inst;
        member_binding(inst, cls, item.name, item.name_range) = b;
        break;
      }
      default:
        if (!lang::is_declaration(item.kind)) model_.initial.push_back({&item, env});
    }
  }

  Model& model_;
  const lang::CheckResult& checked_;
  const std::map<std::string, double>& overrides_;
  const NativeRegistry* natives_;
  const lang::Compilation* comp_ = nullptr;
  std::map<std::pair<const NativeObject*, const lang::ClassInfo*>, Instance*> adapters_;
  std::set<std::string> used_overrides_;
  std::set<std::string> params_seen_;
};

}  // namespace

Model instantiate(const lang::Compilation& comp, const lang::CheckResult& checked,
                  const std::map<std::string, double>& overrides, const NativeRegistry* natives) {
  Model m;
  Instantiator(m, checked, overrides, natives).run(comp);
  return m;
}

}  // namespace hcc::runtime
