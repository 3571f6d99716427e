#include "lang/checker.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string_view>
#include <unordered_map>

#include "lang/arguments.h"
#include "lang/builtins.h"

namespace hcc::lang {

// Bases are acyclic and at most kMaxInheritanceDepth deep after checking; the step count
// is a guard for tables built otherwise.
const Symbol* ClassInfo::find(const std::string& n) const {
  int steps = 0;
  for (const ClassInfo* c = this; c != nullptr && steps++ <= kMaxInheritanceDepth; c = c->base) {
    auto it = c->members.find(n);
    if (it != c->members.end()) return &it->second;
  }
  return nullptr;
}

bool ClassInfo::is_subclass_of(const ClassInfo* other) const {
  int steps = 0;
  for (const ClassInfo* c = this; c != nullptr && steps++ <= kMaxInheritanceDepth; c = c->base) {
    if (c == other) return true;
  }
  return false;
}

namespace {

// Names longer than this get no "did you mean": a suggestion for a 30 KB identifier helps
// nobody, and the distance costs time proportional to the product of the lengths.
constexpr size_t kMaxSuggestLength = 64;

// The edit distance of `a` and `b` if it is at most `cutoff`, else cutoff + 1. Optimal
// string alignment: insertions, deletions, substitutions and swaps of two neighbouring
// letters each cost 1 (so "trun" is one edit from "turn"). Case is ignored. Three rows of
// the matrix (the swap looks two rows back), and it stops once a whole row exceeds the
// cut-off, so memory is O(|b|) and time O(|a| |b|) with both at most kMaxSuggestLength.
size_t edit_distance(const std::string& a, const std::string& b, size_t cutoff) {
  auto eq = [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) ==
           std::tolower(static_cast<unsigned char>(y));
  };
  const size_t n = a.size(), m = b.size();
  if ((n > m ? n - m : m - n) > cutoff) return cutoff + 1;
  std::vector<size_t> before(m + 1), prev(m + 1), cur(m + 1);
  for (size_t j = 0; j <= m; ++j) prev[j] = j;
  for (size_t i = 1; i <= n; ++i) {
    cur[0] = i;
    size_t row_min = cur[0];
    for (size_t j = 1; j <= m; ++j) {
      cur[j] =
          std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (eq(a[i - 1], b[j - 1]) ? 0 : 1)});
      if (i > 1 && j > 1 && eq(a[i - 1], b[j - 2]) && eq(a[i - 2], b[j - 1])) {
        cur[j] = std::min(cur[j], before[j - 2] + 1);
      }
      row_min = std::min(row_min, cur[j]);
    }
    if (row_min > cutoff) return cutoff + 1;
    std::swap(before, prev);
    std::swap(prev, cur);
  }
  return std::min(prev[m], cutoff + 1);
}

}  // namespace

std::string closest_name(const std::string& name, const std::vector<std::string>& candidates) {
  if (name.size() > kMaxSuggestLength) return {};
  // Names of one or two letters only get a guess that keeps their first letter (rr -> r,
  // h1 -> h0, but not t -> a); longer names allow one edit per three letters.
  const bool short_name = name.size() <= 2;
  size_t limit = short_name ? 1 : std::max<size_t>(1, name.size() / 3);
  std::string best;
  size_t best_d = limit + 1;
  for (const auto& c : candidates) {
    if (c == name || c.size() > kMaxSuggestLength) continue;
    if (short_name && (c.empty() || std::tolower(static_cast<unsigned char>(c[0])) !=
                                        std::tolower(static_cast<unsigned char>(name[0])))) {
      continue;
    }
    size_t d = edit_distance(name, c, best_d - 1);
    if (d < best_d) {
      best_d = d;
      best = c;
      if (best_d == 0) break;  // the same name but for case: nothing is closer
    }
  }
  return best;
}

std::string closest_keyword(const std::string& name) {
  static const std::vector<std::string> kKeywords = {
      "always", "hence",    "when",  "every", "watching", "wait",   "unless", "forall",
      "method", "function", "class", "var",   "discrete", "import", "new"};
  return closest_name(name, kKeywords);
}

namespace {

/// The most equations of one object the over-determination warning looks at: its
/// matching recurses along augmenting paths (as deep as there are equations) and takes
/// up to (equations x mentions) steps; a larger object is left to the run-time check.
constexpr size_t kMaxMatchedEquations = 2000;

// What an expression's check yields: its type, and whether its value can change during
// a run (it mentions a variable, `time`, a derivative or `prev`).
struct Val {
  Type type;
  bool variable = false;
};

struct ParamSig {
  std::string name;
  Type type;
  bool has_default = false;
  SourceRange range;
  bool input_file = false;   // NativeParam::input_file
  bool class_param = false;  // a class's parameter (accepts a native object: native_shortfall)
};

// "an int", "a real": the article for a type name.
std::string with_article(const std::string& noun) {
  bool vowel = !noun.empty() && std::string("aeiouAEIOU").find(noun[0]) != std::string::npos;
  return (vowel ? "an " : "a ") + noun;
}

const char* kind_noun(SymbolKind k) {
  switch (k) {
    case SymbolKind::kParam:
      return "parameter";
    case SymbolKind::kVar:
      return "variable";
    case SymbolKind::kDiscrete:
      return "discrete variable";
    case SymbolKind::kObject:
      return "object";
    case SymbolKind::kMethod:
      return "method";
    case SymbolKind::kFunction:
      return "function";
    case SymbolKind::kClass:
      return "class";
    case SymbolKind::kLoopIndex:
      return "loop index";
    case SymbolKind::kTime:
      return "clock";
    case SymbolKind::kBuiltinFunction:
      return "builtin function";
    case SymbolKind::kNativeFunction:
      return "native function";
  }
  return "name";
}

using SymbolTable = std::map<std::string, Symbol>;

// How the runtime reaches the names of a scope (Resolution in lang/ast.h):
// kEnv: one run-time Env (a `new`, a forall or sum index, the parameters of a method or
// function); its symbols' slots are their places in that Env.
// kBlock: the declarations of a block, which have no Env at run time (not supported yet).
// kSelfMembers: class parameters seen from the class's base arguments and parameter
// defaults, which run in the object being built: they are members of `members_of`.
enum class ScopeKind { kEnv, kBlock, kSelfMembers };
struct Scope {
  const SymbolTable* table;
  ScopeKind kind;
  const ClassInfo* members_of = nullptr;
};

// A name's symbol and how the runtime reaches it.
struct Found {
  const Symbol* symbol = nullptr;
  Resolution resolution;
};

class Checker {
 public:
  Checker(const Compilation& comp, const NativeDecls& natives, Diagnostics& diags)
      : comp_(comp), natives_(natives), diags_(diags) {}

  CheckResult run() {
    collect_natives();
    collect_globals();
    for (auto& [name, g] : result_.globals) {
      g.slot = static_cast<int>(result_.global_layout.size());
      result_.global_layout.push_back(&g);
    }
    for (const auto& prog : comp_.programs) precompute_signatures(prog.items);
    resolve_bases();
    for (auto& [name, cls] : result_.classes) {
      if (cls->node != nullptr) collect_members(*cls);
    }
    {
      std::set<const ClassInfo*> laid_out;
      for (auto& [name, cls] : result_.classes) lay_out(*cls, laid_out);
    }
    check_recursive_classes();
    for (auto& [name, cls] : result_.classes) {
      if (cls->node != nullptr) check_class(*cls);
    }
    check_top_level();
    if (!diags_.has_errors()) {
      for (auto& [name, cls] : result_.classes) {
        if (cls->node == nullptr) continue;
        std::vector<const Node*> body;
        for (const auto& item : cls->node->block->items) body.push_back(item.get());
        overdetermined(body, cls.get());
      }
      std::vector<const Node*> top;
      for (const auto& prog : comp_.programs) {
        for (const auto& item : prog.items) top.push_back(item.get());
      }
      overdetermined(top, nullptr);
    }
    // Member and global slots are known once every layout is: fill them in where a name
    // resolved to one before its class was laid out (parameter defaults).
    for (const Expr* e : slot_fixups_) {
      if (e->resolution.symbol != nullptr) e->resolution.slot = e->resolution.symbol->slot;
    }
    result_.ok = !diags_.has_errors();
    return std::move(result_);
  }

 private:
  // ------------------------------------------------------------------ collection

  void collect_natives() {
    for (const auto& f : natives_.functions) {
      Symbol s{SymbolKind::kNativeFunction, f.name, {}, Type::of(f.result)};
      s.native = &f;
      s.slot = static_cast<int>(result_.native_functions.size());
      result_.native_functions.push_back(f.name);
      native_functions_[f.name] = s;
    }
    for (const auto& nc : natives_.classes) {
      auto info = std::make_unique<ClassInfo>();
      info->name = nc.name;
      info->native = &nc;
      for (const auto& p : nc.params) {
        Symbol s{SymbolKind::kParam, p.name, {}, Type::of(p.type)};
        s.owner = info.get();
        info->params.push_back(s);
        info->members[p.name] = s;
      }
      for (const auto& f : nc.fields) {
        Symbol s{SymbolKind::kVar, f.name, {}, Type::of(f.type)};
        s.owner = info.get();
        info->members[f.name] = s;
      }
      for (const auto& f : nc.functions) {
        Symbol s{SymbolKind::kFunction, f.name, {}, Type::of(f.result)};
        s.native = &f;
        s.owner = info.get();
        // Its index in the declaration: an object of the class binds its functions in this
        // order (runtime::Instance::native_functions).
        s.slot = static_cast<int>(&f - nc.functions.data());
        info->members[f.name] = s;
      }
      for (const auto& m : nc.methods) {
        Symbol s{SymbolKind::kMethod, m.name, {}, Type::of(TypeKind::kVoid)};
        s.native = &m;
        s.owner = info.get();
        info->members[m.name] = s;
      }
      result_.classes[nc.name] = std::move(info);
    }
  }

  // A declared name may not hide a builtin or native name: `var time;` would silently
  // disconnect a model from the clock. Returns false (after reporting) for such a name.
  bool not_builtin(const std::string& name, SourceRange r) {
    const char* what = nullptr;
    if (name == "time") {
      what = "the builtin clock";
    } else if (is_builtin_name(name)) {
      what = "a builtin function";
    } else if (native_functions_.count(name)) {
      what = "a native function";
    }
    if (what == nullptr) return true;
    diags_.error(r,
                 fmt::format("duplicate name '{}': it is {} and cannot be redeclared", name, what));
    return false;
  }

  void duplicate(const std::string& what, const std::string& name, SourceRange here,
                 SourceRange first) {
    auto* d = diags_.error(here, fmt::format("duplicate {} '{}'", what, name));
    if (first.valid()) {
      Diagnostics::note(d, first, fmt::format("'{}' was first declared here", name));
    } else {
      Diagnostics::note(d, {}, fmt::format("'{}' is a native or builtin name", name));
    }
  }

  void collect_globals() {
    // Classes first: a top-level object may be declared before its class (`D d; ...
    // class D { ... }`), and its type must still be the class, not an error.
    for (const auto& prog : comp_.programs) {
      for (const auto& item : prog.items) {
        if (item->kind != NodeKind::kClass) continue;
        auto it = result_.classes.find(item->name);
        if (it != result_.classes.end()) {
          duplicate("class", item->name, item->name_range, it->second->range);
          continue;
        }
        auto info = std::make_unique<ClassInfo>();
        info->name = item->name;
        info->node = item.get();
        info->range = item->name_range;
        result_.classes[item->name] = std::move(info);
      }
    }
    for (const auto& prog : comp_.programs) {
      for (const auto& item : prog.items) {
        switch (item->kind) {
          case NodeKind::kClass:
            break;
          case NodeKind::kMethod:
            diags_.error(item->name_range,
                         fmt::format("method '{}' is outside a class: methods belong to a class "
                                     "(use 'function' for a value, or put it in a class)",
                                     item->name));
            break;
          default:
            if (is_declaration(item->kind)) declare_into(result_.globals, *item, nullptr);
        }
      }
    }
    for (const auto& [name, cls] : result_.classes) {
      auto g = result_.globals.find(name);
      if (g != result_.globals.end()) {
        duplicate("name", name, g->second.range, cls->range);
      }
    }
  }

