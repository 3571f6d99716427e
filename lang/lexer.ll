/* The HybridCC scanner: a reentrant Flex scanner producing Bison symbols with ranges.
 * Lexical errors (invalid characters, unterminated strings and comments, numbers out of
 * range) are reported here and scanning goes on, so the parser sees a usable stream. */
%{
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "lang/parse_context.h"
#include "lang/parser.h"
#include "parser.tab.hh"

using Parser = hcc::lang::yy::BisonParser;
using hcc::lang::SourcePos;
using hcc::lang::SourceRange;

#define YY_DECL Parser::symbol_type hcc_lang_lex(yyscan_t yyscanner)
#define CTX (yyextra)

namespace {

// Moves the scanner's position over the matched text and returns the token's range.
SourceRange advance(hcc::lang::ParseContext* ctx, const char* text, size_t len) {
  SourcePos b = ctx->pos;
  for (size_t i = 0; i < len; ++i) {
    if (text[i] == '\n') {
      ++ctx->pos.line;
      ctx->pos.column = 1;
    } else {
      ++ctx->pos.column;
    }
  }
  return ctx->range(b, ctx->pos);
}

Parser::symbol_type open_bracket(hcc::lang::ParseContext* ctx, char c, const SourceRange& r) {
  ctx->open_brackets.push_back({c, r});
  if (static_cast<int>(ctx->open_brackets.size()) > hcc::lang::kMaxBracketDepth) {
    ctx->diags.error(r, fmt::format("nesting too deep: more than {} levels of brackets",
                                    hcc::lang::kMaxBracketDepth));
    ctx->fatal = true;
    return Parser::make_END(r);
  }
  switch (c) {
    case '(': return Parser::make_LPAREN(r);
    case '[': return Parser::make_LBRACK(r);
    default: return Parser::make_LBRACE(r);
  }
}

Parser::symbol_type close_bracket(hcc::lang::ParseContext* ctx, char c, const SourceRange& r) {
  char open = c == ')' ? '(' : c == ']' ? '[' : '{';
  // Pop through to the matching opener so one stray bracket does not confuse the rest.
  for (size_t i = ctx->open_brackets.size(); i > 0; --i) {
    if (ctx->open_brackets[i - 1].bracket == open) {
      ctx->open_brackets.resize(i - 1);
      break;
    }
  }
  switch (c) {
    case ')': return Parser::make_RPAREN(r);
    case ']': return Parser::make_RBRACK(r);
    default: return Parser::make_RBRACE(r);
  }
}

Parser::symbol_type number(hcc::lang::ParseContext* ctx, const char* text, const SourceRange& r,
                           bool integer_syntax) {
  hcc::lang::NumberLit lit;
  errno = 0;
  if (integer_syntax) {
    char* end = nullptr;
    long long v = std::strtoll(text, &end, 10);
    if (errno == ERANGE) {
      ctx->diags.error(r, fmt::format("integer literal out of range (the largest is {})",
                                      std::numeric_limits<long long>::max()));
      v = 0;
    }
    lit.value = static_cast<double>(v);
    lit.is_integer = true;
    return Parser::make_NUMBER(lit, r);
  }
  double v = std::strtod(text, nullptr);
  if (errno == ERANGE && std::isinf(v)) {
    ctx->diags.error(r, "number out of range: larger than the largest double (about 1.8e308)");
    v = 0.0;
  } else if (errno == ERANGE && v == 0.0) {
    ctx->diags.error(r, "number out of range: too small to represent, it would become 0");
  }
  lit.value = v;
  return Parser::make_NUMBER(lit, r);
}

std::string unescape(hcc::lang::ParseContext* ctx, const char* text, size_t len,
                     const SourceRange& r) {
  std::string s;
  for (size_t i = 1; i + 1 < len; ++i) {
    char c = text[i];
    if (c != '\\') {
      s.push_back(c);
      continue;
    }
    char e = text[++i];
    switch (e) {
      case 'n': s.push_back('\n'); break;
      case 't': s.push_back('\t'); break;
      case '\\': s.push_back('\\'); break;
      case '"': s.push_back('"'); break;
      default:
        ctx->diags.error(r, fmt::format("unknown escape sequence '\\{}' in string (use \\n, "
                                        "\\t, \\\\ or \\\")", e));
    }
  }
  return s;
}

// `// hcc-allow: name, name` (the comment's whole text): silences those warnings on the
// comment's line, or on the next line when the comment is alone on its line. A comment
// that only mentions hcc-allow further on is just a comment.
void allow_comment(hcc::lang::ParseContext* ctx, const char* text, size_t len,
                   const SourceRange& r) {
  static constexpr std::string_view kTag = "hcc-allow:";
  std::string_view c(text, len);
  c.remove_prefix(2);  // the "//"
  while (!c.empty() && (c.front() == ' ' || c.front() == '\t')) c.remove_prefix(1);
  if (c.substr(0, kTag.size()) != kTag) return;
  std::string_view rest = c.substr(kTag.size());
  std::string_view before = ctx->sources.line_text(r.file, r.begin.line)
                                .substr(0, static_cast<size_t>(r.begin.column - 1));
  bool alone = before.find_first_not_of(" \t\r\f\v") == std::string_view::npos;
  int line = alone ? r.begin.line + 1 : r.begin.line;
  auto separator = [](char ch) { return ch == ' ' || ch == '\t' || ch == ','; };
  size_t i = 0;
  while (i < rest.size()) {
    while (i < rest.size() && separator(rest[i])) ++i;
    size_t b = i;
    while (i < rest.size() && !separator(rest[i])) ++i;
    if (i == b) break;
    std::string_view name = rest.substr(b, i - b);
    if (auto w = hcc::lang::warning_by_name(name)) {
      ctx->diags.allow(r.file, line, *w);
    } else {
      ctx->diags.warning(r, fmt::format("unknown warning '{}' in hcc-allow (the warnings are {})",
                                        name, hcc::lang::warning_names()));
    }
  }
}

}  // namespace
%}

