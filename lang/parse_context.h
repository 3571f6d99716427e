// State shared by the generated scanner and parser of one file (internal to lang/).
#pragma once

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

  ParseContext(const SourceManager& s, Diagnostics& d, int f) : sources(s), diags(d), file(f) {
    program.file = f;
  }
  SourceRange range(SourcePos b, SourcePos e) const { return {file, b, e}; }
};

}  // namespace hcc::lang