  // Adds the names a declaration introduces to `table` (duplicates reported).
  void declare_into(SymbolTable& table, const Node& n, const ClassInfo* owner) {
    auto add = [&](Symbol s) {
      if (!not_builtin(s.name, s.range)) return;
      auto it = table.find(s.name);
      if (it != table.end()) {
        duplicate(kind_noun(s.kind), s.name, s.range, it->second.range);
        return;
      }
      if (owner != nullptr && owner->base != nullptr) {
        if (const Symbol* inherited = owner->base->find(s.name)) {
          bool overridable = (s.kind == SymbolKind::kMethod || s.kind == SymbolKind::kFunction) &&
                             inherited->kind == s.kind;
          if (!overridable) {
            auto* d = diags_.error(
                s.range, fmt::format("'{}' is already declared in base class '{}'", s.name,
                                     inherited->owner ? inherited->owner->name : "?"));
            Diagnostics::note(d, inherited->range, "declared here");
            return;
          }
          if (inherited->node && s.node &&
              inherited->node->params.size() != s.node->params.size()) {
            auto* d =
                diags_.error(s.range, fmt::format("'{}' overrides a {} of the base class with {} "
                                                  "parameter{} instead of {}",
                                                  s.name, kind_noun(s.kind), s.node->params.size(),
                                                  s.node->params.size() == 1 ? "" : "s",
                                                  inherited->node->params.size()));
            Diagnostics::note(d, inherited->range, "overridden here");
          }
        }
      }
      table.emplace(s.name, s);
    };
    switch (n.kind) {
      case NodeKind::kVar:
        for (const auto& d : n.declarators) {
          Symbol s{n.discrete ? SymbolKind::kDiscrete : SymbolKind::kVar, d.name, d.range,
                   var_type(n.type, d)};
          s.node = &n;
          s.declarator = &d;
          s.owner = owner;
          add(s);
        }
        break;
      case NodeKind::kObject: {
        const ClassInfo* cls = find_class(n.name);
        for (const auto& d : n.declarators) {
          Type t = cls ? Type::object(cls) : Type::error();
          if (d.array_size && cls) {
            t = Type{TypeKind::kArray, cls, TypeKind::kObject, literal_size(*d.array_size)};
          }
          Symbol s{SymbolKind::kObject, d.name, d.range, t};
          s.node = &n;
          s.declarator = &d;
          s.owner = owner;
          add(s);
        }
        break;
      }
      case NodeKind::kMethod: {
        Symbol s{SymbolKind::kMethod, n.name, n.name_range, Type::of(TypeKind::kVoid)};
        s.node = &n;
        s.owner = owner;
        add(s);
        break;
      }
      case NodeKind::kFunction: {
        Symbol s{SymbolKind::kFunction, n.name, n.name_range, Type::error()};
        s.node = &n;
        s.owner = owner;
        add(s);
        break;
      }
      default:
        break;
    }
  }

  // The type a declaration names; an unknown class is reported unless `quiet` (a second
  // look at a type already checked).
  Type scalar_of(const TypeName& t, bool quiet = false) {
    switch (t.base) {
      case BaseType::kInt:
        return Type::of(TypeKind::kInt);
      case BaseType::kBool:
        return Type::of(TypeKind::kBool);
      case BaseType::kString:
        return Type::of(TypeKind::kString);
      case BaseType::kClass: {
        const ClassInfo* c = find_class(t.class_name);
        if (c == nullptr) {
          if (!quiet) unknown_class(t.class_name, t.range);
          return Type::error();
        }
        return Type::object(c);
      }
      default:
        return Type::of(TypeKind::kReal);
    }
  }

  Type var_type(const TypeName& tn, const Declarator& d) {
    Type t = scalar_of(tn);
    if (d.array_size) return Type{TypeKind::kArray, nullptr, t.kind, literal_size(*d.array_size)};
    return t;
  }

  // The element count of `x[size]` when the size is an int constant, else -1 (unknown
  // until instantiation, e.g. a class parameter).
  static long long literal_size(const Expr& e) { return constant_int(e).value_or(-1); }

  // The value of an int expression made only of int literals, unary `-`/`+` and binary
  // `+ - *` (so `v[-1]` and `v[2 * 3]` are known here), or nullopt. Recursion is bounded
  // by kMaxTreeDepth; an overflow gives nullopt (the run reports it).
  static std::optional<long long> constant_int(const Expr& e) {
    switch (e.kind) {
      case ExprKind::kNumber:
        if (e.is_integer) return static_cast<long long>(e.number);
        return std::nullopt;
      case ExprKind::kUnary: {
        auto v = constant_int(*e.a);
        if (!v || e.unary_op == UnaryOp::kNot) return std::nullopt;
        if (e.unary_op == UnaryOp::kPlus) return v;
        long long r = 0;
        if (__builtin_sub_overflow(0LL, *v, &r)) return std::nullopt;
        return r;
      }
      case ExprKind::kBinary: {
        if (e.binary_op != BinaryOp::kAdd && e.binary_op != BinaryOp::kSub &&
            e.binary_op != BinaryOp::kMul) {
          return std::nullopt;
        }
        auto l = constant_int(*e.a);
        if (!l) return std::nullopt;
        auto r = constant_int(*e.b);
        if (!r) return std::nullopt;
        long long v = 0;
        bool overflow = e.binary_op == BinaryOp::kAdd   ? __builtin_add_overflow(*l, *r, &v)
                        : e.binary_op == BinaryOp::kSub ? __builtin_sub_overflow(*l, *r, &v)
                                                        : __builtin_mul_overflow(*l, *r, &v);
        if (overflow) return std::nullopt;
        return v;
      }
      default:
        return std::nullopt;
    }
  }

  const ClassInfo* find_class(const std::string& n) const {
    auto it = result_.classes.find(n);
    return it == result_.classes.end() ? nullptr : it->second.get();
  }

  void unknown_class(const std::string& n, SourceRange r) {
    std::vector<std::string> names;
    for (const auto& [k, v] : result_.classes) names.push_back(k);
    std::string hint = suggest(n, names);
    std::string keyword = hint.empty() ? closest_keyword(n) : std::string();
    diags_.error(r, !hint.empty() ? fmt::format("unknown class '{}'; did you mean '{}'?", n, hint)
                    : !keyword.empty() ? fmt::format("unknown class '{}'; did you mean the keyword "
                                                     "'{}'?",
                                                     n, keyword)
                                       : fmt::format("unknown class '{}'", n));
  }

  void resolve_bases() {
    for (auto& [name, cls] : result_.classes) {
      const Node* n = cls->node;
      if (n == nullptr || n->base_name.empty()) continue;
      if (n->base_name == n->name) {
        diags_.error(n->base_range, fmt::format("class '{}' extends itself", n->name));
        continue;
      }
      const ClassInfo* b = find_class(n->base_name);
      if (b == nullptr) {
        unknown_class(n->base_name, n->base_range);
        continue;
      }
      cls->base = b;
    }
    // Cycles through several classes: report once per cycle, at its first class (in name
    // order), and cut it there. Each class is visited once (a chain of 100,000 classes
    // costs 100,000 steps).
    std::unordered_map<const ClassInfo*, ClassInfo*> mutable_of;
    for (auto& [name, cls] : result_.classes) mutable_of[cls.get()] = cls.get();
    enum State { kUnseen, kOnPath, kDone };
    std::unordered_map<const ClassInfo*, State> state;
    for (auto& [name, cls] : result_.classes) {
      std::vector<const ClassInfo*> path;
      const ClassInfo* c = cls.get();
      while (c != nullptr && state[c] == kUnseen) {
        state[c] = kOnPath;
        path.push_back(c);
        c = c->base;
      }
      if (c != nullptr && state[c] == kOnPath) {
        auto start = std::find(path.begin(), path.end(), c);
        auto first = std::min_element(
            start, path.end(),
            [](const ClassInfo* x, const ClassInfo* y) { return x->name < y->name; });
        std::string text;
        size_t len = static_cast<size_t>(path.end() - start);
        size_t at = static_cast<size_t>(first - start);
        for (size_t k = 0; k < len; ++k)
          text += start[static_cast<std::ptrdiff_t>((at + k) % len)]->name + " -> ";
        const ClassInfo* head = *first;
        diags_.error(head->node->base_range,
                     fmt::format("inheritance cycle: {}{}", text, head->name));
        mutable_of[head]->base = nullptr;
      }
      for (const auto* x : path) state[x] = kDone;
    }
    // Depth of each chain of bases: lookups walk it, so it is capped.
    std::unordered_map<const ClassInfo*, int> depth;
    for (auto& [name, cls] : result_.classes) {
      std::vector<const ClassInfo*> path;
      for (const ClassInfo* c = cls.get(); c != nullptr && !depth.count(c); c = c->base) {
        path.push_back(c);
      }
      int d = path.empty() || path.back()->base == nullptr ? 0 : depth[path.back()->base];
      for (auto it = path.rbegin(); it != path.rend(); ++it) {
        d += 1;
        if (d > kMaxInheritanceDepth) {
          diags_.error((*it)->node->base_range,
                       fmt::format("inheritance chain too deep: '{}' would have more than {} "
                                   "base classes above it",
                                   (*it)->name, kMaxInheritanceDepth - 1));
          mutable_of[*it]->base = nullptr;
          d = 1;
        }
        depth[*it] = d;
      }
    }
  }

  void collect_members(ClassInfo& cls) {
    const Node& n = *cls.node;
    // Parameters first: their types come from the declaration or the default's type.
    scopes_.clear();
    cls_ = nullptr;
    SymbolTable earlier;
    for (const auto& p : n.params) {
      if (!not_builtin(p.name, p.range)) continue;
      Symbol s{SymbolKind::kParam, p.name, p.range, param_type(p, earlier, &cls)};
      s.param = &p;
      s.owner = &cls;
      if (cls.members.count(p.name)) {
        duplicate("parameter", p.name, p.range, cls.members[p.name].range);
        continue;
      }
      if (cls.base != nullptr) {
        const Symbol* inherited = cls.base->find(p.name);
        if (inherited != nullptr && inherited->kind != SymbolKind::kParam) {
          // A parameter is no override: the base's code would read its own member and the
          // class's code the parameter, two values under one name. (A base's parameter of
          // the same name is fine: `class D(k) extends B(k)` passes it on.)
          auto* d = diags_.error(
              p.range, fmt::format("parameter '{}' is already declared in base class '{}' as {}",
                                   p.name, inherited->owner ? inherited->owner->name : "?",
                                   kind_noun(inherited->kind)));
          Diagnostics::note(d, inherited->range, "declared here");
          continue;
        }
      }
      cls.params.push_back(s);
      cls.members.emplace(p.name, s);
      earlier.emplace(p.name, s);
    }
    for (const auto& item : n.block->items) {
      switch (item->kind) {
        case NodeKind::kImport:
          diags_.error(item->range, "import is allowed only at the top level of a file");
          break;
        case NodeKind::kClass:
          diags_.error(item->name_range,
                       fmt::format("class '{}' is declared inside class '{}': classes are "
                                   "declared at the top level",
                                   item->name, cls.name));
          break;
        default:
          if (is_declaration(item->kind)) declare_into(cls.members, *item, &cls);
      }
    }
    cls_ = &cls;
    precompute_signatures(n.block->items);
    cls_ = nullptr;
  }

  // The member layout of `cls` (ClassInfo::layout), its bases' first. An override of a
  // base method or function takes its base's slot (so a base's code calls the override);
  // every other member gets a slot of its own (a parameter may share a base member's name,
  // and each class's code reads its own). Bases are acyclic and at most
  // kMaxInheritanceDepth deep here, which bounds the recursion.
  void lay_out(ClassInfo& cls, std::set<const ClassInfo*>& done) {
    if (!done.insert(&cls).second || cls.native != nullptr) return;
    if (cls.base != nullptr) {
      lay_out(*result_.classes.at(cls.base->name), done);
      cls.layout = cls.base->layout;
    }
    auto place = [&](Symbol& s) {
      const Symbol* inherited = cls.base != nullptr ? cls.base->find(s.name) : nullptr;
      bool overrides = inherited != nullptr && inherited->slot >= 0 &&
                       inherited->owner != nullptr && inherited->owner->native == nullptr &&
                       inherited->kind == s.kind &&
                       (s.kind == SymbolKind::kMethod || s.kind == SymbolKind::kFunction);
      if (overrides) {
        s.slot = inherited->slot;
        cls.layout[static_cast<size_t>(s.slot)] = &s;
      } else {
        s.slot = static_cast<int>(cls.layout.size());
        cls.layout.push_back(&s);
      }
    };
    for (auto& [name, s] : cls.members) place(s);
    for (auto& p : cls.params) {
      auto it = cls.members.find(p.name);
      if (it != cls.members.end()) p.slot = it->second.slot;
    }
  }