%option reentrant noyywrap nounput noinput batch never-interactive nodefault 8bit warn
%option extra-type="hcc::lang::ParseContext*"
%option prefix="hcc_lang_"

%x COMMENT

DIGITS  [0-9]+
EXP     [eE][+-]?{DIGITS}
IDENT   [A-Za-z_][A-Za-z0-9_]*

%%

%{
  SourcePos comment_start_pos;
  if (CTX->fatal) return Parser::make_END(CTX->range(CTX->pos, CTX->pos));
%}

[ \t\r\f\v]+        { advance(CTX, yytext, yyleng); }
\n                  { advance(CTX, yytext, yyleng); }
"//"[^\n]*          { auto r = advance(CTX, yytext, yyleng);
                      allow_comment(CTX, yytext, static_cast<size_t>(yyleng), r); }
"/*"                { comment_start_pos = advance(CTX, yytext, yyleng).begin; BEGIN(COMMENT); }
<COMMENT>"*/"       { advance(CTX, yytext, yyleng); BEGIN(INITIAL); }
<COMMENT>[^*\n]+    { advance(CTX, yytext, yyleng); }
<COMMENT>"*"        { advance(CTX, yytext, yyleng); }
<COMMENT>\n         { advance(CTX, yytext, yyleng); }
<COMMENT><<EOF>>    {
                      SourceRange r = CTX->range(comment_start_pos,
                          {comment_start_pos.line, comment_start_pos.column + 2});
                      CTX->diags.error(r, "unterminated comment: '/*' has no matching '*/'");
                      CTX->fatal = true;
                      BEGIN(INITIAL);
                      return Parser::make_END(CTX->range(CTX->pos, CTX->pos));
                    }

