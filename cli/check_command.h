// `hcc check FILE...`: load, parse and check models; print diagnostics; optionally dump
// the AST. Shared by `run` (which checks before it runs).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace hcc::cli {

struct CheckOptions {
  std::vector<std::string> files;
  std::vector<std::string> include_dirs;
  int max_errors = 20;
  bool dump_ast = false;
  bool quiet = false;  // no "ok" line per file
};

/// The directories searched for imports: -I folders, then $HCC_PATH, then the library
/// folder this hcc was built from (so `import "rovers/marsokhod.hcc"` works anywhere).
std::vector<std::string> import_search_path(const std::vector<std::string>& include_dirs);

/// Returns the exit code: 0 all valid, 65 a model error, 64 an unreadable file.
int run_check(const CheckOptions& options, std::ostream& out, std::ostream& err);

}  // namespace hcc::cli