  // A class whose objects contain (through object fields, arrays of them and base
  // classes) an object of the same class could never be built: instantiation would not
  // end. Reported once per cycle, at the field (or `extends`) that closes it. Depth-first
  // search with an explicit stack: a chain of 100,000 classes does not recurse.
  void check_recursive_classes() {
    struct Edge {
      const ClassInfo* to;
      SourceRange where;
      std::string field;           // empty for a base class
      bool param_default = false;  // `field` is a parameter whose default makes the object
    };
    std::map<const ClassInfo*, std::vector<Edge>> edges;
    for (const auto& [name, cls] : result_.classes) {
      if (cls->node == nullptr) continue;
      auto& out = edges[cls.get()];
      if (cls->base != nullptr) out.push_back({cls->base, cls->node->base_range, {}});
      for (const auto& [member, sym] : cls->members) {
        if (sym.kind == SymbolKind::kObject && sym.type.cls != nullptr) {
          out.push_back({sym.type.cls, sym.range, member});
        }
      }
      // A parameter whose default makes an object (object_default) contains it too.
      for (const auto& p : cls->node->params) {
        const Expr* d = p.default_value.get();
        if (p.type.base != BaseType::kClass || d == nullptr || d->kind != ExprKind::kCall ||
            d->a->kind != ExprKind::kName) {
          continue;
        }
        if (const ClassInfo* made = find_class(d->a->text)) {
          out.push_back({made, d->range, p.name, /*param_default=*/true});
        }
      }
    }
    enum Color { kWhite, kGrey, kBlack };
    std::map<const ClassInfo*, Color> color;
    struct Frame {
      const ClassInfo* cls;
      size_t next = 0;
    };
    for (const auto& [name, root] : result_.classes) {
      if (root->node == nullptr || color[root.get()] != kWhite) continue;
      std::vector<Frame> stack{{root.get()}};
      color[root.get()] = kGrey;
      while (!stack.empty()) {
        Frame& f = stack.back();
        const auto& out = edges[f.cls];
        if (f.next == out.size()) {
          color[f.cls] = kBlack;
          stack.pop_back();
          continue;
        }
        const Edge& e = out[f.next++];
        Color c = color[e.to];
        if (c == kWhite) {
          color[e.to] = kGrey;
          stack.push_back({e.to});
        } else if (c == kGrey) {
          report_recursive_class(stack, e.to, e.where, e.field, e.param_default);
        }
      }
    }
  }

  template <typename Frames>
  void report_recursive_class(const Frames& stack, const ClassInfo* to, SourceRange where,
                              const std::string& field, bool param_default) {
    std::string chain;
    bool on = false;
    for (const auto& f : stack) {
      if (f.cls == to) on = true;
      if (on) chain += f.cls->name + " -> ";
    }
    chain += to->name;
    const ClassInfo* from = stack.back().cls;
    std::string what = field.empty() ? fmt::format("class '{}' extends '{}'", from->name, to->name)
                       : param_default ? fmt::format(
                                             "the default of parameter '{}' of class '{}' is an "
                                             "object of class '{}'",
                                             field, from->name, to->name)
                                       : fmt::format("field '{}' of class '{}' is of class '{}'",
                                                     field, from->name, to->name);
    diags_.error(where, fmt::format("recursive class: {} ({}), so an object of '{}' would "
                                    "contain itself without end",
                                    what, chain, to->name));
  }

  // Parameter types of methods and functions, known before any call is checked.
  void precompute_signatures(const std::vector<NodePtr>& items) {
    for (const auto& item : items) {
      if (item->kind == NodeKind::kMethod || item->kind == NodeKind::kFunction) {
        SymbolTable params = param_table(item->params, /*report_duplicates=*/true);
        if (item->kind != NodeKind::kFunction) continue;
        for (const auto& p : item->params) {
          auto it = params.find(p.name);
          if (it == params.end() || it->second.type.kind != TypeKind::kString) continue;
          diags_.error(p.range, fmt::format("not supported yet: string parameter '{}' of a "
                                            "function (a function computes a number; pass "
                                            "strings to classes and methods)",
                                            p.name));
        }
      }
    }
  }

  // A parameter's type: declared, else its default's, else real. Defaults are constant
  // expressions over the parameters declared before.
  // `members_of`: the class whose parameters these are (its defaults run in the object
  // being built, where the earlier parameters are members); null for a method or function
  // (its defaults run in the Env of its parameters).
  Type param_type(const Param& p, const SymbolTable& earlier,
                  const ClassInfo* members_of = nullptr) {
    if (auto it = param_types_.find(&p); it != param_types_.end()) return it->second;
    Type t = compute_param_type(p, earlier, members_of);
    param_types_[&p] = t;
    return t;
  }

  Type compute_param_type(const Param& p, const SymbolTable& earlier, const ClassInfo* members_of) {
    Type declared = p.type.base == BaseType::kInferred ? Type::error() : scalar_of(p.type);
    if (p.type.base != BaseType::kInferred && declared.is_error()) return declared;
    if (!p.default_value)
      return p.type.base == BaseType::kInferred ? Type::of(TypeKind::kReal) : declared;
    // An object default is checked with its class (check_class), once every class is laid
    // out; a method's or function's is refused here.
    if (declared.kind == TypeKind::kObject) {
      if (members_of == nullptr) {
        diags_.error(p.default_value->range,
                     fmt::format("not supported yet: an object default for parameter '{}' of a "
                                 "method or function (only a class's parameters have object "
                                 "defaults)",
                                 p.name));
      }
      return declared;
    }
    scopes_.push_back(members_of != nullptr ? Scope{&earlier, ScopeKind::kSelfMembers, members_of}
                                            : Scope{&earlier, ScopeKind::kEnv});
    Val v = expr(*p.default_value);
    scopes_.pop_back();
    if (v.variable) {
      diags_.error(
          p.default_value->range,
          fmt::format("the default of parameter '{}' must be a constant expression", p.name));
    }
    if (p.type.base == BaseType::kInferred) {
      if (v.type.is_error()) return Type::of(TypeKind::kReal);
      return v.type.kind == TypeKind::kInt ? Type::of(TypeKind::kReal) : v.type;
    }
    expect_assignable(declared, v.type, p.default_value->range,
                      fmt::format("default of parameter '{}'", p.name));
    return declared;
  }

  // The default of a parameter of class type makes an object: `terrain: Ground =
  // FlatGround()`, a class name with the arguments of that class (constants, which may use
  // the parameters declared before), of the declared class, a subclass, or a native class
  // the declared class accepts (native_for_class). Each object built without that argument
  // gets its own default object, named like the parameter (M.terrain).
  void object_default(const Param& p, const Type& declared, const SymbolTable& earlier,
                      const ClassInfo* members_of) {
    const Expr& d = *p.default_value;
    const Expr* callee = d.kind == ExprKind::kCall ? d.a.get() : nullptr;
    const ClassInfo* made =
        callee != nullptr && callee->kind == ExprKind::kName ? find_class(callee->text) : nullptr;
    if (made == nullptr) {
      const ClassInfo* named = d.kind == ExprKind::kName ? find_class(d.text) : nullptr;
      diags_.error(d.range, fmt::format("the default of parameter '{}' (of class {}) must make an "
                                        "object: a class name with its arguments, such as {}()",
                                        p.name, declared.cls ? declared.cls->name : "?",
                                        named ? named->name : "FlatGround"));
      return;
    }
    scopes_.push_back(Scope{&earlier, ScopeKind::kSelfMembers, members_of});
    auto vals = check_args(signature_of_class(*made), d.args, d.range,
                           fmt::format("class '{}'", made->name), made->range, true);
    scopes_.pop_back();
    for (size_t k = 0; k < vals.size(); ++k) {
      if (vals[k] && vals[k]->variable) {
        diags_.error(d.range, fmt::format("the default of parameter '{}' must be a constant "
                                          "expression (an argument of '{}' reads a variable)",
                                          p.name, made->name));
        break;
      }
    }
    Type t = Type::object(made);
    std::string what = fmt::format("default of parameter '{}'", p.name);
    if (!native_for_class(declared, t, /*class_param=*/true, d.range, what)) {
      expect_assignable(declared, t, d.range, what);
    }
  }

  // ------------------------------------------------------------------ scopes

  const Symbol* lookup(const std::string& n) const { return find_name(n).symbol; }

  // The symbol `n` names here and how the runtime reaches it: local scopes, innermost
  // first (each run-time Env passed adds one to the depth), the class's members (its
  // bases' included), the globals, the natives, `time`.
  Found find_name(const std::string& n) const {
    int depth = 0;
    for (auto it = scopes_.rbegin(); it != scopes_.rend(); ++it) {
      auto f = it->table->find(n);
      if (f != it->table->end()) {
        switch (it->kind) {
          case ScopeKind::kEnv:
            return {&f->second, {Resolution::kLocal, depth, f->second.slot}};
          case ScopeKind::kBlock:
            return {&f->second, {Resolution::kBlockLocal}};
          case ScopeKind::kSelfMembers: {
            auto m = it->members_of->members.find(n);
            const Symbol* s = m != it->members_of->members.end() ? &m->second : &f->second;
            return {s, {Resolution::kSelf, 0, -1, s}};
          }
        }
      }
      if (it->kind == ScopeKind::kEnv) ++depth;
    }
    if (cls_ != nullptr) {
      if (const Symbol* s = cls_->find(n)) return {s, {Resolution::kSelf, 0, -1, s}};
    }
    auto g = result_.globals.find(n);
    if (g != result_.globals.end()) return {&g->second, {Resolution::kGlobal, 0, -1, &g->second}};
    auto nf = native_functions_.find(n);
    if (nf != native_functions_.end()) {
      return {&nf->second, {Resolution::kNative, 0, nf->second.slot, &nf->second}};
    }
    auto b = builtins_.find(n);
    if (b != builtins_.end()) return {&b->second, {Resolution::kTime, 0, -1, &b->second}};
    return {};
  }

  // Records on `e` how the runtime reaches what it names. A symbol that lives in no table
  // of the result is copied to CheckResult::owned_symbols: a local's once per use (its
  // scope table is gone after checking, and its address may serve another table), a
  // native function's or `time`'s once. A member's or global's slot is filled in at the
  // end of the check (see run()).
  void record(const Expr& e, const Found& f) {
    Resolution r = f.resolution;
    auto own = [&](const Symbol& s) {
      result_.owned_symbols.push_back(std::make_unique<Symbol>(s));
      return result_.owned_symbols.back().get();
    };
    if (r.kind == Resolution::kLocal || r.kind == Resolution::kBlockLocal) {
      r.symbol = own(*f.symbol);
    } else if (r.kind == Resolution::kNative || r.kind == Resolution::kTime) {
      auto [it, fresh] = owned_.try_emplace(f.symbol, nullptr);
      if (fresh) it->second = own(*f.symbol);
      r.symbol = it->second;
    }
    e.resolution = r;
    if (r.kind == Resolution::kSelf || r.kind == Resolution::kGlobal ||
        r.kind == Resolution::kMember) {
      slot_fixups_.push_back(&e);
    }
  }

  // A "did you mean" for the next error, or nothing once errors are no longer shown (past
  // --max-errors every unknown name would still pay for a search over all names).
  std::string suggest(const std::string& n, const std::vector<std::string>& candidates) const {
    return diags_.at_limit() ? std::string() : closest_name(n, candidates);
  }

  std::vector<std::string> visible_names() const {
    std::vector<std::string> v;
    for (const auto& s : scopes_) {
      for (const auto& [k, x] : *s.table) v.push_back(k);
    }
    std::set<const ClassInfo*> seen;
    for (const ClassInfo* c = cls_; c && seen.insert(c).second; c = c->base) {
      for (const auto& [k, x] : c->members) v.push_back(k);
    }
    for (const auto& [k, x] : result_.globals) v.push_back(k);
    for (const auto& [k, x] : native_functions_) v.push_back(k);
    for (const auto& [k, x] : builtins_) v.push_back(k);
    for (const auto& b : builtin_functions()) v.push_back(b.name);
    v.push_back("prev");
    v.push_back("print");
    v.push_back("error");
    return v;
  }

  // ------------------------------------------------------------------ classes and blocks

  void check_class(const ClassInfo& cls) {
    cls_ = &cls;
    scopes_.clear();
    const Node& n = *cls.node;
    {
      // Object defaults of parameters (object_default), each seeing the parameters before.
      SymbolTable earlier;
      cls_ = nullptr;
      for (const auto& p : cls.params) {
        if (p.param != nullptr && p.param->default_value != nullptr &&
            p.type.kind == TypeKind::kObject) {
          object_default(*p.param, p.type, earlier, &cls);
        }
        earlier.emplace(p.name, p);
      }
      cls_ = &cls;
      scopes_.clear();
    }
    if (cls.base != nullptr) {
      SymbolTable params;
      for (const auto& p : cls.params) params.emplace(p.name, p);
      scopes_.push_back({&params, ScopeKind::kSelfMembers, &cls});
      cls_ = nullptr;  // base arguments see only this class's parameters
      check_args(signature_of_class(*cls.base), n.base_args, n.base_range,
                 fmt::format("base class '{}'", cls.base->name), cls.base->range, true);
      cls_ = &cls;
      scopes_.clear();
    }
    in_place(Place{true, false, false}, [&] { check_items(n.block->items, /*class_body=*/true); });
    cls_ = nullptr;
  }

  void check_top_level() {
    cls_ = nullptr;
    scopes_.clear();
    for (const auto& prog : comp_.programs) {
      for (const auto& item : prog.items) {
        if (item->kind == NodeKind::kClass || item->kind == NodeKind::kImport ||
            item->kind == NodeKind::kMethod) {
          continue;
        }
        if (diags_.at_limit()) return;
        if (is_declaration(item->kind)) {
          check_decl(*item);
        } else {
          in_place(Place{true, false, false}, [&] { agent(*item); });
        }
      }
    }
  }