"import"    { return Parser::make_IMPORT(advance(CTX, yytext, yyleng)); }
"class"     { return Parser::make_CLASS(advance(CTX, yytext, yyleng)); }
"extends"   { return Parser::make_EXTENDS(advance(CTX, yytext, yyleng)); }
"var"       { return Parser::make_VAR(advance(CTX, yytext, yyleng)); }
"discrete"  { return Parser::make_DISCRETE(advance(CTX, yytext, yyleng)); }
"real"      { return Parser::make_REAL(advance(CTX, yytext, yyleng)); }
"int"       { return Parser::make_INT(advance(CTX, yytext, yyleng)); }
"bool"      { return Parser::make_BOOL(advance(CTX, yytext, yyleng)); }
"string"    { return Parser::make_STRINGTYPE(advance(CTX, yytext, yyleng)); }
"method"    { return Parser::make_METHOD(advance(CTX, yytext, yyleng)); }
"function"  { return Parser::make_FUNCTION(advance(CTX, yytext, yyleng)); }
"if"        { return Parser::make_IF(advance(CTX, yytext, yyleng)); }
"then"      { return Parser::make_THEN(advance(CTX, yytext, yyleng)); }
"else"      { return Parser::make_ELSE(advance(CTX, yytext, yyleng)); }
"unless"    { return Parser::make_UNLESS(advance(CTX, yytext, yyleng)); }
"always"    { return Parser::make_ALWAYS(advance(CTX, yytext, yyleng)); }
"hence"     { return Parser::make_HENCE(advance(CTX, yytext, yyleng)); }
"when"      { return Parser::make_WHEN(advance(CTX, yytext, yyleng)); }
"do"        { return Parser::make_DO(advance(CTX, yytext, yyleng)); }
"every"     { return Parser::make_EVERY(advance(CTX, yytext, yyleng)); }
"watching"  { return Parser::make_WATCHING(advance(CTX, yytext, yyleng)); }
"wait"      { return Parser::make_WAIT(advance(CTX, yytext, yyleng)); }
"new"       { return Parser::make_NEW(advance(CTX, yytext, yyleng)); }
"in"        { return Parser::make_IN(advance(CTX, yytext, yyleng)); }
"forall"    { return Parser::make_FORALL(advance(CTX, yytext, yyleng)); }
"sum"       { return Parser::make_SUM(advance(CTX, yytext, yyleng)); }
"true"      { return Parser::make_TRUE(advance(CTX, yytext, yyleng)); }
"false"     { return Parser::make_FALSE(advance(CTX, yytext, yyleng)); }
"and"       { return Parser::make_ANDAND(advance(CTX, yytext, yyleng)); }
"or"        { return Parser::make_OROR(advance(CTX, yytext, yyleng)); }
"not"       { return Parser::make_BANG(advance(CTX, yytext, yyleng)); }

{IDENT}     { auto r = advance(CTX, yytext, yyleng);
              return Parser::make_IDENT(std::string(yytext, static_cast<size_t>(yyleng)), r); }

{DIGITS}"."{DIGITS}{EXP}? |
{DIGITS}{EXP}       { auto r = advance(CTX, yytext, yyleng); return number(CTX, yytext, r, false); }
{DIGITS}"."/[^.]    { auto r = advance(CTX, yytext, yyleng); return number(CTX, yytext, r, false); }
{DIGITS}            { auto r = advance(CTX, yytext, yyleng); return number(CTX, yytext, r, true); }
"."{DIGITS}{EXP}?   { auto r = advance(CTX, yytext, yyleng);
                      CTX->diags.error(CTX->range(r.begin, {r.begin.line, r.begin.column + 1}),
                                       fmt::format("a number cannot start with '.': write 0{}",
                                                   yytext));
                      return number(CTX, yytext, r, false); }
{DIGITS}[A-Za-z_][A-Za-z0-9_]* {
                      auto r = advance(CTX, yytext, yyleng);
                      CTX->diags.error(r, fmt::format("malformed number '{}'", yytext));
                      return Parser::make_NUMBER(hcc::lang::NumberLit{}, r); }

\"([^"\\\n]|\\(.|\n))*\"  { auto r = advance(CTX, yytext, yyleng);
              return Parser::make_STRING(unescape(CTX, yytext, static_cast<size_t>(yyleng), r), r); }
\"([^"\\\n]|\\.)*\\?  { auto r = advance(CTX, yytext, yyleng);
              CTX->diags.error(CTX->range(r.begin, {r.begin.line, r.begin.column + 1}),
                               "unterminated string: missing closing '\"' on this line");
              return Parser::make_STRING(std::string(), r); }

