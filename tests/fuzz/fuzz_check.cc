// libFuzzer target: the whole front end (scanner, parser, loader, checker, rendering of
// diagnostics) on arbitrary bytes. Imports resolve in memory, so a fuzz input can import
// the one library file below but never touches the disk. Any crash, sanitizer report,
// hang (-timeout) or runaway memory (-rss_limit_mb) is a bug.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "lang/checker.h"
#include "lang/loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  hcc::lang::MemoryFileSource fs;
  fs.add("lib.hcc", "class Lib(k = 1) { var x; method m(a) { x = a } function f(z) = z * k; }\n");
  hcc::lang::SourceManager sources;
  hcc::lang::Diagnostics diags(sources, 20);
  hcc::lang::Compilation comp;
  hcc::lang::load_program_text("fuzz.hcc", std::move(text), fs, {}, sources, diags, comp);
  hcc::lang::NativeDecls natives;
  natives.functions.push_back({"height", {{"x"}, {"y"}}, hcc::lang::TypeKind::kReal, ""});
  if (!diags.has_errors()) hcc::lang::check(comp, natives, diags);
  std::ostringstream sink;
  diags.print(sink);
  return 0;
}