  // Items of a class body (declarations already collected) or of a block.
  void check_items(const std::vector<NodePtr>& items, bool class_body) {
    for (const auto& item : items) {
      if (diags_.at_limit()) return;
      if (is_declaration(item->kind)) {
        if (!class_body) {
          if (item->kind == NodeKind::kClass) {
            diags_.error(item->name_range, "classes are declared at the top level of a file");
            continue;
          }
          if (item->kind == NodeKind::kMethod) {
            diags_.error(item->name_range, "methods are declared directly in a class body");
            continue;
          }
          if (item->kind == NodeKind::kImport) {
            diags_.error(item->range, "import is allowed only at the top level of a file");
            continue;
          }
        }
        if (item->kind == NodeKind::kImport || item->kind == NodeKind::kClass) continue;
        check_decl(*item);
      } else {
        agent(*item);
      }
    }
  }

  // `var y guess e`: a start value for the initial point, for a real `var` only (a
  // discrete variable keeps its value, so a value that does not hold means nothing there;
  // an int or bool is never solved for).
  void guess(const Node& n, const Declarator& d, const Type& elem) {
    if (n.discrete) {
      diags_.error(d.init->range,
                   fmt::format("a guess is for a 'var', not a discrete variable: '{}' "
                               "keeps the value it is given (write '= value')",
                               d.name));
    } else if (elem.kind != TypeKind::kReal) {
      diags_.error(d.init->range, fmt::format("a guess is for a real variable: '{}' is {}, which "
                                              "Newton never solves for (write '= value')",
                                              d.name, to_string(elem)));
    } else {
      result_.guesses.insert(&d);
    }
  }

  void check_decl(const Node& n) {
    switch (n.kind) {
      case NodeKind::kVar:
        for (const auto& d : n.declarators) {
          Type t = var_type(n.type, d);
          if (d.array_size) check_array_size(*d.array_size);
          if (d.init) {
            Val v = expr(*d.init);
            Type elem = t.kind == TypeKind::kArray ? t.element_type() : t;
            expect_assignable(
                elem, v.type, d.init->range,
                fmt::format("{} of '{}'", d.guess ? "guess" : "initial value", d.name));
            if (d.guess) guess(n, d, elem);
          }
        }
        break;
      case NodeKind::kObject: {
        const ClassInfo* cls = find_class(n.name);
        if (cls == nullptr) {
          unknown_class(n.name, n.name_range);
          break;
        }
        for (const auto& d : n.declarators) {
          if (d.array_size) check_array_size(*d.array_size);
          check_args(signature_of_class(*cls), d.args, d.range,
                     fmt::format("class '{}'", cls->name), cls->range, true);
        }
        break;
      }
      case NodeKind::kMethod: {
        SymbolTable params = param_table(n.params);
        scopes_.push_back({&params, ScopeKind::kEnv});
        in_place(Place{false, false, true}, [&] { block(*n.block); });
        scopes_.pop_back();
        break;
      }
      case NodeKind::kFunction:
        function_result(n, cls_);
        break;
      default:
        break;
    }
  }

  void check_array_size(const Expr& e) {
    Val v = expr(e);
    if (v.type.is_error()) return;
    if (v.type.kind != TypeKind::kInt) {
      diags_.error(e.range,
                   fmt::format("an array size must be an int, found {}", to_string(v.type)));
    } else if (v.variable) {
      diags_.error(e.range, "an array size must be a constant (a number or a parameter)");
    } else if (auto n = constant_int(e); n && *n < 1) {
      diags_.error(e.range, n == 0 ? std::string("an array needs at least one element")
                                   : fmt::format("an array needs at least one element, "
                                                 "found a size of {}",
                                                 *n));
    }
  }

  SymbolTable param_table(const std::vector<Param>& params, bool report_duplicates = false) {
    SymbolTable t;
    for (const auto& p : params) {
      if (report_duplicates && !not_builtin(p.name, p.range)) continue;
      if (t.count(p.name)) {
        if (report_duplicates) duplicate("parameter", p.name, p.range, t[p.name].range);
        continue;
      }
      Symbol s{SymbolKind::kParam, p.name, p.range, param_type(p, t)};
      s.param = &p;
      s.slot = static_cast<int>(&p - params.data());  // the Env's slot for it
      t.emplace(p.name, s);
    }
    return t;
  }

  // A function's result type, computed once; a recursive function is an error.
  Type function_result(const Node& fn, const ClassInfo* owner) {
    auto it = function_types_.find(&fn);
    if (it != function_types_.end()) {
      if (!it->second) {
        diags_.error(fn.name_range,
                     fmt::format("function '{}' is recursive: a function is an expression "
                                 "and cannot call itself",
                                 fn.name));
        function_types_[&fn] = Type::error();
        return Type::error();
      }
      return *it->second;
    }
    if (function_chain_ >= kMaxFunctionChain) {
      diags_.error(fn.name_range,
                   fmt::format("functions call each other too deeply: '{}' is the {}th in a "
                               "chain of calls (the limit is {})",
                               fn.name, function_chain_ + 1, kMaxFunctionChain));
      function_types_[&fn] = Type::error();
      return Type::error();
    }
    ++function_chain_;
    Type t = function_body_type(fn, owner);
    --function_chain_;
    return t;
  }

  Type function_body_type(const Node& fn, const ClassInfo* owner) {
    function_types_[&fn] = std::nullopt;
    auto saved_scopes = scopes_;
    const ClassInfo* saved_cls = cls_;
    scopes_.clear();
    cls_ = owner;
    SymbolTable params = param_table(fn.params);
    scopes_.push_back({&params, ScopeKind::kEnv});
    Val v = expr(*fn.expr);
    scopes_ = saved_scopes;
    cls_ = saved_cls;
    if (v.type.kind == TypeKind::kVoid || v.type.kind == TypeKind::kString) {
      diags_.error(fn.expr->range,
                   fmt::format("function '{}' must compute a number or a bool", fn.name));
      v.type = Type::error();
    }
    auto& slot = function_types_[&fn];
    if (!slot) slot = v.type;
    return *slot;
  }

  void block(const Node& b) {
    SymbolTable locals;
    for (const auto& item : b.items) {
      if (item->kind == NodeKind::kVar || item->kind == NodeKind::kObject ||
          item->kind == NodeKind::kFunction) {
        declare_into(locals, *item, nullptr);
      }
    }
    scopes_.push_back({&locals, ScopeKind::kBlock});
    check_items(b.items, false);
    scopes_.pop_back();
  }

  // ------------------------------------------------------------------ agents

  // Where an agent runs (for the warnings of docs/language.md 9.6 and the guard rule):
  // `at_creation`: once, when its object is created (top level, class body);
  // `continuous`: over time (under always or hence, not below a later instant);
  // `instant_body`: in the body of an ask, when, every, wait or method (an instant).
  struct Place {
    bool at_creation = false;
    bool continuous = false;
    bool instant_body = false;
  };

  // Runs `f` at place `p`, then restores the place.
  template <typename F>
  void in_place(Place p, F f) {
    Place saved = place_;
    place_ = p;
    f();
    place_ = saved;
  }

  // The body of an ask: at the ask's instant. `warned`: the ask was warned about as judged
  // at creation, and the asks inside it need not be again.
  void ask_body(const Node& body, bool warned) {
    Place p = place_;
    p.instant_body = true;
    if (warned) p.at_creation = false;
    in_place(p, [&] { agent(body); });
  }

  void later_instant_body(const Node& body) {
    in_place(Place{false, false, true}, [&] { agent(body); });
  }

  void agent_at(const Node& n) {
    if (diags_.at_limit()) return;
    switch (n.kind) {
      case NodeKind::kTell:
        tell(*n.expr);
        break;
      case NodeKind::kBlock:
        block(n);
        break;
      case NodeKind::kIf:
      case NodeKind::kUnless: {
        const char* what = n.kind == NodeKind::kIf ? "if" : "unless";
        guard(*n.expr, what);
        bool warned = ask_at_creation(n, what);
        ask_body(*n.body, warned);
        if (n.else_body) ask_body(*n.else_body, warned);
        break;
      }
      case NodeKind::kAlways:
      case NodeKind::kHence:
        in_place(Place{false, true, false}, [&] { agent(*n.body); });
        break;
      case NodeKind::kWhen:
        guard(*n.expr, "when");
        later_instant_body(*n.body);
        break;
      case NodeKind::kEvery:
        guard(*n.expr, "every");
        later_instant_body(*n.body);
        break;
      case NodeKind::kWatching:
        agent(*n.body);
        guard(*n.expr, "watching");
        break;
      case NodeKind::kWait: {
        Val v = expr(*n.expr);
        if (!v.type.is_error() && !v.type.is_numeric()) {
          diags_.error(n.expr->range, fmt::format("the delay of 'wait' must be a number of "
                                                  "seconds, found {}",
                                                  to_string(v.type)));
        } else if (auto c = constant_value(*n.expr); c && *c < 0) {
          diags_.error(n.expr->range,
                       fmt::format("the delay of 'wait' must be >= 0, found {}", *c));
        }
        later_instant_body(*n.body);
        break;
      }
      case NodeKind::kNew: {
        SymbolTable locals;
        for (const auto& d : n.declarators) {
          if (!not_builtin(d.name, d.range)) continue;
          if (locals.count(d.name)) {
            duplicate("variable", d.name, d.range, locals[d.name].range);
            continue;
          }
          if (d.array_size) check_array_size(*d.array_size);
          Symbol s{SymbolKind::kVar, d.name, d.range, var_type(n.type, d)};
          s.node = &n;
          s.declarator = &d;
          s.slot = static_cast<int>(&d - n.declarators.data());  // the Env's slot for it
          locals.emplace(d.name, s);
          if (d.init) {
            Val v = expr(*d.init);
            expect_assignable(var_type(n.type, d), v.type, d.init->range,
                              fmt::format("initial value of '{}'", d.name));
          }
        }
        scopes_.push_back({&locals, ScopeKind::kEnv});
        agent(*n.body);
        scopes_.pop_back();
        break;
      }
      case NodeKind::kForall: {
        range_bounds(*n.expr, *n.expr2, "forall");
        not_builtin(n.name, n.name_range);
        SymbolTable index;
        Symbol i{SymbolKind::kLoopIndex, n.name, n.name_range, Type::of(TypeKind::kInt)};
        i.slot = 0;  // the index is its Env's only slot
        index.emplace(n.name, i);
        scopes_.push_back({&index, ScopeKind::kEnv});
        agent(*n.body);
        scopes_.pop_back();
        break;
      }
      default:
        // Declarations are handled by check_items; reaching here means a parser bug.
        diags_.error(n.range, "internal error: unexpected declaration in agent position");
    }
  }

  void range_bounds(const Expr& lo, const Expr& hi, const char* what) {
    for (const Expr* e : {&lo, &hi}) {
      Val v = expr(*e);
      if (v.type.is_error()) continue;
      if (v.type.kind != TypeKind::kInt) {
        diags_.error(e->range, fmt::format("the bounds of '{}' must be ints, found {}", what,
                                           to_string(v.type)));
      } else if (v.variable) {
        diags_.error(e->range, fmt::format("the bounds of '{}' must be constants", what));
      }
    }
  }

  void guard(const Expr& e, const char* what) {
    Val v = expr(e);
    if (v.type.kind == TypeKind::kBool) {
      // A guard of when/every/watching is watched over time wherever it is; an ask only
      // under always or hence.
      std::string w = what;
      if (w == "when" || w == "every" || w == "watching" || place_.continuous) {
        bool_function_in_guard(e, what);
      }
      return;
    }
    if (v.type.is_error()) return;
    std::string hint;
    if (v.type.is_numeric()) hint = " (compare it, for example 'x > 0')";
    diags_.error(e.range, fmt::format("the condition of '{}' must be bool, found {}{}", what,
                                      to_string(v.type), hint));
  }

  void tell(const Expr& e) {
    tell_root_ = &e;
    if (e.kind == ExprKind::kCall) {
      Val v = call(e, /*as_agent=*/true);
      if (v.type.is_error() || v.type.kind == TypeKind::kVoid || v.type.kind == TypeKind::kBool) {
        return;
      }
      diags_.error(e.range, fmt::format("this call computes {} value; as an agent a call "
                                        "must be a method (or constrain its value, e.g. "
                                        "'y = f(x)')",
                                        with_article(to_string(v.type))));
      return;
    }
    Val v = expr(e);
    if (v.type.is_error()) return;
    if (v.type.kind != TypeKind::kBool) {
      diags_.error(e.range, fmt::format("expected a constraint or a method call, found {} "
                                        "expression (did you mean an equation 'x = ...'?)",
                                        with_article(to_string(v.type))));
      return;
    }
    if (!v.variable && e.kind == ExprKind::kBinary && e.binary_op == BinaryOp::kEq) {
      diags_.error(e.range,
                   "this equation constrains no variable (it mentions only "
                   "parameters and constants)");
    }
    // print, error and methods run at instants: their arguments are not watched.
    bool agent_call = e.kind == ExprKind::kCall && called_.count(&e) == 0;
    if (place_.continuous && !agent_call) bool_function_in_guard(e, "");
    if (place_.instant_body) reset_without_prev(e);
  }