"("         { return open_bracket(CTX, '(', advance(CTX, yytext, yyleng)); }
"["         { return open_bracket(CTX, '[', advance(CTX, yytext, yyleng)); }
"{"         { return open_bracket(CTX, '{', advance(CTX, yytext, yyleng)); }
")"         { return close_bracket(CTX, ')', advance(CTX, yytext, yyleng)); }
"]"         { return close_bracket(CTX, ']', advance(CTX, yytext, yyleng)); }
"}"         { return close_bracket(CTX, '}', advance(CTX, yytext, yyleng)); }
","         { return Parser::make_COMMA(advance(CTX, yytext, yyleng)); }
";"         { return Parser::make_SEMI(advance(CTX, yytext, yyleng)); }
".."        { return Parser::make_DOTDOT(advance(CTX, yytext, yyleng)); }
"."         { return Parser::make_DOT(advance(CTX, yytext, yyleng)); }
":"         { return Parser::make_COLON(advance(CTX, yytext, yyleng)); }
"?"         { return Parser::make_QUESTION(advance(CTX, yytext, yyleng)); }
"'"         { return Parser::make_PRIME(advance(CTX, yytext, yyleng)); }
"+"         { return Parser::make_PLUS(advance(CTX, yytext, yyleng)); }
"-"         { return Parser::make_MINUS(advance(CTX, yytext, yyleng)); }
"*"         { return Parser::make_STAR(advance(CTX, yytext, yyleng)); }
"/"         { return Parser::make_SLASH(advance(CTX, yytext, yyleng)); }
"^"         { return Parser::make_CARET(advance(CTX, yytext, yyleng)); }
"=="        { return Parser::make_EQEQ(advance(CTX, yytext, yyleng)); }
"="         { return Parser::make_EQ(advance(CTX, yytext, yyleng)); }
"!="        { return Parser::make_NE(advance(CTX, yytext, yyleng)); }
"<="        { return Parser::make_LE(advance(CTX, yytext, yyleng)); }
">="        { return Parser::make_GE(advance(CTX, yytext, yyleng)); }
"<"         { return Parser::make_LT(advance(CTX, yytext, yyleng)); }
">"         { return Parser::make_GT(advance(CTX, yytext, yyleng)); }
"&&"        { return Parser::make_ANDAND(advance(CTX, yytext, yyleng)); }
"||"        { return Parser::make_OROR(advance(CTX, yytext, yyleng)); }
"!"         { return Parser::make_BANG(advance(CTX, yytext, yyleng)); }
"&"         { auto r = advance(CTX, yytext, yyleng);
              CTX->diags.error(r, "unexpected '&': write '&&' or 'and' for logical and");
              return Parser::make_ANDAND(r); }
"|"         { auto r = advance(CTX, yytext, yyleng);
              CTX->diags.error(r, "unexpected '|': write '||' or 'or' for logical or");
              return Parser::make_OROR(r); }

[\xC0-\xF7][\x80-\xBF]* {
              auto r = advance(CTX, yytext, yyleng);
              CTX->diags.error(CTX->range(r.begin, {r.begin.line, r.begin.column + 1}),
                  "invalid character: non-ASCII text is allowed only in comments and strings");
              if (CTX->diags.at_limit()) { CTX->fatal = true; return Parser::make_END(r); } }
.           { auto r = advance(CTX, yytext, yyleng);
              auto u = static_cast<unsigned char>(yytext[0]);
              CTX->diags.error(r, (u >= 0x21 && u < 0x7f)
                  ? fmt::format("invalid character '{}'", yytext[0])
                  : fmt::format("invalid character (byte 0x{:02X})", u));
              if (CTX->diags.at_limit()) { CTX->fatal = true; return Parser::make_END(r); } }

<<EOF>>     { return Parser::make_END(CTX->range(CTX->pos, CTX->pos)); }

%%

namespace hcc::lang {

void* scanner_create(ParseContext& ctx, const std::string& text, void** buffer) {
  yyscan_t s = nullptr;
  hcc_lang_lex_init_extra(&ctx, &s);
  *buffer = hcc_lang__scan_bytes(text.data(), static_cast<int>(text.size()), s);
  return s;
}

void scanner_destroy(void* scanner, void* buffer) {
  auto s = static_cast<yyscan_t>(scanner);
  hcc_lang__delete_buffer(static_cast<YY_BUFFER_STATE>(buffer), s);
  hcc_lang_lex_destroy(s);
}

}  // namespace hcc::lang

