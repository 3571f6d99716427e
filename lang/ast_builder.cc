#include "lang/ast_builder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <string_view>

#include "lang/checker.h"
#include "lang/parser.h"

namespace hcc::lang::build {

namespace {

int depth_of(const ExprPtr& e) { return e ? e->depth : 0; }
int depth_of(const NodePtr& n) { return n ? n->depth : 0; }

void check_depth(ParseContext& ctx, int depth, const SourceRange& r) {
  if (depth <= kMaxTreeDepth || ctx.depth_reported) return;
  ctx.depth_reported = true;
  ctx.fatal = true;
  ctx.diags.error(r, nesting_too_deep_message());
}

ExprPtr make(ExprKind k, SourceRange r) { return std::make_unique<Expr>(k, r); }

}  // namespace

ExprPtr equation_on_top(ExprPtr top);

SourceRange span(const SourceRange& a, const SourceRange& b) { return {a.file, a.begin, b.end}; }

NodePtr import_decl(SourceRange r, std::string path, SourceRange path_range) {
  auto n = std::make_unique<Node>(NodeKind::kImport, r);
  n->name = std::move(path);
  n->name_range = path_range;
  return n;
}

NodePtr class_decl(SourceRange r, std::string name, SourceRange name_range,
                   std::vector<Param> params, NodePtr extends, NodePtr body) {
  auto n = std::make_unique<Node>(NodeKind::kClass, r);
  n->name = std::move(name);
  n->name_range = name_range;
  n->params = std::move(params);
  if (extends) {
    n->base_name = std::move(extends->base_name);
    n->base_range = extends->base_range;
    n->base_args = std::move(extends->base_args);
  }
  n->block = std::move(body);
  return n;
}

NodePtr extends_clause(SourceRange name_range, std::string name, std::vector<Argument> args) {
  auto n = std::make_unique<Node>(NodeKind::kClass, name_range);
  n->base_name = std::move(name);
  n->base_range = name_range;
  n->base_args = std::move(args);
  return n;
}

NodePtr method_decl(SourceRange r, std::string name, SourceRange name_range,
                    std::vector<Param> params, NodePtr body) {
  auto n = std::make_unique<Node>(NodeKind::kMethod, r);
  n->name = std::move(name);
  n->name_range = name_range;
  n->params = std::move(params);
  n->block = std::move(body);
  return n;
}

NodePtr function_decl(SourceRange r, std::string name, SourceRange name_range,
                      std::vector<Param> params, ExprPtr value) {
  auto n = std::make_unique<Node>(NodeKind::kFunction, r);
  n->name = std::move(name);
  n->name_range = name_range;
  n->params = std::move(params);
  n->expr = std::move(value);
  return n;
}

Param param(SourceRange r, std::string name, TypeName type, ExprPtr default_value) {
  Param p;
  p.name = std::move(name);
  p.range = r;
  p.type = std::move(type);
  p.default_value = std::move(default_value);
  return p;
}

NodePtr var_decl(SourceRange r, bool discrete, TypeName type, std::vector<Declarator> decls) {
  auto n = std::make_unique<Node>(NodeKind::kVar, r);
  n->discrete = discrete;
  n->type = std::move(type);
  n->declarators = std::move(decls);
  return n;
}

Declarator declarator(SourceRange r, std::string name, ExprPtr dims, ExprPtr init) {
  Declarator d;
  d.name = std::move(name);
  d.range = r;
  d.array_size = std::move(dims);
  d.init = std::move(init);
  return d;
}

NodePtr object_decl(SourceRange r, std::string class_name, SourceRange class_range,
                    std::vector<Declarator> decls) {
  auto n = std::make_unique<Node>(NodeKind::kObject, r);
  n->name = std::move(class_name);
  n->name_range = class_range;
  n->declarators = std::move(decls);
  return n;
}

Declarator object_declarator(SourceRange r, std::string name, ExprPtr dims,
                             std::vector<Argument> args) {
  Declarator d;
  d.name = std::move(name);
  d.range = r;
  d.array_size = std::move(dims);
  d.args = std::move(args);
  return d;
}

Argument argument(ExprPtr e) {
  e = equation_on_top(std::move(e));  // `on = x > 0 && x < 1` names `on`
  Argument a;
  if (e->kind == ExprKind::kBinary && e->binary_op == BinaryOp::kEq && !e->double_equals &&
      !e->parenthesized && e->a->kind == ExprKind::kName && !e->a->parenthesized) {
    a.name = e->a->text;
    a.name_range = e->a->range;
    a.value = std::move(e->b);
    return a;
  }
  a.value = std::move(e);
  return a;
}

// In a tell the equation binds loosest: `b = p && q` means b = (p && q) and
// `x = c ? 1 : 2` means x = (c ? 1 : 2), although in conditions `=` binds tighter than
// `&&` (so `if y = 0 && v < 0` reads naturally). The grammar parses one precedence; this
// rotates an unparenthesised leading equation `(x = a) op ...` under &&, || or ?: to
// the top.
ExprPtr equation_on_top(ExprPtr top) {
  auto loose = [](const Expr& e) {
    if (e.parenthesized) return false;
    if (e.kind == ExprKind::kConditional) return true;
    return e.kind == ExprKind::kBinary &&
           (e.binary_op == BinaryOp::kAnd || e.binary_op == BinaryOp::kOr);
  };
  if (!loose(*top)) return top;
  Expr* parent = top.get();
  while (loose(*parent->a)) parent = parent->a.get();
  Expr& left = *parent->a;
  if (left.kind != ExprKind::kBinary || left.binary_op != BinaryOp::kEq || left.double_equals ||
      left.parenthesized) {
    return top;
  }
  ExprPtr eq = std::move(parent->a);
  parent->a = std::move(eq->b);
  // Ranges of the operators on the path now start at their new left operand.
  for (Expr* p = top.get(); p != nullptr && p->a; p = loose(*p) ? p->a.get() : nullptr) {
    p->range.begin = p->a->range.begin;
    if (p == parent) break;
  }
  eq->range.end = top->range.end;
  eq->depth = top->depth + 1;
  eq->b = std::move(top);
  return eq;
}

NodePtr tell(ParseContext& ctx, ExprPtr e) {
  e = equation_on_top(std::move(e));
  auto n = std::make_unique<Node>(NodeKind::kTell, e->range);
  n->depth = e->depth;
  check_depth(ctx, n->depth, n->range);
  n->expr = std::move(e);
  return n;
}

NodePtr block(SourceRange r, std::vector<NodePtr> items) {
  auto n = std::make_unique<Node>(NodeKind::kBlock, r);
  int d = 0;
  for (const auto& i : items) d = std::max(d, depth_of(i) + depth_of(i->block));
  n->depth = d + 1;
  n->items = std::move(items);
  return n;
}

NodePtr combinator(ParseContext& ctx, NodeKind kind, SourceRange r, ExprPtr e, NodePtr body) {
  auto n = std::make_unique<Node>(kind, r);
  n->depth = std::max(depth_of(e), depth_of(body)) + 1;
  check_depth(ctx, n->depth, r);
  n->expr = std::move(e);
  n->body = std::move(body);
  return n;
}

NodePtr if_else(ParseContext& ctx, SourceRange r, ExprPtr cond, NodePtr then_body,
                NodePtr else_body) {
  int d = std::max(depth_of(else_body), 0);
  auto n = combinator(ctx, NodeKind::kIf, r, std::move(cond), std::move(then_body));
  n->depth = std::max(n->depth, d + 1);
  check_depth(ctx, n->depth, r);
  n->else_body = std::move(else_body);
  return n;
}

NodePtr new_agent(ParseContext& ctx, SourceRange r, TypeName type, std::vector<Declarator> decls,
                  NodePtr body) {
  auto n = combinator(ctx, NodeKind::kNew, r, nullptr, std::move(body));
  n->type = std::move(type);
  n->declarators = std::move(decls);
  return n;
}

NodePtr forall(ParseContext& ctx, SourceRange r, std::string index, SourceRange index_range,
               ExprPtr lo, ExprPtr hi, NodePtr body) {
  auto n = combinator(ctx, NodeKind::kForall, r, std::move(lo), std::move(body));
  n->name = std::move(index);
  n->name_range = index_range;
  n->expr2 = std::move(hi);
  return n;
}

ExprPtr number(SourceRange r, NumberLit lit) {
  auto e = make(ExprKind::kNumber, r);
  e->number = lit.value;
  e->is_integer = lit.is_integer;
  return e;
}

ExprPtr string_lit(SourceRange r, std::string s) {
  auto e = make(ExprKind::kString, r);
  e->text = std::move(s);
  return e;
}

ExprPtr boolean(SourceRange r, bool b) {
  auto e = make(ExprKind::kBool, r);
  e->boolean = b;
  return e;
}

ExprPtr name(SourceRange r, std::string n) {
  auto e = make(ExprKind::kName, r);
  e->text = std::move(n);
  return e;
}

ExprPtr conditional(ParseContext& ctx, SourceRange r, ExprPtr c, ExprPtr a, ExprPtr b) {
  auto e = make(ExprKind::kConditional, r);
  e->depth = std::max({depth_of(c), depth_of(a), depth_of(b)}) + 1;
  check_depth(ctx, e->depth, r);
  e->a = std::move(c);
  e->b = std::move(a);
  e->c = std::move(b);
  return e;
}

ExprPtr binary(ParseContext& ctx, SourceRange r, BinaryOp op, ExprPtr a, ExprPtr b) {
  auto e = make(ExprKind::kBinary, r);
  e->binary_op = op;
  e->depth = std::max(depth_of(a), depth_of(b)) + 1;
  check_depth(ctx, e->depth, r);
  e->a = std::move(a);
  e->b = std::move(b);
  return e;
}

ExprPtr unary(ParseContext& ctx, SourceRange r, UnaryOp op, ExprPtr a) {
  auto e = make(ExprKind::kUnary, r);
  e->unary_op = op;
  e->depth = depth_of(a) + 1;
  check_depth(ctx, e->depth, r);
  e->a = std::move(a);
  return e;
}

ExprPtr member(ParseContext& ctx, SourceRange r, ExprPtr a, std::string n, SourceRange nr) {
  auto e = make(ExprKind::kMember, r);
  e->depth = depth_of(a) + 1;
  check_depth(ctx, e->depth, r);
  e->a = std::move(a);
  e->text = std::move(n);
  e->name_range = nr;
  return e;
}

ExprPtr index_expr(ParseContext& ctx, SourceRange r, ExprPtr a, ExprPtr i) {
  auto e = make(ExprKind::kIndex, r);
  e->depth = std::max(depth_of(a), depth_of(i)) + 1;
  check_depth(ctx, e->depth, r);
  e->a = std::move(a);
  e->b = std::move(i);
  return e;
}

ExprPtr call(ParseContext& ctx, SourceRange r, ExprPtr callee, std::vector<Argument> args) {
  auto e = make(ExprKind::kCall, r);
  int d = depth_of(callee);
  for (const auto& a : args) d = std::max(d, depth_of(a.value));
  e->depth = d + 1;
  check_depth(ctx, e->depth, r);
  e->a = std::move(callee);
  e->args = std::move(args);
  return e;
}

ExprPtr derivative(ParseContext& ctx, SourceRange r, ExprPtr a) {
  if (a->kind == ExprKind::kDerivative && !a->parenthesized) {
    ++a->derivative_order;
    a->range = r;
    return a;
  }
  auto e = make(ExprKind::kDerivative, r);
  e->depth = depth_of(a) + 1;
  check_depth(ctx, e->depth, r);
  e->a = std::move(a);
  return e;
}

ExprPtr sum(ParseContext& ctx, SourceRange r, std::string index, SourceRange index_range,
            ExprPtr lo, ExprPtr hi, ExprPtr body) {
  auto e = make(ExprKind::kSum, r);
  e->depth = std::max({depth_of(lo), depth_of(hi), depth_of(body)}) + 1;
  check_depth(ctx, e->depth, r);
  e->text = std::move(index);
  e->name_range = index_range;
  e->a = std::move(lo);
  e->b = std::move(hi);
  e->c = std::move(body);
  return e;
}

std::string token_display(const std::string& n) {
  if (n == "identifier" || n == "number" || n == "string literal" || n == "end of file" ||
      n == "error" || n == "invalid token") {
    return n;
  }
  return "'" + n + "'";
}

namespace {

std::string_view text_between(const ParseContext& ctx, SourcePos a, SourcePos b) {
  if (a.line != b.line || b.column < a.column) return {};
  std::string_view line = ctx.sources.line_text(ctx.file, a.line);
  size_t from = static_cast<size_t>(a.column - 1);
  if (from > line.size()) return {};
  std::string_view t = line.substr(from, static_cast<size_t>(b.column - a.column));
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
  return t;
}

// The right operand of a comparison, read from the source after `from` up to what ends
// an operand at this bracket level (`,`, `;`, `&&`, `then`, a closing bracket, ...).
std::string_view operand_after(const ParseContext& ctx, SourcePos from) {
  std::string_view line = ctx.sources.line_text(ctx.file, from.line);
  size_t b = static_cast<size_t>(from.column - 1);
  if (b > line.size()) return {};
  size_t i = b;
  int depth = 0;
  auto word_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  while (i < line.size()) {
    char c = line[i];
    if (c == '(' || c == '[') {
      ++depth;
    } else if (c == ')' || c == ']') {
      if (--depth < 0) break;
    } else if (depth == 0 &&
               (c == ',' || c == ';' || c == '{' || c == '}' || c == '?' || c == ':' || c == '&' ||
                c == '|' || c == '<' || c == '>' || c == '=' || c == '!' ||
                (c == '/' && i + 1 < line.size() && line[i + 1] == '/'))) {
      break;
    } else if (word_char(c)) {
      size_t e = i;
      while (e < line.size() && word_char(line[e])) ++e;
      std::string_view w = line.substr(i, e - i);
      if (depth == 0 && (w == "then" || w == "do" || w == "else" || w == "and" || w == "or")) {
        break;
      }
      i = e;
      continue;
    }
    ++i;
  }
  std::string_view t = line.substr(b, i - b);
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
  return t;
}

std::string keyword_hint(const std::string& word, const std::string& keyword) {
  return fmt::format("unknown name '{}'; did you mean the keyword '{}'?", word, keyword);
}

}  // namespace

std::optional<SyntaxHint> syntax_hint(const ParseContext& ctx, const std::string* ident,
                                      SourceRange where, bool comparison, bool at_then_or_do,
                                      const std::vector<std::string>& expected) {
  // The lookahead itself is a keyword misspelt where the grammar wants that keyword
  // (`do A wathcing c`, `if c thne A`, `class A extnds B`).
  if (ident != nullptr) {
    std::vector<std::string> keywords;
    for (const auto& t : expected) {
      if (t.size() > 2 && t.front() == '\'' && std::isalpha(static_cast<unsigned char>(t[1]))) {
        keywords.push_back(t.substr(1, t.size() - 2));
      }
    }
    std::string k = closest_name(*ident, keywords);
    if (!k.empty()) return SyntaxHint{where, keyword_hint(*ident, k)};
  }
  // A chained comparison: `a < b < c` (comparisons do not associate).
  if (comparison && !ctx.runs.empty()) {
    const auto& run = ctx.runs.back();
    if (run.comparison && run.previous_comparison) {
      const SourceRange& first = *run.previous_comparison;
      const SourceRange& second = *run.comparison;
      std::string_view left = text_between(ctx, run.previous_comparison_left, first.begin);
      std::string_view op1 = text_between(ctx, first.begin, first.end);
      std::string_view mid = text_between(ctx, first.end, second.begin);
      std::string_view op2 = text_between(ctx, second.begin, second.end);
      std::string_view right = second.begin.line == second.end.line ? operand_after(ctx, second.end)
                                                                    : std::string_view();
      if (!left.empty() && !mid.empty() && !right.empty()) {
        return SyntaxHint{second, fmt::format("chained comparison: write {} {} {} && {} {} {}",
                                              left, op1, mid, mid, op2, right)};
      }
      return SyntaxHint{second,
                        "chained comparison: comparisons do not chain; write a < b && b < c"};
    }
  }
  // The statement began with a misspelt keyword (`alwyas x' = 1`, `wiat 1 do A`). Class
  // names start with a capital by convention, so only a lower-case word is taken for a
  // keyword (`Var v(1 +);` may well declare an object of class Var).
  // A word followed by an operator began an expression (`war = 1 +;` is not `var`), and
  // one followed by `(` a call, unless the error is at the `then` or `do` a misspelt
  // `unless (c) then` or `when (c) do` would have.
  if (ctx.statement_word && !ctx.statement_word->next_continues &&
      (!ctx.statement_word->next_paren || at_then_or_do)) {
    const auto& w = *ctx.statement_word;
    std::string k = closest_keyword(w.text);
    bool lower = !w.text.empty() && std::islower(static_cast<unsigned char>(w.text[0]));
    if (!k.empty() && lower) return SyntaxHint{w.range, keyword_hint(w.text, k)};
  }
  return std::nullopt;
}

std::string syntax_message(const ParseContext& ctx, const std::string& got, bool at_end,
                           const std::vector<std::string>& expected_all) {
  auto has = [](const std::vector<std::string>& v, const std::string& t) {
    return std::find(v.begin(), v.end(), t) != v.end();
  };
  static const std::vector<std::string> kOperators = {
      "'+'", "'-'",  "'*'",  "'/'",  "'^'", "'='",  "'=='", "'!='", "'<'", "'<='",
      "'>'", "'>='", "'&&'", "'||'", "'?'", "'\''", "'.'",  "'['",  "'('"};
  static const std::vector<std::string> kExprStarts = {
      "identifier", "number", "string literal", "'true'", "'false'", "'('", "'-'",
      "'+'",        "'!'",    "'sum'"};
  static const std::vector<std::string> kAgentStarts = {"'{'",     "'if'",   "'unless'", "'always'",
                                                        "'hence'", "'when'", "'every'",  "'do'",
                                                        "'wait'",  "'new'",  "'forall'"};
  std::vector<std::string> expected = expected_all;
  auto remove_all = [&](const std::vector<std::string>& drop) {
    std::erase_if(expected, [&](const std::string& t) { return has(drop, t); });
  };
  // Operators that could continue an expression are noise in "expected ..." lists.
  if (has(expected, "'+'")) remove_all(kOperators);
  std::string summary;
  if (has(expected, "identifier") && has(expected, "number")) {
    bool agent = has(expected, "'always'");
    remove_all(kExprStarts);
    if (agent) remove_all(kAgentStarts);
    summary = agent ? "an agent" : "an expression";
    expected.insert(expected.begin(), summary);
  }
  // A declaration after `agent,`: the list of agents must end with `;` first.
  static const std::vector<std::string> kDeclKeywords = {"'method'", "'var'",      "'discrete'",
                                                         "'class'",  "'function'", "'import'"};
  if (summary == "an agent" && has(kDeclKeywords, got)) {
    return fmt::format(
        "unexpected {}: a declaration cannot follow ','; end the agents with ';' before it", got);
  }
  // Lua-style hint: when the innermost open bracket's closer is acceptable here, say so.
  if (!ctx.open_brackets.empty()) {
    const auto& open = ctx.open_brackets.back();
    char close = open.bracket == '(' ? ')' : open.bracket == '[' ? ']' : '}';
    std::string want = fmt::format("'{}'", close);
    if (has(expected, want) && (at_end || expected.size() <= 3)) {
      return fmt::format("{} expected (to close '{}' at line {}), found {}", want, open.bracket,
                         open.range.begin.line, got);
    }
  }
  std::string msg = fmt::format("unexpected {}", got);
  if (!expected.empty() && expected.size() <= 6) {
    msg += "; expected ";
    for (size_t i = 0; i < expected.size(); ++i) {
      if (i > 0) msg += (i + 1 == expected.size()) ? " or " : ", ";
      msg += expected[i];
    }
  }
  return msg;
}

}  // namespace hcc::lang::build