  // ------------------------------------------------------------------ what reads variables

  // The first part of `e` whose value can change during a run: a variable, `time`,
  // `prev`, a derivative, or a call of a user function whose body reads one (parameters,
  // loop indexes, constants and calls with constant arguments do not). Null if none.
  const Expr* first_variable(const Expr& e) {
    switch (e.kind) {
      case ExprKind::kNumber:
      case ExprKind::kBool:
      case ExprKind::kString:
        return nullptr;
      case ExprKind::kName:
      case ExprKind::kMember:
      case ExprKind::kIndex: {
        if (const Symbol* s = referenced(e)) {
          if (s->kind == SymbolKind::kVar || s->kind == SymbolKind::kDiscrete ||
              s->kind == SymbolKind::kTime) {
            return &e;
          }
        } else if (e.kind == ExprKind::kName) {
          return nullptr;  // an error already reported
        }
        if (e.kind == ExprKind::kIndex) {
          if (const Expr* v = first_variable(*e.b)) return v;
        }
        return e.a ? first_variable(*e.a) : nullptr;
      }
      case ExprKind::kDerivative:
        return &e;
      case ExprKind::kCall: {
        if (e.a->kind == ExprKind::kName && e.a->text == "prev") return &e;
        for (const auto& a : e.args) {
          if (const Expr* v = first_variable(*a.value)) return v;
        }
        if (e.a->kind == ExprKind::kMember) {
          if (const Expr* v = first_variable(*e.a->a)) return v;
        }
        auto it = called_.find(&e);
        if (it != called_.end() && function_reads_variables(*it->second->node)) return &e;
        return nullptr;
      }
      case ExprKind::kUnary:
        return first_variable(*e.a);
      case ExprKind::kBinary: {
        if (const Expr* v = first_variable(*e.a)) return v;
        return first_variable(*e.b);
      }
      case ExprKind::kConditional:
      case ExprKind::kSum: {
        for (const Expr* c : {e.a.get(), e.b.get(), e.c.get()}) {
          if (const Expr* v = c ? first_variable(*c) : nullptr) return v;
        }
        return nullptr;
      }
    }
    return nullptr;
  }

  bool function_reads_variables(const Node& fn) {
    auto it = function_reads_.find(&fn);
    if (it != function_reads_.end()) return it->second;
    function_reads_[&fn] = false;  // a recursive function is an error of its own
    bool reads = fn.expr && first_variable(*fn.expr) != nullptr;
    function_reads_[&fn] = reads;
    return reads;
  }

  // Defect 13 of the engine: a comparison inside a called function is not a root
  // function, so `when above(x) do` would never fire. Refused where the value is watched
  // over time, unless the call's value cannot change (constant arguments, a body that
  // reads no variable).
  // `keyword` is the guard's combinator, or empty for a tell under always or hence.
  void bool_function_in_guard(const Expr& e, const std::string& keyword, bool whole = true) {
    if (e.kind == ExprKind::kCall) {
      auto it = called_.find(&e);
      if (it != called_.end()) {
        const Node& fn = *it->second->node;
        auto t = function_types_.find(&fn);
        bool is_bool =
            t != function_types_.end() && t->second && t->second->kind == TypeKind::kBool;
        if (is_bool && first_variable(e) != nullptr) {
          std::string example = inlined_call(e, fn);
          if (!example.empty() && whole && !keyword.empty()) {
            const char* tail = keyword == "if" || keyword == "unless" ? " then ..."
                               : keyword == "watching"                ? ""
                                                                      : " do ...";
            example = fmt::format("{} {}{}", keyword, example, tail);
          }
          diags_.error(
              e.range,
              fmt::format("not supported yet: a comparison inside function '{}' used in {} "
                          "(a comparison in a function is not watched for crossings); write "
                          "the comparison in the {} itself{}",
                          fn.name,
                          keyword.empty() ? std::string("a constraint that holds over time")
                                          : fmt::format("the condition of '{}'", keyword),
                          keyword.empty() ? "constraint" : "condition",
                          example.empty() ? std::string() : fmt::format(", e.g. '{}'", example)));
          return;
        }
      }
    }
    auto sub = [&](const Expr* c) {
      if (c) bool_function_in_guard(*c, keyword, false);
    };
    sub(e.a.get());
    sub(e.b.get());
    sub(e.c.get());
    for (const auto& a : e.args) sub(a.value.get());
  }

  // The text of one line of source between two positions, or empty.
  std::string source_text(const SourceRange& r) const {
    if (!r.valid() || r.begin.line != r.end.line) return {};
    std::string_view line = diags_.sources().line_text(r.file, r.begin.line);
    size_t b = static_cast<size_t>(r.begin.column - 1);
    size_t e = static_cast<size_t>(r.end.column - 1);
    if (b > e || e > line.size()) return {};
    return std::string(line.substr(b, e - b));
  }

  // `above(x)` with `function above(a) = a > 1` written out: `x > 1`; empty when the
  // function's text cannot be rewritten simply (several lines, named arguments).
  std::string inlined_call(const Expr& call, const Node& fn) {
    if (call.args.size() != fn.params.size()) return {};
    std::map<std::string, std::string> arg_text;
    for (size_t i = 0; i < fn.params.size(); ++i) {
      if (!call.args[i].name.empty()) return {};
      const Expr& a = *call.args[i].value;
      std::string t = source_text(a.range);
      if (t.empty()) return {};
      bool simple = a.kind == ExprKind::kName || a.kind == ExprKind::kNumber ||
                    a.kind == ExprKind::kMember || a.kind == ExprKind::kIndex ||
                    a.kind == ExprKind::kCall || a.parenthesized;
      arg_text[fn.params[i].name] = simple ? t : "(" + t + ")";
    }
    const Expr& body = *fn.expr;
    if (!body.range.valid() || body.range.begin.line != body.range.end.line) return {};
    std::vector<const Expr*> uses;
    std::vector<const Expr*> stack = {&body};
    while (!stack.empty()) {
      const Expr* x = stack.back();
      stack.pop_back();
      if (x->kind == ExprKind::kName) {
        const Symbol* s = referenced(*x);
        if (s && s->kind == SymbolKind::kParam && arg_text.count(x->text)) uses.push_back(x);
        continue;
      }
      for (const Expr* c : {x->a.get(), x->b.get(), x->c.get()}) {
        if (c) stack.push_back(c);
      }
      for (const auto& a : x->args) stack.push_back(a.value.get());
    }
    std::sort(uses.begin(), uses.end(), [](const Expr* p, const Expr* q) {
      return p->range.begin.column < q->range.begin.column;
    });
    std::string out;
    SourcePos at = body.range.begin;
    for (const Expr* u : uses) {
      out += source_text({body.range.file, at, u->range.begin});
      out += arg_text[u->text];
      at = u->range.end;
    }
    out += source_text({body.range.file, at, body.range.end});
    return out;
  }

  // ------------------------------------------------------------------ warnings

  // The unconditional equations of one object (a class body, or the top level): tells
  // under `always` reached through blocks and `always` only, so they hold at every
  // instant and in every interval from the object's creation on.
  void always_equations(const Node& n, bool under_always, std::vector<const Expr*>& out) {
    switch (n.kind) {
      case NodeKind::kBlock:
        for (const auto& i : n.items) always_equations(*i, under_always, out);
        break;
      case NodeKind::kAlways:
        always_equations(*n.body, true, out);
        break;
      case NodeKind::kTell:
        if (under_always && n.expr->kind == ExprKind::kBinary &&
            n.expr->binary_op == BinaryOp::kEq && !n.expr->double_equals) {
          out.push_back(n.expr.get());
        }
        break;
      default:
        break;
    }
  }

  // The unknowns an equation may determine, all of them variables declared by `owner`
  // (the class, or the top level when null); false when it mentions anything else
  // whose role the checker cannot see (another object's variables, arrays, discrete
  // variables, prev, function calls). A differentiated variable counts as two unknowns,
  // x and x', so the sets are never too small.
  bool local_unknowns(const Expr& e, const ClassInfo* owner, std::set<std::string>& out) {
    switch (e.kind) {
      case ExprKind::kNumber:
      case ExprKind::kBool:
      case ExprKind::kString:
        return true;
      case ExprKind::kName: {
        const Symbol* s = referenced(e);
        if (s == nullptr) return false;
        if (s->kind == SymbolKind::kParam || s->kind == SymbolKind::kLoopIndex ||
            s->kind == SymbolKind::kTime) {
          return true;
        }
        if (s->kind != SymbolKind::kVar || s->declarator == nullptr || s->declarator->array_size) {
          return false;
        }
        bool local = false;
        if (owner != nullptr) {
          auto it = owner->members.find(s->name);
          local = s->owner == owner && it != owner->members.end() &&
                  it->second.declarator == s->declarator;
        } else {
          auto it = result_.globals.find(s->name);
          local = it != result_.globals.end() && it->second.declarator == s->declarator;
        }
        if (!local) return false;
        out.insert(s->name);
        if (result_.differentiated.count(s->declarator)) out.insert(s->name + "'");
        return true;
      }
      case ExprKind::kDerivative:
        return e.a->kind == ExprKind::kName && local_unknowns(*e.a, owner, out);
      case ExprKind::kCall: {
        if (e.a->kind != ExprKind::kName || e.a->text == "prev") return false;
        const Symbol* s = lookup(e.a->text);
        if (s != nullptr && s->kind != SymbolKind::kBuiltinFunction) return false;
        if (find_builtin(e.a->text) == nullptr) return false;
        for (const auto& a : e.args) {
          if (!local_unknowns(*a.value, owner, out)) return false;
        }
        return true;
      }
      case ExprKind::kUnary:
      case ExprKind::kBinary:
      case ExprKind::kConditional:
        for (const Expr* c : {e.a.get(), e.b.get(), e.c.get()}) {
          if (c && !local_unknowns(*c, owner, out)) return false;
        }
        return true;
      default:
        return false;
    }
  }

  // More unconditional equations than unknowns among them (a set of k equations that
  // mention fewer than k unknowns, found by a maximum matching) is certain to be over-
  // determined, whatever the rest of the model adds.
  void overdetermined(const std::vector<const Node*>& items, const ClassInfo* owner) {
    std::vector<const Expr*> eqs;
    for (const Node* i : items) always_equations(*i, false, eqs);
    std::vector<std::vector<std::string>> unknowns;
    std::vector<const Expr*> used;
    const ClassInfo* saved = cls_;
    cls_ = owner;  // for lookup of builtin names
    for (const Expr* e : eqs) {
      std::set<std::string> u;
      if (!local_unknowns(*e, owner, u)) continue;
      used.push_back(e);
      unknowns.emplace_back(u.begin(), u.end());
    }
    cls_ = saved;
    const size_t n = used.size();
    if (n < 2 || n > kMaxMatchedEquations) return;
    std::map<std::string, size_t> matched_to;  // unknown -> equation
    std::vector<std::string> match_of(n);      // equation -> unknown ("" when unmatched)
    std::function<bool(size_t, std::set<std::string>&)> augment = [&](size_t k,
                                                                      std::set<std::string>& seen) {
      for (const auto& u : unknowns[k]) {
        if (!seen.insert(u).second) continue;
        auto it = matched_to.find(u);
        if (it == matched_to.end() || augment(it->second, seen)) {
          matched_to[u] = k;
          match_of[k] = u;
          return true;
        }
      }
      return false;
    };
    for (size_t k = 0; k < n; ++k) {
      std::set<std::string> seen;
      if (!augment(k, seen)) {
        // The equations reachable from k by alternating paths share too few unknowns.
        std::set<size_t> group = {k};
        std::set<std::string> vars;
        std::vector<size_t> todo = {k};
        while (!todo.empty()) {
          size_t q = todo.back();
          todo.pop_back();
          for (const auto& u : unknowns[q]) {
            if (!vars.insert(u).second) continue;
            auto it = matched_to.find(u);
            if (it != matched_to.end() && group.insert(it->second).second) {
              todo.push_back(it->second);
            }
          }
        }
        std::string names;
        for (const auto& v : vars) names += (names.empty() ? "" : ", ") + v;
        auto* d = diags_.warning(
            Warning::kOverdetermined, used[k]->range,
            fmt::format("over-determined: {} equations under 'always' hold together at every "
                        "instant but constrain only {} unknown{}{}; one of them is redundant "
                        "or contradicts the others",
                        group.size(), vars.size(), vars.size() == 1 ? "" : "s",
                        vars.empty() ? std::string() : " (" + names + ")"));
        for (size_t g : group) {
          if (g != k) Diagnostics::note(d, used[g]->range, "equation involved");
        }
        return;  // one report per object
      }
    }
  }

