// Diagnostics: collected, capped, and printed in one grep-friendly format.
//
//   file:line:col: error: message
//     <the source line>
//     ^~~~~
//   file:line:col: note: related place
//
// Every layer reports through this one type so that the CLI prints parse errors, check
// errors and (later) run errors the same way. Errors are collected rather than thrown so
// a run reports several at once; after `max_errors` the engine stops accepting more and
// says how many were suppressed.
#pragma once

#include <deque>
#include <iosfwd>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lang/source.h"

namespace hcc::lang {

enum class Severity { kError, kWarning, kNote };

/// The named warnings (docs/language.md, section 9.6). Each can be silenced for a whole run
/// (`-Wno-<name>` on the command line) or for one line (`// hcc-allow: <name>` at the end
/// of the line, or alone on the line before it).
enum class Warning { kAskAtCreation, kResetWithoutPrev, kOverdetermined };

/// The name of a warning, as in `-Wno-<name>` and `// hcc-allow: <name>`.
const char* warning_name(Warning w);
std::optional<Warning> warning_by_name(std::string_view name);
/// Every warning name, comma-separated, for messages about an unknown one.
std::string warning_names();

struct Diagnostic {
  Severity severity = Severity::kError;
  SourceRange range;
  std::string message;
  std::vector<Diagnostic> notes;  // related places, printed right after
};

class Diagnostics {
 public:
  explicit Diagnostics(const SourceManager& sources, int max_errors = 20)
      : sources_(sources), max_errors_(max_errors) {}

  /// Reports an error; returns a handle to attach notes. Past the cap it is counted only.
  Diagnostic* error(SourceRange range, std::string message);
  Diagnostic* warning(SourceRange range, std::string message);
  /// A named warning; null (nothing reported) when it is disabled or allowed on its line.
  /// The message gets ` [-W<name>]` appended, so the reader knows what to silence.
  Diagnostic* warning(Warning w, SourceRange range, std::string message);
  /// Silences a warning everywhere (`-Wno-<name>`).
  void disable(Warning w) { disabled_.insert(w); }
  /// Silences a warning on `line` of `file` (`// hcc-allow:`).
  void allow(int file, int line, Warning w) { allowed_.insert({file, line, w}); }
  static void note(Diagnostic* d, SourceRange range, std::string message);

  int error_count() const { return errors_; }
  bool has_errors() const { return errors_ > 0; }
  /// True once the cap is reached: callers may stop early.
  bool at_limit() const { return errors_ >= max_errors_; }
  const std::deque<Diagnostic>& all() const { return diags_; }
  const SourceManager& sources() const { return sources_; }

  /// Prints every diagnostic (and a line about suppressed ones) to `out`.
  void print(std::ostream& out) const;
  /// Renders one diagnostic with source line and caret.
  std::string render(const Diagnostic& d) const;

 private:
  const SourceManager& sources_;
  int max_errors_;
  int errors_ = 0;
  int suppressed_ = 0;
  int warnings_ = 0;  // warnings kept; as many as max_errors, the rest only counted
  int suppressed_warnings_ = 0;
  std::deque<Diagnostic> diags_;  // deque: handles stay valid as more arrive
  std::set<Warning> disabled_;
  struct Allowed {
    int file;
    int line;
    Warning w;
    auto operator<=>(const Allowed&) const = default;
  };
  std::set<Allowed> allowed_;
};

/// `text` made safe for a terminal: printable ASCII, tabs and well-formed UTF-8 stay;
/// control bytes and bytes of malformed UTF-8 become `\xNN`. With `widths`, also the
/// number of display cells each input byte takes (0 for the inner bytes of a character).
std::string terminal_safe(std::string_view text, std::vector<int>* widths = nullptr);

}  // namespace hcc::lang
