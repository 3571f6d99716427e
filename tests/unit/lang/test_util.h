// Helpers for front-end unit tests: parse and check text held in memory.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lang/checker.h"
#include "lang/diagnostics.h"
#include "lang/loader.h"

namespace hcc::lang::testing {

struct Checked {
  std::unique_ptr<SourceManager> sources = std::make_unique<SourceManager>();
  std::unique_ptr<Diagnostics> diags;
  Compilation comp;
  CheckResult result;

  std::vector<std::string> errors() const {
    std::vector<std::string> v;
    for (const auto& d : diags->all()) {
      if (d.severity == Severity::kError) v.push_back(d.message);
    }
    return v;
  }
  std::string rendered() const {
    std::string s;
    for (const auto& d : diags->all()) s += diags->render(d);
    return s;
  }
};

/// Loads `text` as main.hcc (plus `files` for imports) and checks it.
inline Checked check_text(const std::string& text,
                          const std::vector<std::pair<std::string, std::string>>& files = {},
                          const NativeDecls& natives = {}) {
  Checked c;
  c.diags = std::make_unique<Diagnostics>(*c.sources, 50);
  MemoryFileSource fs;
  for (const auto& [p, t] : files) fs.add(p, t);
  load_program_text("main.hcc", text, fs, LoadOptions{}, *c.sources, *c.diags, c.comp);
  if (!c.diags->has_errors()) c.result = check(c.comp, natives, *c.diags);
  return c;
}

}  // namespace hcc::lang::testing