  // An ask at the creation instant whose condition reads a variable is judged once.
  bool ask_at_creation(const Node& n, const char* what) {
    if (!place_.at_creation) return false;
    const Expr* v = first_variable(*n.expr);
    if (v == nullptr) return false;
    std::string name = source_text(v->range);
    std::string reads = name.empty() ? std::string("a variable") : fmt::format("'{}'", name);
    diags_.warning(
        Warning::kAskAtCreation, {n.range.file, n.range.begin, n.expr->range.end},
        fmt::format("this '{}' is judged only once, {} (at t = 0 for the objects of "
                    "the model), although its condition reads {}; write 'always {}' "
                    "to test it at every instant, or 'when' to act when the "
                    "condition becomes true",
                    what, cls_ != nullptr ? "when its object is created" : "when the model starts",
                    reads, what));
    return true;
  }

  // The variables an expression mentions outside prev() and derivatives, with a key that
  // tells two mentions of the same variable apart from others (`b.v`, `v[2]`).
  void mentions(const Expr& e, std::vector<std::pair<std::string, const Expr*>>& out,
                std::set<std::string>& in_prev, bool under_prev) {
    switch (e.kind) {
      case ExprKind::kName:
      case ExprKind::kMember:
      case ExprKind::kIndex: {
        const Symbol* s = referenced(e);
        if (s && (s->kind == SymbolKind::kVar || s->kind == SymbolKind::kDiscrete)) {
          std::string key = source_text(e.range);
          key.erase(
              std::remove_if(key.begin(), key.end(), [](char c) { return c == ' ' || c == '\t'; }),
              key.end());
          if (!key.empty()) {
            if (under_prev) {
              in_prev.insert(key);
            } else {
              out.emplace_back(key, &e);
            }
          }
        }
        if (e.kind == ExprKind::kIndex) mentions(*e.b, out, in_prev, under_prev);
        return;
      }
      case ExprKind::kDerivative:
        return;
      case ExprKind::kCall:
        if (e.a->kind == ExprKind::kName && e.a->text == "prev") {
          for (const auto& a : e.args) mentions(*a.value, out, in_prev, true);
          return;
        }
        for (const auto& a : e.args) mentions(*a.value, out, in_prev, under_prev);
        return;
      default:
        for (const Expr* c : {e.a.get(), e.b.get(), e.c.get()}) {
          if (c) mentions(*c, out, in_prev, under_prev);
        }
    }
  }

  // `v = -0.7 * v` at an instant solves for the new v on both sides (v = 0); a reset
  // means `v = -0.7 * prev(v)`.
  void reset_without_prev(const Expr& e) {
    if (e.kind != ExprKind::kBinary || e.binary_op != BinaryOp::kEq || e.double_equals) return;
    std::vector<std::pair<std::string, const Expr*>> left, right;
    std::set<std::string> in_prev;
    mentions(*e.a, left, in_prev, false);
    mentions(*e.b, right, in_prev, false);
    for (const auto& [key, at] : left) {
      if (in_prev.count(key)) continue;
      std::vector<const Expr*> same;
      for (const auto& [k2, x] : right) {
        if (k2 == key) same.push_back(x);
      }
      if (same.empty()) continue;
      std::string suggestion;
      if (e.a.get() == at && e.b->range.begin.line == e.b->range.end.line) {
        std::sort(same.begin(), same.end(), [](const Expr* p, const Expr* q) {
          return p->range.begin.column < q->range.begin.column;
        });
        std::string rhs;
        SourcePos pos = e.b->range.begin;
        for (const Expr* x : same) {
          rhs += source_text({e.b->range.file, pos, x->range.begin});
          rhs += "prev(" + source_text(x->range) + ")";
          pos = x->range.end;
        }
        rhs += source_text({e.b->range.file, pos, e.b->range.end});
        suggestion = fmt::format("{} = {}", source_text(at->range), rhs);
      }
      diags_.warning(
          Warning::kResetWithoutPrev, e.range,
          fmt::format("'{}' is on both sides of this equation at an instant, and both mean its "
                      "new value (so it is solved for, not reset from the value before); {}",
                      key,
                      suggestion.empty()
                          ? fmt::format("write prev({}) for the value before the instant", key)
                          : fmt::format("did you mean {}?", suggestion)));
      return;
    }
  }

  // ------------------------------------------------------------------ expressions

  std::optional<double> constant_value(const Expr& e) {
    if (e.kind == ExprKind::kNumber) return e.number;
    if (e.kind == ExprKind::kUnary && e.unary_op == UnaryOp::kNeg) {
      auto v = constant_value(*e.a);
      if (v) return -*v;
    }
    return std::nullopt;
  }

  void expect_assignable(const Type& to, const Type& from, SourceRange r, const std::string& what) {
    if (to.is_error() || from.is_error()) return;
    bool ok = to.kind == from.kind || (to.kind == TypeKind::kReal && from.kind == TypeKind::kInt);
    if (ok && to.kind == TypeKind::kObject) ok = from.cls && from.cls->is_subclass_of(to.cls);
    if (ok) return;
    std::string hint;
    if (to.kind == TypeKind::kReal && from.kind == TypeKind::kBool) {
      hint = " (declare it 'bool' if it is a condition)";
    } else if (to.kind == TypeKind::kInt && from.kind == TypeKind::kReal) {
      hint = " (a real does not convert to int implicitly)";
    }
    diags_.error(
        r, fmt::format("{} must be {}, found {}{}", what, to_string(to), to_string(from), hint));
  }

  // The checker recurses once per level of an expression or agent and, at a call of a
  // function not yet typed, into that function's body: kMaxCheckNesting bounds the sum.
  bool nesting_ok(SourceRange r) {
    if (nesting_ < kMaxCheckNesting) return true;
    if (!nesting_reported_) {
      nesting_reported_ = true;
      diags_.error(r, fmt::format("nesting too deep: more than {} levels of expressions and "
                                  "agents, counting the bodies of the functions they call",
                                  kMaxCheckNesting));
    }
    return false;
  }

  Val expr(const Expr& e) {
    if (!nesting_ok(e.range)) return {Type::error(), true};
    ++nesting_;
    Val v = expr_at(e);
    --nesting_;
    e.type = v.type.kind;
    return v;
  }

  void agent(const Node& n) {
    if (!nesting_ok(n.range)) return;
    ++nesting_;
    agent_at(n);
    --nesting_;
  }

  Val expr_at(const Expr& e) {
    switch (e.kind) {
      case ExprKind::kNumber:
        if (e.is_integer && std::fabs(e.number) > kMaxInt) {
          diags_.error(e.range, fmt::format("int literal too large: ints are exact up to {} "
                                            "(2^53 - 1); write a real such as {:.3g}",
                                            static_cast<long long>(kMaxInt), e.number));
          return {Type::error(), false};
        }
        return {Type::of(e.is_integer ? TypeKind::kInt : TypeKind::kReal), false};
      case ExprKind::kBool:
        return {Type::of(TypeKind::kBool), false};
      case ExprKind::kString:
        return {Type::of(TypeKind::kString), false};
      case ExprKind::kName:
        return name(e);
      case ExprKind::kMember:
        return member(e);
      case ExprKind::kIndex:
        return index(e);
      case ExprKind::kCall: {
        Val v = call(e, false);
        if (v.type.kind == TypeKind::kVoid) {
          diags_.error(e.range,
                       "this is a method call (an agent); it has no value to use in "
                       "an expression");
          return {Type::error(), true};
        }
        return v;
      }
      case ExprKind::kDerivative:
        return derivative(e);
      case ExprKind::kUnary:
        return unary(e);
      case ExprKind::kBinary:
        return binary(e);
      case ExprKind::kConditional:
        return conditional(e);
      case ExprKind::kSum:
        return sum(e);
    }
    return {};
  }

  Val symbol_value(const Symbol& s, const Expr& e) {
    resolved_.insert_or_assign(&e, s);
    switch (s.kind) {
      case SymbolKind::kParam:
      case SymbolKind::kLoopIndex:
        return {s.type, false};
      case SymbolKind::kVar:
      case SymbolKind::kDiscrete:
      case SymbolKind::kTime:
        return {s.type, true};
      case SymbolKind::kObject:
        return {s.type, false};
      case SymbolKind::kMethod:
      case SymbolKind::kFunction:
      case SymbolKind::kBuiltinFunction:
      case SymbolKind::kNativeFunction:
        diags_.error(e.range, fmt::format("'{}' is a {}; call it with arguments in parentheses",
                                          s.name, kind_noun(s.kind)));
        return {Type::error(), false};
      case SymbolKind::kClass:
        diags_.error(e.range, fmt::format("'{}' is a class, not a value", s.name));
        return {Type::error(), false};
    }
    return {};
  }

  Val name(const Expr& e) {
    Found found = find_name(e.text);
    const Symbol* s = found.symbol;
    if (s == nullptr) {
      if (find_class(e.text)) {
        diags_.error(e.range, fmt::format("'{}' is a class, not a value", e.text));
        return {Type::error(), false};
      }
      if (is_builtin_name(e.text) && e.text != "time") {
        diags_.error(e.range,
                     fmt::format("'{}' is a builtin function; call it with arguments", e.text));
        return {Type::error(), false};
      }
      std::string hint = diags_.at_limit() ? std::string() : suggest(e.text, visible_names());
      std::string keyword = hint.empty() ? closest_keyword(e.text) : std::string();
      diags_.error(
          e.range,
          !hint.empty() ? fmt::format("unknown name '{}'; did you mean '{}'?", e.text, hint)
          : !keyword.empty()
              ? fmt::format("unknown name '{}'; did you mean the keyword '{}'?", e.text, keyword)
              : fmt::format("unknown name '{}'", e.text));
      return {Type::error(), true};
    }
    record(e, found);
    return symbol_value(*s, e);
  }

  const Symbol* member_symbol(const Expr& e, const Type& base) {
    if (base.is_error()) return nullptr;
    if (base.kind == TypeKind::kArray) {
      diags_.error(e.range, fmt::format("'{}' is applied to an array; index it first, e.g. "
                                        "a[0].{}",
                                        e.text, e.text));
      return nullptr;
    }
    if (base.kind != TypeKind::kObject || base.cls == nullptr) {
      diags_.error(e.name_range, fmt::format("a {} has no member '{}' (only objects have members)",
                                             to_string(base), e.text));
      return nullptr;
    }
    const Symbol* s = base.cls->find(e.text);
    if (s == nullptr) {
      std::vector<std::string> names;
      std::set<const ClassInfo*> seen;
      for (const ClassInfo* c = base.cls; c && seen.insert(c).second; c = c->base) {
        for (const auto& [k, v] : c->members) names.push_back(k);
      }
      std::string hint = suggest(e.text, names);
      diags_.error(e.name_range,
                   hint.empty()
                       ? fmt::format("class '{}' has no member '{}'", base.cls->name, e.text)
                       : fmt::format("class '{}' has no member '{}'; did you mean '{}'?",
                                     base.cls->name, e.text, hint));
    }
    return s;
  }

  Val member(const Expr& e) {
    Val base = expr(*e.a);
    const Symbol* s = member_symbol(e, base.type);
    if (s == nullptr) return {Type::error(), base.variable};
    record(e, {s, {Resolution::kMember, 0, -1, s}});
    Val v = symbol_value(*s, e);
    return v;
  }

  Val index(const Expr& e) {
    Val base = expr(*e.a);
    Val i = expr(*e.b);
    if (!i.type.is_error() && i.type.kind != TypeKind::kInt) {
      diags_.error(e.b->range,
                   fmt::format("an array index must be an int, found {}", to_string(i.type)));
    }
    if (base.type.is_error()) return {Type::error(), true};
    if (base.type.kind != TypeKind::kArray) {
      diags_.error(e.a->range,
                   fmt::format("only arrays can be indexed; this is a {}", to_string(base.type)));
      return {Type::error(), true};
    }
    auto k = constant_int(*e.b);
    if (k && (*k < 0 || (base.type.size >= 0 && *k >= base.type.size))) {
      diags_.error(
          e.b->range,
          base.type.size >= 0
              ? fmt::format("index {} is out of range: the array has {} element{} "
                            "(indexes 0 to {})",
                            *k, base.type.size, base.type.size == 1 ? "" : "s", base.type.size - 1)
              : fmt::format("index {} is out of range: indexes start at 0", *k));
    }
    if (auto it = resolved_.find(e.a.get()); it != resolved_.end()) {
      Symbol copy = it->second;
      resolved_.insert_or_assign(&e, std::move(copy));
    }
    return {base.type.element_type(), base.variable || i.variable};
  }

  // The variable an expression names (x, a.b, v[i]), if it names one.
  const Symbol* referenced(const Expr& e) const {
    if (e.kind != ExprKind::kName && e.kind != ExprKind::kMember && e.kind != ExprKind::kIndex) {
      return nullptr;
    }
    auto it = resolved_.find(&e);
    return it == resolved_.end() ? nullptr : &it->second;
  }

