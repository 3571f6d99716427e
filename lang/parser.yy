/* The HybridCC grammar (Bison, LALR(1), C++ skeleton).
 *
 * Actions only build AST nodes (through lang/ast_builder.h). `,` binds loosest: every
 * combinator takes one agent, so `wait 1 do A, wait 5 do B` is two agents in parallel.
 * Precedence declarations resolve the dangling else (to the nearest if) and operator
 * precedence; the grammar has no other conflicts (CMake passes -Werror=conflicts-sr/rr).
 * docs/language.md has the grammar summary in prose. */
%require "3.8"
%language "c++"
%skeleton "lalr1.cc"
%defines "parser.tab.hh"
%output "parser.tab.cc"
%define api.namespace {hcc::lang::yy}
%define api.parser.class {BisonParser}
%define api.token.constructor
%define api.value.type variant
%define api.value.automove
%define api.location.type {hcc::lang::SourceRange}
%define parse.assert
%define parse.error custom
%define parse.lac full
%locations
%param {hcc::lang::ParseContext& ctx}

%code requires {
#include <string>
#include <vector>
#include "lang/ast.h"
#include "lang/parse_context.h"
namespace hcc::lang { struct ParseContext; }
}

%code {
#include <fmt/format.h>

#include "lang/ast_builder.h"
hcc::lang::yy::BisonParser::symbol_type hcc_lang_next_token(hcc::lang::ParseContext& ctx,
                                                            size_t parser_stack_size);
namespace hcc::lang::yy {
inline BisonParser::symbol_type yylex_with_stack(hcc::lang::ParseContext& ctx, size_t n) {
  return hcc_lang_next_token(ctx, n);
}
}  // namespace hcc::lang::yy
// The skeleton fetches each token with `yylex(ctx)` inside BisonParser::parse(), where its
// stack `yystack_` is in scope: passing the stack's size lets the scanner stop a parse
// whose unfinished constructs (`- - - ...`, `always always ...`, `a ^ a ^ ...`) pile up
// past kMaxParserStack *before* any tree is built (Bison's C++ stack has no limit).
#define yylex(c) yylex_with_stack(c, yystack_.size())
using namespace hcc::lang;
using namespace hcc::lang::build;

// A range covering the first and last symbols of a rule, in the same file.
#define YYLLOC_DEFAULT(Current, Rhs, N)                      \
  do {                                                       \
    if (N) {                                                 \
      (Current).file = YYRHSLOC(Rhs, 1).file;                \
      (Current).begin = YYRHSLOC(Rhs, 1).begin;              \
      (Current).end = YYRHSLOC(Rhs, N).end;                  \
    } else {                                                 \
      (Current).file = YYRHSLOC(Rhs, 0).file;                \
      (Current).begin = (Current).end = YYRHSLOC(Rhs, 0).end; \
    }                                                        \
  } while (false)
}

%token END 0 "end of file"
%token <std::string> IDENT "identifier"
%token <hcc::lang::NumberLit> NUMBER "number"
%token <std::string> STRING "string literal"
%token IMPORT "import" CLASS "class" EXTENDS "extends" VAR "var" DISCRETE "discrete"
%token REAL "real" INT "int" BOOL "bool" STRINGTYPE "string"
%token METHOD "method" FUNCTION "function"
%token IF "if" THEN "then" ELSE "else" UNLESS "unless" ALWAYS "always" HENCE "hence"
%token WHEN "when" DO "do" EVERY "every" WATCHING "watching" WAIT "wait" NEW "new" IN "in"
%token FORALL "forall" SUM "sum" TRUE "true" FALSE "false"
%token LPAREN "(" RPAREN ")" LBRACE "{" RBRACE "}" LBRACK "[" RBRACK "]"
%token COMMA "," SEMI ";" DOT "." DOTDOT ".." COLON ":" QUESTION "?" PRIME "'"
%token PLUS "+" MINUS "-" STAR "*" SLASH "/" CARET "^"
%token EQ "=" EQEQ "==" NE "!=" LT "<" LE "<=" GT ">" GE ">="
%token ANDAND "&&" OROR "||" BANG "!"

