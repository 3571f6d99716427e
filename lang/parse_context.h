// State shared by the generated scanner and parser of one file (internal to lang/).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lang/ast.h"
#include "lang/diagnostics.h"

namespace hcc::lang {

struct NumberLit {
  double value = 0.0;
  bool is_integer = false;
};

struct ParseContext {
  const SourceManager& sources;
  Diagnostics& diags;
  int file;
  Program program;

  void* scanner = nullptr;  // yyscan_t
  SourcePos pos;            // the scanner's position (start of the next token)

  struct Open {
    char bracket;
    SourceRange range;
  };
  std::vector<Open> open_brackets;  // for "`)` expected (to close `(` at line 3)"
  bool fatal = false;               // stop: nesting too deep or unterminated comment
  bool depth_reported = false;

  // What the scanner saw, for the hints of a syntax error (lang/ast_builder.cc,
  // syntax_hint). `depth` is the bracket depth outside the token.
  struct Word {
    std::string text;
    SourceRange range;
    int depth = 0;
    bool last_chance = false;     // a boundary followed it: an error at this token may use it
    bool seen_next = false;       // the next token has been scanned:
    bool next_continues = false;  // it continues an expression (`war = 1`, `f.x`, `g(`)
    bool next_paren = false;      // it is `(` (`wehn (x > 1) do`: a call, or a keyword?)
  };
  /// An identifier where a statement starts (`alwyas x' = 1`): a keyword misspelt?
  std::optional<Word> statement_word;
  bool at_statement_start = true;  // the last token may be followed by a statement
  /// Per bracket depth: where the current operand run began and the comparisons in it, so
  /// that `0 < x < 1` can be told apart from other errors at the second `<`.
  struct Run {
    SourcePos start;
    std::optional<SourceRange> comparison, previous_comparison;
    SourcePos comparison_left;           // where the left operand of `comparison` begins
    SourcePos previous_comparison_left;  // the same for `previous_comparison`
  };
  std::vector<Run> runs = {Run{}};

  ParseContext(const SourceManager& s, Diagnostics& d, int f) : sources(s), diags(d), file(f) {
    program.file = f;
  }
  SourceRange range(SourcePos b, SourcePos e) const { return {file, b, e}; }
};

}  // namespace hcc::lang