  Val derivative(const Expr& e) {
    Val v = expr(*e.a);
    if (v.type.is_error()) return {Type::error(), true};
    if (e.derivative_order > kMaxDerivativeOrder) {
      diags_.error(e.range, fmt::format("a derivative of order {} (at most {}); introduce a "
                                        "variable for a lower derivative (v = x'', a = v')",
                                        e.derivative_order, kMaxDerivativeOrder));
      return {Type::of(TypeKind::kReal), true};
    }
    const Symbol* s = referenced(*e.a);
    if (s == nullptr) {
      diags_.error(e.range,
                   "only a variable can be differentiated; introduce a variable for "
                   "this expression");
      return {Type::of(TypeKind::kReal), true};
    }
    switch (s->kind) {
      case SymbolKind::kVar:
        if (s->declarator != nullptr) {
          result_.differentiated.insert(s->declarator);
          // x'' is the derivative of a variable x' of its own (docs/language.md).
          if (e.derivative_order > 1) {
            need_derivative_variables(*s, e.derivative_order - 1);
            int& h = result_.derivative_variables[s->declarator].highest;
            h = std::max(h, e.derivative_order);
          }
        }
        if (v.type.kind != TypeKind::kReal) {
          diags_.error(e.range, fmt::format("'{}' is {}; only real variables have derivatives",
                                            s->name, to_string(v.type)));
        }
        break;
      case SymbolKind::kDiscrete:
        diags_.error(e.range, fmt::format("discrete variable '{}' has no derivative (declare "
                                          "it with 'var' to make it continuous)",
                                          s->name));
        break;
      case SymbolKind::kTime:
        diags_.error(e.range, "the derivative of 'time' is always 1; write 1");
        break;
      default:
        diags_.error(e.range, fmt::format("cannot take the derivative of {} '{}': it is a "
                                          "constant",
                                          kind_noun(s->kind), s->name));
    }
    return {Type::of(TypeKind::kReal), true};
  }

  Val unary(const Expr& e) {
    Val v = expr(*e.a);
    if (v.type.is_error()) return v;
    if (e.unary_op == UnaryOp::kNot) {
      if (v.type.kind != TypeKind::kBool) {
        diags_.error(e.range, fmt::format("'!' needs a bool operand, found {}", to_string(v.type)));
        return {Type::error(), v.variable};
      }
      return v;
    }
    if (!v.type.is_numeric()) {
      diags_.error(e.range, fmt::format("'{}' needs a number, found {}", to_string(e.unary_op),
                                        to_string(v.type)));
      return {Type::error(), v.variable};
    }
    return v;
  }

  Val binary(const Expr& e) {
    Val l = expr(*e.a);
    Val r = expr(*e.b);
    bool var = l.variable || r.variable;
    if (l.type.is_error() || r.type.is_error()) return {Type::error(), var};
    const char* op = to_string(e.binary_op);
    if (e.binary_op == BinaryOp::kEq && e.double_equals) op = "==";
    auto side_error = [&](const Val& bad, const Expr& which, const char* needs) {
      diags_.error(which.range, fmt::format("'{}' needs {}, but this operand is {}", op, needs,
                                            to_string(bad.type)));
      return Val{Type::error(), var};
    };
    switch (e.binary_op) {
      case BinaryOp::kAdd:
      case BinaryOp::kSub:
      case BinaryOp::kMul:
      case BinaryOp::kDiv:
      case BinaryOp::kPow: {
        if (!l.type.is_numeric()) return side_error(l, *e.a, "numbers");
        if (!r.type.is_numeric()) return side_error(r, *e.b, "numbers");
        bool ints = l.type.kind == TypeKind::kInt && r.type.kind == TypeKind::kInt &&
                    e.binary_op != BinaryOp::kDiv && e.binary_op != BinaryOp::kPow;
        return {Type::of(ints ? TypeKind::kInt : TypeKind::kReal), var};
      }
      case BinaryOp::kLt:
      case BinaryOp::kLe:
      case BinaryOp::kGt:
      case BinaryOp::kGe:
        if (!l.type.is_numeric()) return side_error(l, *e.a, "numbers");
        if (!r.type.is_numeric()) return side_error(r, *e.b, "numbers");
        return {Type::of(TypeKind::kBool), var};
      case BinaryOp::kEq:
      case BinaryOp::kNe: {
        bool ok = (l.type.is_numeric() && r.type.is_numeric()) ||
                  (l.type.kind == TypeKind::kBool && r.type.kind == TypeKind::kBool);
        if (!ok) {
          diags_.error(e.range, fmt::format("'{}' compares two numbers or two bools, not {} "
                                            "and {}",
                                            op, to_string(l.type), to_string(r.type)));
          return {Type::error(), var};
        }
        if (&e == tell_root_ && e.binary_op == BinaryOp::kEq && !e.double_equals) {
          real_told_to_int(e, l, r);
        }
        return {Type::of(TypeKind::kBool), var};
      }
      case BinaryOp::kAnd:
      case BinaryOp::kOr:
        if (l.type.kind != TypeKind::kBool) return side_error(l, *e.a, "bools");
        if (r.type.kind != TypeKind::kBool) return side_error(r, *e.b, "bools");
        return {Type::of(TypeKind::kBool), var};
    }
    return {Type::error(), var};
  }

  // An equation that tells a real to an int (`n = 7 / 2`, `n = x` with `int n`, real x)
  // would make the solver write a real into an int; where the types show it, it is an
  // error here. "Tells" follows the engine's reading of an equation: it is written for
  // its left side (`y = n` defines the real y from n; `n = x` the int n from x), and an
  // equation whose real side is a constant can only determine the int side.
  void real_told_to_int(const Expr& e, const Val& l, const Val& r) {
    const bool left_int = l.type.kind == TypeKind::kInt;
    if (left_int == (r.type.kind == TypeKind::kInt)) return;
    const Expr& int_side = left_int ? *e.a : *e.b;
    const Expr& real_side = left_int ? *e.b : *e.a;
    const Val& int_val = left_int ? l : r;
    const Val& real_val = left_int ? r : l;
    if (!int_val.variable) return;  // an int constant: the equation constrains reals
    const Symbol* s = referenced(int_side);
    bool int_variable = s && (s->kind == SymbolKind::kVar || s->kind == SymbolKind::kDiscrete);
    if (!(left_int && int_variable) && real_val.variable) return;
    std::string what =
        int_variable ? fmt::format("int {}", s->name) : std::string("an int expression");
    diags_.error(real_side.range,
                 fmt::format("cannot tell a real to {}; use floor, ceil, div or mod (and '/' "
                             "on ints gives a real)",
                             what));
  }

  Val conditional(const Expr& e) {
    Val c = expr(*e.a);
    Val a = expr(*e.b);
    Val b = expr(*e.c);
    bool var = c.variable || a.variable || b.variable;
    if (!c.type.is_error() && c.type.kind != TypeKind::kBool) {
      diags_.error(e.a->range,
                   fmt::format("the condition of '?:' must be bool, found {}", to_string(c.type)));
    }
    if (a.type.is_error() || b.type.is_error()) return {Type::error(), var};
    if (a.type.is_numeric() && b.type.is_numeric()) {
      bool ints = a.type.kind == TypeKind::kInt && b.type.kind == TypeKind::kInt;
      return {Type::of(ints ? TypeKind::kInt : TypeKind::kReal), var};
    }
    if (a.type.kind == TypeKind::kBool && b.type.kind == TypeKind::kBool) return {a.type, var};
    if (a.type.kind == TypeKind::kString && b.type.kind == TypeKind::kString) return {a.type, var};
    diags_.error(e.range, fmt::format("the two branches of '?:' must have the same type, found "
                                      "{} and {}",
                                      to_string(a.type), to_string(b.type)));
    return {Type::error(), var};
  }

  Val sum(const Expr& e) {
    range_bounds(*e.a, *e.b, "sum");
    not_builtin(e.text, e.name_range);
    SymbolTable index;
    Symbol i{SymbolKind::kLoopIndex, e.text, e.name_range, Type::of(TypeKind::kInt)};
    i.slot = 0;  // the index is its Env's only slot
    index.emplace(e.text, i);
    scopes_.push_back({&index, ScopeKind::kEnv});
    Val v = expr(*e.c);
    scopes_.pop_back();
    if (!v.type.is_error() && !v.type.is_numeric()) {
      diags_.error(e.c->range, fmt::format("'sum' adds numbers, found {}", to_string(v.type)));
      return {Type::error(), v.variable};
    }
    return v;
  }

  // ------------------------------------------------------------------ calls

  std::vector<ParamSig> signature_of_params(const std::vector<Param>& params) {
    std::vector<ParamSig> sig;
    for (const auto& p : params) {
      auto it = param_types_.find(&p);
      Type t = it != param_types_.end() ? it->second : declared_param_type(p);
      sig.push_back({p.name, t, p.default_value != nullptr, p.range});
    }
    return sig;
  }

  // The type of a parameter without re-checking its default (already checked once).
  Type declared_param_type(const Param& p) {
    if (p.type.base != BaseType::kInferred) return scalar_of(p.type, /*quiet=*/true);
    if (!p.default_value) return Type::of(TypeKind::kReal);
    const Expr& d = *p.default_value;
    if (d.kind == ExprKind::kBool) return Type::of(TypeKind::kBool);
    if (d.kind == ExprKind::kString) return Type::of(TypeKind::kString);
    if (d.kind == ExprKind::kBinary && (d.binary_op >= BinaryOp::kEq)) {
      return Type::of(TypeKind::kBool);
    }
    return Type::of(TypeKind::kReal);
  }

  std::vector<ParamSig> signature_of_class(const ClassInfo& cls) {
    std::vector<ParamSig> sig;
    for (const auto& p : cls.params) {
      bool def = p.param ? p.param->default_value != nullptr : false;
      bool input_file = false;
      if (cls.native) {
        for (const auto& np : cls.native->params) {
          if (np.name == p.name) {
            def = np.has_default;
            input_file = np.input_file;
          }
        }
      }
      sig.push_back({p.name, p.type, def, p.range, input_file, /*class_param=*/true});
    }
    return sig;
  }

  std::vector<ParamSig> signature_of_native(const NativeFunctionDecl& f) {
    std::vector<ParamSig> sig;
    for (const auto& p : f.params) sig.push_back({p.name, Type::of(p.type), p.has_default, {}});
    return sig;
  }

  // Binds arguments to parameters (lang/arguments.h: the rule the runtime uses too),
  // reports what does not bind, and checks each bound argument's type. Returns the
  // bound arguments' values (null where none), for the caller's own type rules. A call
  // expression (`call`) that binds gets the binding recorded (Expr::bound_args).
  std::vector<std::optional<Val>> check_args(const std::vector<ParamSig>& sig,
                                             const std::vector<Argument>& args,
                                             SourceRange call_range, const std::string& what,
                                             SourceRange decl_range, bool allow_named,
                                             const Expr* call = nullptr) {
    std::vector<ParamSpec> specs;
    for (const auto& p : sig) specs.push_back({p.name, p.has_default, p.range});
    BoundArguments bound =
        bind_arguments(specs, args, CallSite{what, call_range, decl_range, allow_named});
    for (const auto& err : bound.errors) {
      auto* d = diags_.error(err.where, err.message);
      for (const auto& [where, text] : err.notes) Diagnostics::note(d, where, text);
    }
    if (call != nullptr && bound.ok()) {
      call->bound_args.clear();
      for (const Argument* a : bound.by_param) {
        call->bound_args.push_back(a != nullptr ? a->value.get() : nullptr);
      }
      call->args_bound = true;
    }
    std::vector<std::optional<Val>> vals(sig.size());
    for (size_t k = 0; k < sig.size(); ++k) {
      const Argument* a = bound.by_param[k];
      if (a == nullptr) continue;
      Val v = expr(*a->value);
      std::string arg_what = fmt::format("argument '{}' of {}", sig[k].name, what);
      if (!native_for_class(sig[k].type, v.type, sig[k].class_param, a->value->range, arg_what)) {
        expect_assignable(sig[k].type, v.type, a->value->range, arg_what);
      }
      if (sig[k].input_file) check_input_file(*a->value, what);
      vals[k] = v;
    }
    // Arguments that were not bound (errors above) are still checked for their own errors.
    for (const Argument* a : bound.unbound) expr(*a->value);
    return vals;
  }

  // A native object (a terrain) given where an object of a language class is expected.
  // Accepted for a class's parameter when every member of that class (its bases' too) is
  // a function and the native class has a function of each name with as many parameters
  // (`GeneratedTerrain g; Marsokhod M(terrain = g)` with `terrain: Ground`): calls through
  // the parameter go to the native functions, the class's own bodies are not used. Returns
  // false when this rule does not apply (the ordinary subclass rule does), true when it
  // accepted the object or reported why not.
  bool native_for_class(const Type& to, const Type& from, bool class_param, SourceRange r,
                        const std::string& what) {
    if (to.kind != TypeKind::kObject || from.kind != TypeKind::kObject || to.cls == nullptr ||
        from.cls == nullptr || from.cls->native == nullptr || to.cls->native != nullptr ||
        from.cls->is_subclass_of(to.cls)) {
      return false;
    }
    if (!class_param) {
      diags_.error(r, fmt::format("not supported yet: the native object of class '{}' for {} "
                                  "(of class '{}'); a native object is accepted for a class's "
                                  "parameter only",
                                  from.cls->name, what, to.cls->name));
      return true;
    }
    std::string missing = native_shortfall(*from.cls->native, *to.cls);
    if (!missing.empty()) {
      diags_.error(r, fmt::format("{} must be {}, found native class '{}', which does not "
                                  "provide {} of class '{}' (a native object is accepted for a "
                                  "class whose members are all functions it has)",
                                  what, to.cls->name, from.cls->name, missing, to.cls->name));
    }
    return true;
  }