namespace {

// Records what the hints of a syntax error need (ParseContext::statement_word, runs).
void note_token(hcc::lang::ParseContext& ctx, const Parser::symbol_type& t) {
  using K = Parser::symbol_kind;
  const auto k = t.kind();
  const int size = static_cast<int>(ctx.open_brackets.size());
  const bool opener = k == K::S_LPAREN || k == K::S_LBRACK || k == K::S_LBRACE;
  const bool closer = k == K::S_RPAREN || k == K::S_RBRACK || k == K::S_RBRACE;
  const int depth = opener ? size - 1 : size;

  auto& word = ctx.statement_word;
  if (word && word->last_chance) word.reset();
  if (word && !word->seen_next) {
    word->seen_next = true;
    word->next_paren = k == K::S_LPAREN;
    word->next_continues =
        k == K::S_EQ || k == K::S_EQEQ || k == K::S_NE || k == K::S_LT || k == K::S_LE ||
        k == K::S_GT || k == K::S_GE || k == K::S_PLUS || k == K::S_MINUS || k == K::S_STAR ||
        k == K::S_SLASH || k == K::S_CARET || k == K::S_ANDAND || k == K::S_OROR ||
        k == K::S_QUESTION || k == K::S_COLON || k == K::S_DOT || k == K::S_LBRACK ||
        k == K::S_PRIME || k == K::S_COMMA || k == K::S_SEMI || k == K::S_RPAREN ||
        k == K::S_RBRACK || k == K::S_RBRACE || k == K::S_DOTDOT || k == K::S_YYEOF;
  }
  if (word && depth <= word->depth &&
      (k == K::S_SEMI || k == K::S_COMMA || k == K::S_LBRACE || k == K::S_RBRACE)) {
    word->last_chance = true;
  }
  if (k == K::S_IDENT && ctx.at_statement_start) {
    word = hcc::lang::ParseContext::Word{};
    word->text = t.value.as<std::string>();
    word->range = t.location;
    word->depth = depth;
  }
  ctx.at_statement_start = k == K::S_SEMI || k == K::S_COMMA || k == K::S_LBRACE ||
                           k == K::S_RBRACE || k == K::S_THEN || k == K::S_ELSE ||
                           k == K::S_DO || k == K::S_ALWAYS || k == K::S_HENCE || k == K::S_IN;

  auto& runs = ctx.runs;
  if (opener || closer) {
    runs.resize(static_cast<size_t>(size) + 1);
    if (opener) runs.back() = hcc::lang::ParseContext::Run{t.location.end, {}, {}, {}, {}};
    return;
  }
  runs.resize(static_cast<size_t>(size) + 1);
  auto& run = runs.back();
  switch (k) {
    case K::S_IDENT:
    case K::S_NUMBER:
    case K::S_STRING:
    case K::S_TRUE:
    case K::S_FALSE:
    case K::S_SUM:
    case K::S_PLUS:
    case K::S_MINUS:
    case K::S_STAR:
    case K::S_SLASH:
    case K::S_CARET:
    case K::S_PRIME:
    case K::S_DOT:
      break;  // an operand goes on
    case K::S_LT:
    case K::S_LE:
    case K::S_GT:
    case K::S_GE:
      run.previous_comparison = run.comparison;
      run.previous_comparison_left = run.comparison_left;
      run.comparison = t.location;
      run.comparison_left = run.start;
      break;
    default:
      run = hcc::lang::ParseContext::Run{t.location.end, {}, {}, {}, {}};
  }
}

}  // namespace

Parser::symbol_type hcc_lang_next_token(hcc::lang::ParseContext& ctx, size_t parser_stack_size) {
  if (!ctx.fatal && parser_stack_size > hcc::lang::kMaxParserStack) {
    // So many constructs are open at once that the tree would exceed kMaxTreeDepth.
    ctx.diags.error(ctx.range(ctx.pos, ctx.pos), hcc::lang::nesting_too_deep_message());
    ctx.fatal = true;
    ctx.depth_reported = true;
  }
  if (ctx.fatal) return Parser::make_END(ctx.range(ctx.pos, ctx.pos));
  Parser::symbol_type t = hcc_lang_lex(static_cast<yyscan_t>(ctx.scanner));
  note_token(ctx, t);
  return t;
}