%nterm <std::vector<hcc::lang::NodePtr>> body stmts agents opt_tail
%nterm <hcc::lang::NodePtr> decl agent var_decl object_decl class_decl
%nterm <hcc::lang::ExprPtr> expr postfix primary dims_opt init_opt
%nterm <std::vector<hcc::lang::Param>> params_opt params param_list
%nterm <hcc::lang::Param> param
%nterm <hcc::lang::TypeName> type scalar_type
%nterm <std::vector<hcc::lang::Argument>> args args_opt arg_list
%nterm <std::vector<hcc::lang::Declarator>> declarators object_declarators var_declarators
%nterm <hcc::lang::Declarator> declarator object_declarator var_declarator
%nterm <hcc::lang::NodePtr> extends_opt

%precedence THEN
%precedence ELSE
%right QUESTION COLON
%left OROR
%left ANDAND
%precedence BANG
%nonassoc EQ EQEQ NE
%nonassoc LT LE GT GE
%left PLUS MINUS
%left STAR SLASH
%precedence UNARY
%right CARET

%start program

%%

program:
  body { ctx.program.items = $1; }
;

/* A body: declarations (each ending in `;` or `}`) and agents; agents are separated by
 * `,`, and a run of agents ends with `;` or with the end of the body. */
body:
  stmts opt_tail { $$ = $1; for (auto& n : $2) $$.push_back(std::move(n)); }
;

stmts:
  %empty           { }
| stmts decl       { $$ = $1; $$.push_back($2); }
| stmts agents ";" { $$ = $1; for (auto& n : $2) $$.push_back(std::move(n)); }
| stmts ";"        { $$ = $1; }
| stmts error ";"  { $$ = $1; }
;

opt_tail:
  %empty      { }
| agents      { $$ = $1; }
| agents ","  { $$ = $1; }
;

agents:
  agent            { $$.push_back($1); }
| agents "," agent { $$ = $1; $$.push_back($3); }
;

/* ---------------------------------------------------------------- declarations */

decl:
  "import" STRING ";"  { $$ = import_decl(@$, $2, @2); }
| class_decl           { $$ = $1; }
| var_decl ";"         { $$ = $1; }
| object_decl ";"      { $$ = $1; }
| "method" IDENT "(" params ")" "{" body "}"
                       { $$ = method_decl(@$, $2, @2, $4, block(span(@6, @8), $7)); }
| "function" IDENT "(" params ")" "=" expr ";"
                       { $$ = function_decl(@$, $2, @2, $4, $7); }
;

class_decl:
  "class" IDENT params_opt extends_opt "{" body "}"
      { $$ = class_decl(@$, $2, @2, $3, $4, block(span(@5, @7), $6)); }
;

extends_opt:
  %empty                  { $$ = nullptr; }
| "extends" IDENT args_opt { $$ = extends_clause(@2, $2, $3); }
;

params_opt:
  %empty        { }
| "(" params ")" { $$ = $2; }
;

params:
  %empty     { }
| param_list { $$ = $1; }
;

param_list:
  param                { $$.push_back($1); }
| param_list "," param { $$ = $1; $$.push_back($3); }
;

param:
  IDENT                  { $$ = param(@1, $1, TypeName{}, nullptr); }
| IDENT ":" type         { $$ = param(@1, $1, $3, nullptr); }
| IDENT "=" expr         { $$ = param(@1, $1, TypeName{}, $3); }
| IDENT ":" type "=" expr { $$ = param(@1, $1, $3, $5); }
;

type:
  scalar_type  { $$ = $1; }
| STRINGTYPE   { $$ = TypeName{BaseType::kString, "", @1}; }
| IDENT        { $$ = TypeName{BaseType::kClass, $1, @1}; }
;

scalar_type:
  "real" { $$ = TypeName{BaseType::kReal, "", @1}; }
| "int"  { $$ = TypeName{BaseType::kInt, "", @1}; }
| "bool" { $$ = TypeName{BaseType::kBool, "", @1}; }
;

var_decl:
  "var" var_declarators              { $$ = var_decl(@$, false, TypeName{}, $2); }
| "var" scalar_type var_declarators  { $$ = var_decl(@$, false, $2, $3); }
| "discrete" var_declarators         { $$ = var_decl(@$, true, TypeName{}, $2); }
| "discrete" scalar_type var_declarators { $$ = var_decl(@$, true, $2, $3); }
;

declarators:
  declarator                 { $$.push_back($1); }
| declarators "," declarator { $$ = $1; $$.push_back($3); }
;

