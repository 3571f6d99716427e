// Parsing one file of HybridCC text into a Program.
//
// A Flex scanner and a Bison LALR(1) parser (lalr1.cc, locations, LAC, custom error
// messages) build the AST; grammar actions only build nodes. Syntax errors go to
// Diagnostics with their location and the parser recovers at `;` and `}` so one run
// reports several. Nesting is capped (kMaxBracketDepth, kMaxTreeDepth) so that hostile
// input (thousands of brackets) gets a diagnostic instead of a stack overflow in a
// later recursive pass.
#pragma once

#include "lang/ast.h"
#include "lang/diagnostics.h"

namespace hcc::lang {

inline constexpr int kMaxBracketDepth = 256;
inline constexpr int kMaxTreeDepth = 1000;

/// Parses the text of `file` (already in `sources`). Never throws on bad input.
Program parse(const SourceManager& sources, int file, Diagnostics& diags);

}  // namespace hcc::lang
