// Parsing one file of HybridCC text into a Program.
//
// A Flex scanner and a Bison LALR(1) parser (lalr1.cc, locations, LAC, custom error
// messages) build the AST; grammar actions only build nodes. Syntax errors go to
// Diagnostics with their location and the parser recovers at `;` and `}` so one run
// reports several. Nesting is capped (kMaxBracketDepth, kMaxTreeDepth, and
// kMaxParserStack while tokens are read) so that hostile input (thousands of brackets, a
// million prefix operators) gets a diagnostic instead of a stack overflow in a later
// recursive pass.
#pragma once

#include <cstddef>
#include <string>

#include "lang/ast.h"
#include "lang/diagnostics.h"

namespace hcc::lang {

/// Brackets `( [ {` open at once: the scanner keeps a stack of them for its messages.
inline constexpr int kMaxBracketDepth = 256;
/// Height of an expression or agent tree: every pass over the tree (checker, dump,
/// instantiation, evaluation) recurses once per level, and 1000 levels stay far inside an
/// 8 MiB thread stack while no hand-written model comes near them.
inline constexpr int kMaxTreeDepth = 1000;
/// Symbols on the parser's stack at once. Each level of tree nesting pushes at most 8 of
/// them (`sum ( i in a .. b ,` is 8, `forall i in a .. b do` 7) and brackets, capped above,
/// add at most 7 each (`method m ( p ) { stmts`), about 1800, so a stack this high means a
/// tree deeper than kMaxTreeDepth: the parse stops with the same message before it builds
/// the tree (1,000,000 unary `-` in a row are refused at the 10,000th).
inline constexpr size_t kMaxParserStack = 10 * kMaxTreeDepth;

/// "nesting too deep: more than 1000 levels ...": the one message for both depth limits.
std::string nesting_too_deep_message();

/// Parses the text of `file` (already in `sources`). Never throws on bad input.
Program parse(const SourceManager& sources, int file, Diagnostics& diags);

}  // namespace hcc::lang
