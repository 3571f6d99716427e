// A readable, indented dump of the AST (`hcc check --dump-ast`), one node per line with
// its location, for debugging the parser and for tests that pin down how text parses.
#pragma once

#include <string>

#include "lang/ast.h"

namespace hcc::lang {

std::string dump(const Program& program);
std::string dump(const Expr& e);

}  // namespace hcc::lang
