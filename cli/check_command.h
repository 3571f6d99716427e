// `hcc check FILE...`: load, parse and check models; print diagnostics; optionally dump
// the AST. Shared by `run` (which checks before it runs).
#pragma once

#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

#include "lang/checker.h"
#include "lang/diagnostics.h"
#include "lang/loader.h"
#include "runtime/native_registry.h"

namespace hcc::cli {

/// The most --max-errors allows: beyond it a report is too long to read anyway, and the
/// diagnostics of a large broken file stay bounded in memory.
inline constexpr int kMaxErrorsLimit = 100000;
/// The model file name that means standard input (`hcc check -`, `hcc run -`), and what
/// diagnostics call it.
inline constexpr std::string_view kStdinFile = "-";
inline constexpr std::string_view kStdinName = "<stdin>";
/// `<stdin>` for "-", else the file name.
std::string model_display_name(const std::string& file);

struct CheckOptions {
  std::vector<std::string> files;
  std::vector<std::string> include_dirs;
  int max_errors = 20;
  bool dump_ast = false;
  bool quiet = false;                 // no "ok" line per file
  std::vector<std::string> warnings;  // -W values: "no-<name>" silences a warning
};

/// The directories searched for imports: -I folders, then $HCC_PATH, then the library
/// folder this hcc was built from (so `import "rovers/marsokhod.hcc"` works anywhere).
std::vector<std::string> import_search_path(const std::vector<std::string>& include_dirs);

/// One model file loaded and checked, with what later stages (instantiation, diagnostics of
/// run errors) need kept alive: the natives, the sources and the syntax trees.
struct CheckedProgram {
  runtime::NativeRegistry registry;
  lang::NativeDecls natives;
  lang::SourceManager sources;
  lang::Diagnostics diags;
  lang::Compilation comp;
  lang::CheckResult checked;

  explicit CheckedProgram(int max_errors);
  /// Applies `-W` values (`no-<name>`); false (after saying why on `err`) for an unknown one.
  bool set_warnings(const std::vector<std::string>& values, std::ostream& err);
  /// Loads and checks `file` ("-": standard input); false (after saying so on `err`) if
  /// it cannot be read.
  bool load(const std::string& file, const std::vector<std::string>& include_dirs,
            std::ostream& err);
  /// Prints the diagnostics, and a count line when there are errors; true if there are.
  bool print_diagnostics(const std::string& file, std::ostream& err) const;
};

/// Returns the exit code: 0 all valid, 65 a model error, 64 an unreadable file.
int run_check(const CheckOptions& options, std::ostream& out, std::ostream& err);

}  // namespace hcc::cli