  // What of class `want` the native class `n` does not provide ("function 'f'"), or "".
  static std::string native_shortfall(const NativeClassDecl& n, const ClassInfo& want) {
    for (const Symbol* m : want.layout) {
      if (m == nullptr) continue;
      if (m->kind != SymbolKind::kFunction) {
        return fmt::format("{} '{}'", kind_noun(m->kind), m->name);
      }
      const size_t arity = m->node != nullptr ? m->node->params.size() : 0;
      auto f = std::find_if(n.functions.begin(), n.functions.end(),
                            [&](const NativeFunctionDecl& d) { return d.name == m->name; });
      if (f == n.functions.end()) return fmt::format("function '{}'", m->name);
      if (f->params.size() != arity) {
        return fmt::format("function '{}' with {} parameter{} (it has {})", m->name, arity,
                           arity == 1 ? "" : "s", f->params.size());
      }
    }
    return {};
  }

  // A literal path that names nothing: the run would fail when it builds the object. Only
  // a warning, because the file may appear before the run. A relative path is read from
  // the folder of the file that names it (Compilation::input_path), as the run reads it.
  void check_input_file(const Expr& value, const std::string& what) {
    if (value.kind != ExprKind::kString || value.text.empty()) return;
    const std::string path = comp_.input_path(value.range.file, value.text);
    std::error_code ec;
    auto status = std::filesystem::status(path, ec);
    if (std::filesystem::is_regular_file(status)) return;
    bool missing = status.type() == std::filesystem::file_type::not_found;
    std::string seen = path == value.text ? "" : fmt::format(" (read as \"{}\")", path);
    diags_.warning(value.range, fmt::format("{} \"{}\" for {}{}; the run will fail to read it",
                                            missing ? "no such file" : "not a regular file",
                                            value.text, what, seen));
  }

  static size_t count_positional(const std::vector<Argument>& args) {
    return static_cast<size_t>(
        std::count_if(args.begin(), args.end(), [](const Argument& a) { return a.name.empty(); }));
  }

  void arity_exact(const std::string& fname, size_t want, const Expr& e) {
    if (e.args.size() == want) return;
    diags_.error(e.range, fmt::format("'{}' takes {} argument{}, given {}", fname, want,
                                      want == 1 ? "" : "s", e.args.size()));
  }

  Val call(const Expr& e, bool as_agent) {
    const Expr& callee = *e.a;
    if (callee.kind == ExprKind::kName) {
      const std::string& n = callee.text;
      Found found = find_name(n);
      const Symbol* s = found.symbol;
      if (s == nullptr || s->kind == SymbolKind::kBuiltinFunction) {
        if (n == "prev") {
          callee.resolution.kind = Resolution::kPrev;
          return prev(e);
        }
        if (n == "print" || n == "error") {
          callee.resolution.kind = n == "print" ? Resolution::kPrint : Resolution::kError;
          if (!as_agent) {
            diags_.error(e.range, fmt::format("'{}' is an agent; it has no value to use in an "
                                              "expression",
                                              n));
            return {Type::error(), true};
          }
          for (const auto& a : e.args) {
            if (!a.name.empty()) {
              diags_.error(a.name_range, fmt::format("print takes no named arguments; to print "
                                                     "a comparison write '{} == ...'",
                                                     a.name));
              continue;
            }
            Val v = expr(*a.value);
            if (v.type.kind == TypeKind::kObject || v.type.kind == TypeKind::kArray) {
              diags_.error(a.value->range, fmt::format("print shows strings, numbers and bools, "
                                                       "not {}",
                                                       to_string(v.type)));
            }
          }
          return {Type::of(TypeKind::kVoid), true};
        }
        if (const BuiltinFunction* bf = find_builtin(n)) {
          callee.resolution.kind = Resolution::kBuiltin;
          callee.resolution.builtin = bf;
          return builtin_call(*bf, e);
        }
        if (s == nullptr && find_class(n) != nullptr) {
          // Only an object parameter's default makes an object (object_default).
          diags_.error(callee.range,
                       fmt::format("not supported yet: making an object of class '{}' in an "
                                   "expression; declare it ({} name(...);) and use its name (a "
                                   "class's parameter may have {}(...) as its default)",
                                   n, n, n));
          for (const auto& a : e.args) expr(*a.value);
          return {Type::error(), true};
        }
        std::vector<std::string> fns;
        if (!diags_.at_limit()) {
          for (const auto& name : visible_names()) fns.push_back(name);
        }
        std::string hint = suggest(n, fns);
        std::string keyword = hint.empty() ? closest_keyword(n) : std::string();
        diags_.error(
            callee.range,
            !hint.empty() ? fmt::format("unknown function '{}'; did you mean '{}'?", n, hint)
            : !keyword.empty()
                ? fmt::format("unknown function '{}'; did you mean the keyword '{}'?", n, keyword)
                : fmt::format("unknown function '{}'", n));
        for (const auto& a : e.args) expr(*a.value);
        return {Type::error(), true};
      }
      record(callee, found);
      // A global function runs in the top level (its names are the globals), whichever
      // class calls it; only a block's function sees the class around it.
      const ClassInfo* owner = found.resolution.kind == Resolution::kGlobal ? nullptr : cls_;
      return call_symbol(*s, e, callee.range, owner);
    }
    if (callee.kind == ExprKind::kMember) {
      Val base = expr(*callee.a);
      const Symbol* s = member_symbol(callee, base.type);
      if (s == nullptr) {
        for (const auto& a : e.args) expr(*a.value);
        return {Type::error(), true};
      }
      record(callee, {s, {Resolution::kMember, 0, -1, s}});
      return call_symbol(*s, e, callee.name_range, base.type.cls);
    }
    diags_.error(callee.range, "only functions and methods can be called");
    return {Type::error(), true};
  }

  // A builtin function (lang/builtins.h): its parameters bind like any call's.
  Val builtin_call(const BuiltinFunction& bf, const Expr& e) {
    const size_t want = bf.params.size();
    bool named = std::any_of(e.args.begin(), e.args.end(),
                             [](const Argument& a) { return !a.name.empty(); });
    if (!named && e.args.size() != want) {
      arity_exact(bf.name, want, e);
      for (const auto& a : e.args) expr(*a.value);
      return {Type::error(), true};
    }
    std::vector<ParamSig> sig;
    for (const auto& p : bf.params) sig.push_back({p.name, Type::of(p.type), false, {}});
    auto vals =
        check_args(sig, e.args, e.range, fmt::format("function '{}'", bf.name), {}, true, &e);
    bool var = false, ints = true;
    for (const auto& v : vals) {
      if (!v) continue;
      var = var || v->variable;
      ints = ints && v->type.kind == TypeKind::kInt;
    }
    TypeKind result = bf.int_when_int_args && ints ? TypeKind::kInt : bf.result;
    return {Type::of(result), var};
  }

  // A member function called on an object may run an override of a subclass (the
  // override takes the base's slot): the call's type covers every override, so
  // `function height(x, y) = 0` in a base and `= 0.5 * x` in a subclass make a real call,
  // not an int one that fails at run time.
  Type with_overrides(Type t, const Symbol& s) {
    for (const auto& [name, cls] : result_.classes) {
      if (cls.get() == s.owner || cls->native != nullptr || !cls->is_subclass_of(s.owner)) continue;
      auto m = cls->members.find(s.name);
      if (m == cls->members.end() || m->second.kind != SymbolKind::kFunction ||
          m->second.node == nullptr || m->second.node == s.node)
        continue;
      Type o = function_result(*m->second.node, cls.get());
      if (t.kind == TypeKind::kInt && o.kind == TypeKind::kReal) t = o;
    }
    return t;
  }

  Val call_symbol(const Symbol& s, const Expr& e, SourceRange callee_range,
                  const ClassInfo* owner) {
    switch (s.kind) {
      case SymbolKind::kMethod: {
        auto sig = s.native ? signature_of_native(*s.native) : signature_of_params(s.node->params);
        check_args(sig, e.args, e.range, fmt::format("method '{}'", s.name), s.range, true, &e);
        return {Type::of(TypeKind::kVoid), true};
      }
      case SymbolKind::kFunction:
      case SymbolKind::kNativeFunction: {
        if (!s.native && s.node != nullptr) called_[&e] = &s;
        auto sig = s.native ? signature_of_native(*s.native) : signature_of_params(s.node->params);
        auto vals = check_args(sig, e.args, e.range, fmt::format("function '{}'", s.name), s.range,
                               true, &e);
        Type t = s.native ? Type::of(s.native->result)
                          : function_result(*s.node, s.owner ? s.owner : owner);
        if (!s.native && s.node != nullptr && s.owner != nullptr) t = with_overrides(t, s);
        // A global native function (deg2rad, hypot, ...) is pure: of constant arguments it
        // is a constant, so it may appear in a parameter's default or a base argument.
        bool var = s.kind != SymbolKind::kNativeFunction;
        for (const auto& v : vals) var = var || (v && v->variable);
        return {t, var};
      }
      default:
        diags_.error(callee_range, fmt::format("'{}' is a {} ({}), not a function or method",
                                               s.name, kind_noun(s.kind), to_string(s.type)));
        for (const auto& a : e.args) expr(*a.value);
        return {Type::error(), true};
    }
  }

  Val prev(const Expr& e) {
    if (e.args.size() != 1) {
      arity_exact("prev", 1, e);
      for (const auto& a : e.args) expr(*a.value);
      return {Type::error(), true};
    }
    if (!e.args[0].name.empty()) {
      diags_.error(e.args[0].name_range, "prev takes no named arguments: write prev(x)");
      return {Type::error(), true};
    }
    const Expr& arg = *e.args[0].value;
    Val v = expr(arg);
    if (v.type.is_error()) return {Type::error(), true};
    if (arg.kind == ExprKind::kDerivative) {
      // prev(x'): the left limit of the derivative, held in the variable x' (made for it).
      const Symbol* d = referenced(*arg.a);
      if (d != nullptr && d->kind == SymbolKind::kVar && d->declarator != nullptr &&
          v.type.kind == TypeKind::kReal) {
        need_derivative_variables(*d, arg.derivative_order);
      }
      return {v.type, true};
    }
    const Symbol* s = referenced(arg);
    if (s == nullptr || (s->kind != SymbolKind::kVar && s->kind != SymbolKind::kDiscrete)) {
      std::string what =
          s ? fmt::format("{} '{}'", kind_noun(s->kind), s->name) : std::string("an expression");
      diags_.error(arg.range, fmt::format("prev() needs a variable; this is {}", what));
      return {Type::error(), true};
    }
    return {v.type, true};
  }

  // Variable `s` needs variables for its derivatives up to order `order` (x', x'', ...).
  void need_derivative_variables(const Symbol& s, int order) {
    int& have = result_.derivative_variables[s.declarator].count;
    have = std::max(have, order);
  }

  const Compilation& comp_;
  const NativeDecls& natives_;
  Diagnostics& diags_;
  CheckResult result_;
  SymbolTable native_functions_;
  SymbolTable builtins_ = {
      {"time", Symbol{SymbolKind::kTime, "time", {}, Type::of(TypeKind::kReal)}},
  };
  const ClassInfo* cls_ = nullptr;
  Place place_;
  const Expr* tell_root_ = nullptr;  // the expression of the tell being checked
  int nesting_ = 0;                  // recursion depth of expr() and agent()
  int function_chain_ = 0;           // functions being typed, each inside the previous
  bool nesting_reported_ = false;
  std::vector<Scope> scopes_;
  std::vector<const Expr*> slot_fixups_;  // resolutions whose slot is read at the end
  std::unordered_map<const Symbol*, const Symbol*> owned_;  // natives, time: their copies
  std::unordered_map<const Param*, Type> param_types_;
  // What each name use resolved to, by value: the scope tables that held the symbols
  // (parameters, locals) are gone by the time later passes ask (a function's body is read
  // again when it is called from a guard).
  std::unordered_map<const Expr*, Symbol> resolved_;
  std::unordered_map<const Node*, std::optional<Type>> function_types_;
  std::unordered_map<const Expr*, const Symbol*> called_;  // calls of user functions
  std::unordered_map<const Node*, bool> function_reads_;   // body reads a variable
};

}  // namespace

CheckResult check(const Compilation& comp, const NativeDecls& natives, Diagnostics& diags) {
  return Checker(comp, natives, diags).run();
}

}  // namespace hcc::lang
