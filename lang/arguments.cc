#include "lang/arguments.h"

#include <fmt/format.h>

#include <string_view>
#include <unordered_map>

#include <algorithm>

#include "lang/checker.h"

namespace hcc::lang {

std::vector<ParamSpec> param_specs(const std::vector<Param>& params) {
  std::vector<ParamSpec> specs;
  for (const auto& p : params) specs.push_back({p.name, p.default_value != nullptr, p.range});
  return specs;
}

std::vector<ParamSpec> param_specs(const std::vector<NativeParam>& params) {
  std::vector<ParamSpec> specs;
  for (const auto& p : params) specs.push_back({p.name, p.has_default, {}});
  return specs;
}

BoundArguments bind_arguments(const std::vector<ParamSpec>& params,
                              const std::vector<Argument>& args, const CallSite& site) {
  BoundArguments out;
  out.by_param.assign(params.size(), nullptr);
  auto error = [&](SourceRange where, std::string message, bool note_decl) {
    ArgumentError e{where, std::move(message), {}};
    if (note_decl && site.decl.valid()) e.notes.push_back({site.decl, "declared here"});
    out.errors.push_back(std::move(e));
  };
  const size_t given_positional = static_cast<size_t>(
      std::count_if(args.begin(), args.end(), [](const Argument& a) { return a.name.empty(); }));
  // Parameter positions by name, made at the first named argument (linear in the call).
  std::unordered_map<std::string_view, size_t> by_name;
  bool seen_named = false;
  bool reported_too_many = false;
  bool reported_positional_after_named = false;
  size_t positional = 0;
  for (const auto& a : args) {
    if (a.name.empty()) {
      if (seen_named) {
        if (reported_positional_after_named) {
          out.unbound.push_back(&a);
          continue;
        }
        reported_positional_after_named = true;
        error(a.value->range,
              fmt::format("a positional argument cannot follow a named one (in the call of {})",
                          site.what),
              false);
        out.unbound.push_back(&a);
        continue;
      }
      if (positional >= params.size()) {
        if (!reported_too_many) {
          error(a.value->range,
                fmt::format("too many arguments for {}: it takes {}, given {}", site.what,
                            params.size(), given_positional),
                true);
          reported_too_many = true;
        }
        out.unbound.push_back(&a);
        continue;
      }
      out.by_param[positional++] = &a;
      continue;
    }
    if (!seen_named) {
      for (size_t k = 0; k < params.size(); ++k) by_name.emplace(params[k].name, k);
    }
    seen_named = true;
    if (!site.allow_named) {
      error(a.name_range, fmt::format("{} takes no named arguments", site.what), false);
      out.unbound.push_back(&a);
      continue;
    }
    auto named = by_name.find(a.name);
    auto it = named == by_name.end() ? params.end()
                                     : params.begin() + static_cast<std::ptrdiff_t>(named->second);
    if (it == params.end()) {
      std::vector<std::string> names;
      for (const auto& p : params) names.push_back(p.name);
      std::string hint = closest_name(a.name, names);
      // A parameter list is short: also guess a parameter that abbreviates the name or
      // that the name abbreviates (`high` for `hi`, `rad` for `radius`).
      for (size_t i = 0; hint.empty() && i < names.size(); ++i) {
        const std::string& p = names[i];
        const std::string& shorter = p.size() < a.name.size() ? p : a.name;
        const std::string& longer = p.size() < a.name.size() ? a.name : p;
        if (shorter.size() >= 2 && longer.compare(0, shorter.size(), shorter) == 0) hint = p;
      }
      error(a.name_range,
            hint.empty() ? fmt::format("{} has no parameter '{}'", site.what, a.name)
                         : fmt::format("{} has no parameter '{}'; did you mean '{}'?", site.what,
                                       a.name, hint),
            true);
      out.unbound.push_back(&a);
      continue;
    }
    size_t k = static_cast<size_t>(it - params.begin());
    if (out.by_param[k] != nullptr) {
      const Argument* first = out.by_param[k];
      ArgumentError e{
          a.name_range, fmt::format("parameter '{}' of {} is given twice", a.name, site.what), {}};
      SourceRange at = first->name.empty() ? first->value->range : first->name_range;
      e.notes.push_back({at, first->name.empty() ? "given here by position" : "first given here"});
      out.errors.push_back(std::move(e));
      out.unbound.push_back(&a);
      continue;
    }
    out.by_param[k] = &a;
  }
  // A missing argument is reported only when the call is otherwise well formed: after a
  // misspelt name, "missing" would only repeat the same mistake.
  if (out.errors.empty()) {
    for (size_t k = 0; k < params.size(); ++k) {
      if (out.by_param[k] != nullptr || params[k].has_default) continue;
      ArgumentError e{site.call,
                      fmt::format("missing argument '{}' for {} (it has no default)",
                                  params[k].name, site.what),
                      {}};
      SourceRange where = params[k].range.valid() ? params[k].range : site.decl;
      if (where.valid()) e.notes.push_back({where, "parameter declared here"});
      out.errors.push_back(std::move(e));
    }
  }
  return out;
}

}  // namespace hcc::lang
