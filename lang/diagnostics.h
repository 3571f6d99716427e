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
#include <string>
#include <string_view>
#include <vector>

#include "lang/source.h"

namespace hcc::lang {

enum class Severity { kError, kWarning, kNote };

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
  static void note(Diagnostic* d, SourceRange range, std::string message);

  int error_count() const { return errors_; }
  bool has_errors() const { return errors_ > 0; }
  /// True once the cap is reached: callers may stop early.
  bool at_limit() const { return errors_ >= max_errors_; }
  const std::deque<Diagnostic>& all() const { return diags_; }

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
};

/// `text` made safe for a terminal: printable ASCII, tabs and well-formed UTF-8 stay;
/// control bytes and bytes of malformed UTF-8 become `\xNN`. With `widths`, also the
/// number of display cells each input byte takes (0 for the inner bytes of a character).
std::string terminal_safe(std::string_view text, std::vector<int>* widths = nullptr);

}  // namespace hcc::lang