/* `var` and `discrete` declarators may give a guess instead of an initial value (the
   checker accepts it for a real `var` only; docs/language.md); `new`'s may not. */
var_declarators:
  var_declarator                     { $$.push_back($1); }
| var_declarators "," var_declarator { $$ = $1; $$.push_back($3); }
;

declarator:
  IDENT dims_opt init_opt { $$ = declarator(@1, $1, $2, $3); }
;

var_declarator:
  declarator { $$ = $1; }
  /* `guess` is a contextual word: after a declared name no identifier can follow, so
     `var y guess -1` breaks no model that names something `guess`. */
| IDENT dims_opt IDENT {
    // Checked before the expression, so that a missing ';' (`var x` then `x = 1`) is
    // reported at the second name.
    if ($3 != "guess") {
      ctx.diags.error(@3, "unexpected identifier; expected '[', ',', ';' or '=' (or 'guess' "
                          "and a start value)");
      YYERROR;
    }
  } expr {
    $$ = declarator(@1, $1, $2, $5);
    $$.guess = true;
  }
;

dims_opt:
  %empty       { $$ = nullptr; }
| "[" expr "]" { $$ = $2; }
;

init_opt:
  %empty   { $$ = nullptr; }
| "=" expr { $$ = $2; }
;

object_decl:
  IDENT object_declarators { $$ = object_decl(@$, $1, @1, $2); }
;

object_declarators:
  object_declarator                        { $$.push_back($1); }
| object_declarators "," object_declarator { $$ = $1; $$.push_back($3); }
;

object_declarator:
  IDENT dims_opt args_opt { $$ = object_declarator(@1, $1, $2, $3); }
;

args_opt:
  %empty       { }
| "(" args ")" { $$ = $2; }
;

args:
  %empty   { }
| arg_list { $$ = $1; }
;

/* Named arguments (`h0 = 1.0`) are parsed as equations and recognised by the builder, so
 * the grammar needs no second form; `(x = 1)` in parentheses stays an equation. */
arg_list:
  expr              { $$.push_back(argument($1)); }
| arg_list "," expr { $$ = $1; $$.push_back(argument($3)); }
;

/* ---------------------------------------------------------------- agents */

agent:
  expr                               { $$ = tell(ctx, $1); }
| "{" body "}"                       { $$ = block(@$, $2); }
| "if" expr "then" agent %prec THEN  { $$ = combinator(ctx, NodeKind::kIf, @$, $2, $4); }
| "if" expr "then" agent "else" agent
                                     { $$ = if_else(ctx, @$, $2, $4, $6); }
| "unless" expr "then" agent         { $$ = combinator(ctx, NodeKind::kUnless, @$, $2, $4); }
| "always" agent                     { $$ = combinator(ctx, NodeKind::kAlways, @$, nullptr, $2); }
| "hence" agent                      { $$ = combinator(ctx, NodeKind::kHence, @$, nullptr, $2); }
| "when" expr "do" agent             { $$ = combinator(ctx, NodeKind::kWhen, @$, $2, $4); }
| "every" expr "do" agent            { $$ = combinator(ctx, NodeKind::kEvery, @$, $2, $4); }
| "do" agent "watching" expr         { $$ = combinator(ctx, NodeKind::kWatching, @$, $4, $2); }
| "wait" expr "do" agent             { $$ = combinator(ctx, NodeKind::kWait, @$, $2, $4); }
| "new" declarators "in" agent       { $$ = new_agent(ctx, @$, TypeName{}, $2, $4); }
| "new" scalar_type declarators "in" agent
                                     { $$ = new_agent(ctx, @$, $2, $3, $5); }
| "forall" IDENT "in" expr ".." expr "do" agent
                                     { $$ = forall(ctx, @$, $2, @2, $4, $6, $8); }
;

/* ---------------------------------------------------------------- expressions */

expr:
  postfix                   { $$ = $1; }
