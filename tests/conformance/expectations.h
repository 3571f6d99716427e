// Inline expectations of a conformance case (a .hcc file), in the style of Wren's tests:
//
//   x = y +             // expect error: unexpected
//   // expect error line 7: unterminated comment
//   // expect error in lib.hcc line 3: duplicate class
//   // expect warning: shadows
//   // expect no warnings        (any warning not expected above is then a failure)
//   // expect: 42                (a line the program prints, in order; for `hcc run`. A
//                                  case with such lines names all it prints: another
//                                  line fails it)
//   // expect other output       (lines besides those named may be printed: informative
//                                  figures the case does not check exactly)
//   // expect runtime error: Zeno  (exit 70 and this text on stderr; the located
//                                  diagnostics of the run error need no other expectation)
//   // expect exit: 64
//   // args: run --until 10      (the hcc subcommand and options; default: check)
#pragma once

#include <string>
#include <vector>

namespace hcc::conformance {

struct ExpectedDiagnostic {
  std::string severity;  // "error" or "warning"
  std::string file;      // base name; empty means the case file itself
  int line = 0;
  std::string text;  // a substring of the message (may be empty)
};

struct Expectations {
  std::vector<ExpectedDiagnostic> diagnostics;
  std::vector<std::string> output;          // expected stdout lines, in order
  std::vector<std::string> runtime_errors;  // substrings of stderr
  std::vector<std::string> args;            // hcc arguments before the file
  int exit_code = -1;                       // -1: derived from the other expectations
  bool no_warnings = false;                 // warnings not listed fail the case
  bool other_output = false;                // lines not named may be printed
};

Expectations parse_expectations(const std::string& text);

struct ReportedDiagnostic {
  std::string file;  // as printed
  int line = 0;
  int column = 0;
  std::string severity;
  std::string message;
};

/// The `file:line:col: severity: message` lines of hcc's stderr.
std::vector<ReportedDiagnostic> parse_diagnostics(const std::string& stderr_text);

/// Compares a run with its expectations; returns the problems (empty when it passes).
/// With `any_order` the expected output lines may come in any order (each once): a run with
/// its agents permuted (--agent-order) prints what one instant prints in another order.
std::vector<std::string> compare(const Expectations& want, const std::string& case_file,
                                 int exit_code, const std::string& out, const std::string& err,
                                 bool any_order = false);

}  // namespace hcc::conformance
