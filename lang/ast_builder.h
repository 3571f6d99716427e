// Node construction for the grammar actions (internal to lang/).
//
// Keeping construction here leaves parser.yy a readable grammar. Each builder computes the
// new node's depth; past kMaxTreeDepth it reports once and marks the parse fatal, so
// later passes never see a tree deep enough to overflow the stack.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lang/ast.h"
#include "lang/parse_context.h"

namespace hcc::lang::build {

SourceRange span(const SourceRange& a, const SourceRange& b);

NodePtr import_decl(SourceRange r, std::string path, SourceRange path_range);
NodePtr class_decl(SourceRange r, std::string name, SourceRange name_range,
                   std::vector<Param> params, NodePtr extends, NodePtr body);
NodePtr extends_clause(SourceRange name_range, std::string name, std::vector<Argument> args);
NodePtr method_decl(SourceRange r, std::string name, SourceRange name_range,
                    std::vector<Param> params, NodePtr body);
NodePtr function_decl(SourceRange r, std::string name, SourceRange name_range,
                      std::vector<Param> params, ExprPtr value);
Param param(SourceRange r, std::string name, TypeName type, ExprPtr default_value);
NodePtr var_decl(SourceRange r, bool discrete, TypeName type, std::vector<Declarator> decls);
Declarator declarator(SourceRange r, std::string name, ExprPtr dims, ExprPtr init);
NodePtr object_decl(SourceRange r, std::string class_name, SourceRange class_range,
                    std::vector<Declarator> decls);
Declarator object_declarator(SourceRange r, std::string name, ExprPtr dims,
                             std::vector<Argument> args);
Argument argument(ExprPtr e);

NodePtr tell(ParseContext& ctx, ExprPtr e);
NodePtr block(SourceRange r, std::vector<NodePtr> items);
NodePtr combinator(ParseContext& ctx, NodeKind kind, SourceRange r, ExprPtr e, NodePtr body);
NodePtr if_else(ParseContext& ctx, SourceRange r, ExprPtr cond, NodePtr then_body,
                NodePtr else_body);
NodePtr new_agent(ParseContext& ctx, SourceRange r, TypeName type, std::vector<Declarator> decls,
                  NodePtr body);
NodePtr forall(ParseContext& ctx, SourceRange r, std::string index, SourceRange index_range,
               ExprPtr lo, ExprPtr hi, NodePtr body);

ExprPtr number(SourceRange r, NumberLit lit);
ExprPtr string_lit(SourceRange r, std::string s);
ExprPtr boolean(SourceRange r, bool b);
ExprPtr name(SourceRange r, std::string n);
ExprPtr conditional(ParseContext& ctx, SourceRange r, ExprPtr c, ExprPtr a, ExprPtr b);
ExprPtr binary(ParseContext& ctx, SourceRange r, BinaryOp op, ExprPtr a, ExprPtr b);
ExprPtr unary(ParseContext& ctx, SourceRange r, UnaryOp op, ExprPtr a);
ExprPtr member(ParseContext& ctx, SourceRange r, ExprPtr a, std::string n, SourceRange nr);
ExprPtr index_expr(ParseContext& ctx, SourceRange r, ExprPtr a, ExprPtr i);
ExprPtr call(ParseContext& ctx, SourceRange r, ExprPtr callee, std::vector<Argument> args);
ExprPtr derivative(ParseContext& ctx, SourceRange r, ExprPtr a);
ExprPtr sum(ParseContext& ctx, SourceRange r, std::string index, SourceRange index_range,
            ExprPtr lo, ExprPtr hi, ExprPtr body);

/// How a Bison token name reads in a message: `identifier`, or a quoted keyword `'do'`.
std::string token_display(const std::string& bison_name);
/// A more specific syntax error where the scanner's history shows a known slip: a
/// misspelt keyword (`alwyas x' = 1`, `do A wathcing c`) or a chained comparison
/// (`0 < x < 1`). `ident` is the lookahead's text when it is an identifier.
struct SyntaxHint {
  SourceRange range;
  std::string message;
};
std::optional<SyntaxHint> syntax_hint(const ParseContext& ctx, const std::string* ident,
                                      SourceRange where, bool comparison, bool at_then_or_do,
                                      const std::vector<std::string>& expected);
/// The text of a syntax error, with a hint about the innermost unclosed bracket.
std::string syntax_message(const ParseContext& ctx, const std::string& got, bool at_end,
                           const std::vector<std::string>& expected);

}  // namespace hcc::lang::build