| expr "?" expr ":" expr    { $$ = conditional(ctx, @$, $1, $3, $5); }
| expr "||" expr            { $$ = binary(ctx, @$, BinaryOp::kOr, $1, $3); }
| expr "&&" expr            { $$ = binary(ctx, @$, BinaryOp::kAnd, $1, $3); }
| "!" expr                  { $$ = unary(ctx, @$, UnaryOp::kNot, $2); }
| expr "=" expr             { $$ = binary(ctx, @$, BinaryOp::kEq, $1, $3); }
| expr "==" expr            { $$ = binary(ctx, @$, BinaryOp::kEq, $1, $3); $$->double_equals = true; }
| expr "!=" expr            { $$ = binary(ctx, @$, BinaryOp::kNe, $1, $3); }
| expr "<" expr             { $$ = binary(ctx, @$, BinaryOp::kLt, $1, $3); }
| expr "<=" expr            { $$ = binary(ctx, @$, BinaryOp::kLe, $1, $3); }
| expr ">" expr             { $$ = binary(ctx, @$, BinaryOp::kGt, $1, $3); }
| expr ">=" expr            { $$ = binary(ctx, @$, BinaryOp::kGe, $1, $3); }
| expr "+" expr             { $$ = binary(ctx, @$, BinaryOp::kAdd, $1, $3); }
| expr "-" expr             { $$ = binary(ctx, @$, BinaryOp::kSub, $1, $3); }
| expr "*" expr             { $$ = binary(ctx, @$, BinaryOp::kMul, $1, $3); }
| expr "/" expr             { $$ = binary(ctx, @$, BinaryOp::kDiv, $1, $3); }
| expr "^" expr             { $$ = binary(ctx, @$, BinaryOp::kPow, $1, $3); }
| "-" expr %prec UNARY      { $$ = unary(ctx, @$, UnaryOp::kNeg, $2); }
| "+" expr %prec UNARY      { $$ = unary(ctx, @$, UnaryOp::kPlus, $2); }
;

postfix:
  primary                  { $$ = $1; }
| postfix "." IDENT        { $$ = member(ctx, @$, $1, $3, @3); }
| postfix "[" expr "]"     { $$ = index_expr(ctx, @$, $1, $3); }
| postfix "(" args ")"     { $$ = call(ctx, @$, $1, $3); }
| postfix "'"              { $$ = derivative(ctx, @$, $1); }
;

primary:
  NUMBER         { $$ = number(@1, $1); }
| STRING         { $$ = string_lit(@1, $1); }
| "true"         { $$ = boolean(@1, true); }
| "false"        { $$ = boolean(@1, false); }
| IDENT          { $$ = name(@1, $1); }
| "(" expr ")"   { $$ = $2; $$->parenthesized = true; $$->range = @$; }
| "sum" "(" IDENT "in" expr ".." expr "," expr ")"
                 { $$ = sum(ctx, @$, $3, @3, $5, $7, $9); }
;

%%

namespace hcc::lang::yy {

void BisonParser::error(const location_type& loc, const std::string& msg) {
  ctx.diags.error(loc, msg);
}

void BisonParser::report_syntax_error(const context& yyctx) const {
  if (ctx.fatal) return;  // the scanner already said why it stopped
  symbol_kind_type expected[symbol_kind::YYNTOKENS];
  int n = yyctx.expected_tokens(expected, symbol_kind::YYNTOKENS);
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) {
    if (expected[i] == symbol_kind::S_YYerror) continue;
    names.push_back(build::token_display(symbol_name(expected[i])));
  }
  auto lookahead = yyctx.token();
  std::string got = build::token_display(symbol_name(lookahead));
  std::string message = build::syntax_message(ctx, got, lookahead == symbol_kind::S_YYEOF, names);
  std::string ident;
  if (lookahead == symbol_kind::S_IDENT) ident = yyctx.lookahead().value.as<std::string>();
  bool comparison = lookahead == symbol_kind::S_LT || lookahead == symbol_kind::S_LE ||
                    lookahead == symbol_kind::S_GT || lookahead == symbol_kind::S_GE;
  if (auto hint = build::syntax_hint(ctx, lookahead == symbol_kind::S_IDENT ? &ident : nullptr,
                                     yyctx.location(), comparison,
                                     lookahead == symbol_kind::S_THEN ||
                                         lookahead == symbol_kind::S_DO,
                                     names)) {
    // The hint replaces the message; the parser's own view stays as a note where it
    // stopped, in case the guess is wrong.
    auto* d = ctx.diags.error(hint->range, hint->message);
    if (hint->range.begin.line != yyctx.location().begin.line ||
        hint->range.begin.column != yyctx.location().begin.column) {
      Diagnostics::note(d, yyctx.location(), message);
    }
    return;
  }
  ctx.diags.error(yyctx.location(), message);
}

}  // namespace hcc::lang::yy
