#include "cli/check_command.h"

#include <fmt/format.h>

#include <cstdlib>
#include <ostream>

#include "cli/exit_codes.h"
#include "lang/ast_dump.h"
#include "lang/checker.h"
#include "lang/loader.h"
#include "runtime/native_registry.h"
#include "stdlib/register.h"

#ifndef HCC_LIBRARY_DIR
#define HCC_LIBRARY_DIR ""
#endif

namespace hcc::cli {

std::vector<std::string> import_search_path(const std::vector<std::string>& include_dirs) {
  std::vector<std::string> path = include_dirs;
  if (const char* env = std::getenv("HCC_PATH")) {
    std::string s(env);
    size_t start = 0;
    while (start <= s.size()) {
      size_t end = s.find(':', start);
      if (end == std::string::npos) end = s.size();
      if (end > start) path.push_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  if (std::string(HCC_LIBRARY_DIR).size() > 0) path.emplace_back(HCC_LIBRARY_DIR);
  return path;
}

int run_check(const CheckOptions& options, std::ostream& out, std::ostream& err) {
  runtime::NativeRegistry registry;
  stdlib::register_all(registry);
  lang::NativeDecls natives = registry.declarations();
  lang::DiskFileSource disk;
  lang::LoadOptions load;
  load.search_path = import_search_path(options.include_dirs);

  int exit_code = kExitOk;
  for (const auto& file : options.files) {
    lang::SourceManager sources;
    lang::Diagnostics diags(sources, options.max_errors);
    lang::Compilation comp;
    if (!lang::load_program(file, disk, load, sources, diags, comp)) {
      err << fmt::format("hcc: error: cannot read '{}': no such file or not a regular file\n",
                         file);
      if (exit_code == kExitOk) exit_code = kExitUsage;
      continue;
    }
    if (!diags.has_errors()) lang::check(comp, natives, diags);
    diags.print(err);
    if (options.dump_ast && !comp.programs.empty()) out << lang::dump(comp.programs.back());
    if (diags.has_errors()) {
      err << fmt::format("{}: {} error{}\n", file, diags.error_count(),
                         diags.error_count() == 1 ? "" : "s");
      exit_code = kExitModelError;
    } else if (!options.quiet) {
      out << fmt::format("{}: ok\n", file);
    }
  }
  return exit_code;
}

}  // namespace hcc::cli
