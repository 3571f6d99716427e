#include "lang/ast_dump.h"

#include <fmt/format.h>

namespace hcc::lang {

namespace {

std::string loc(const SourceRange& r) {
  return fmt::format("@{}:{}", r.begin.line, r.begin.column);
}

std::string type_text(const TypeName& t) {
  switch (t.base) {
    case BaseType::kReal:
      return "real";
    case BaseType::kInt:
      return "int";
    case BaseType::kBool:
      return "bool";
    case BaseType::kString:
      return "string";
    case BaseType::kClass:
      return t.class_name;
    case BaseType::kInferred:
      return "";
  }
  return "";
}

// Expressions print inline, fully parenthesised, so precedence is visible.
std::string expr_text(const Expr& e) {
  switch (e.kind) {
    case ExprKind::kNumber:
      return e.is_integer ? fmt::format("{}", static_cast<long long>(e.number))
                          : fmt::format("{}", e.number);
    case ExprKind::kBool:
      return e.boolean ? "true" : "false";
    case ExprKind::kString:
      return fmt::format("\"{}\"", e.text);
    case ExprKind::kName:
      return e.text;
    case ExprKind::kMember:
      return expr_text(*e.a) + "." + e.text;
    case ExprKind::kIndex:
      return expr_text(*e.a) + "[" + expr_text(*e.b) + "]";
    case ExprKind::kCall: {
      std::string s = expr_text(*e.a) + "(";
      for (size_t i = 0; i < e.args.size(); ++i) {
        if (i) s += ", ";
        if (!e.args[i].name.empty()) s += e.args[i].name + " = ";
        s += expr_text(*e.args[i].value);
      }
      return s + ")";
    }
    case ExprKind::kDerivative:
      return expr_text(*e.a) + std::string(static_cast<size_t>(e.derivative_order), '\'');
    case ExprKind::kUnary:
      return fmt::format("({}{})", to_string(e.unary_op), expr_text(*e.a));
    case ExprKind::kBinary:
      return fmt::format("({} {} {})", expr_text(*e.a),
                         e.double_equals ? "==" : to_string(e.binary_op), expr_text(*e.b));
    case ExprKind::kConditional:
      return fmt::format("({} ? {} : {})", expr_text(*e.a), expr_text(*e.b), expr_text(*e.c));
    case ExprKind::kSum:
      return fmt::format("sum({} in {}..{}, {})", e.text, expr_text(*e.a), expr_text(*e.b),
                         expr_text(*e.c));
  }
  return "?";
}

std::string args_text(const std::vector<Argument>& args) {
  std::string s;
  for (size_t i = 0; i < args.size(); ++i) {
    if (i) s += ", ";
    if (!args[i].name.empty()) s += args[i].name + " = ";
    s += expr_text(*args[i].value);
  }
  return s;
}

std::string params_text(const std::vector<Param>& ps) {
  std::string s;
  for (size_t i = 0; i < ps.size(); ++i) {
    if (i) s += ", ";
    s += ps[i].name;
    if (ps[i].type.base != BaseType::kInferred) s += ": " + type_text(ps[i].type);
    if (ps[i].default_value) s += " = " + expr_text(*ps[i].default_value);
  }
  return s;
}

std::string declarators_text(const std::vector<Declarator>& ds) {
  std::string s;
  for (size_t i = 0; i < ds.size(); ++i) {
    if (i) s += ", ";
    s += ds[i].name;
    if (ds[i].array_size) s += "[" + expr_text(*ds[i].array_size) + "]";
    if (!ds[i].args.empty()) s += "(" + args_text(ds[i].args) + ")";
    if (ds[i].init) s += (ds[i].guess ? " guess " : " = ") + expr_text(*ds[i].init);
  }
  return s;
}

void node(std::string& out, const Node& n, int indent) {
  std::string pad(static_cast<size_t>(indent) * 2, ' ');
  auto line = [&](const std::string& text) { out += pad + text + " " + loc(n.range) + "\n"; };
  auto child = [&](const NodePtr& c) {
    if (c) node(out, *c, indent + 1);
  };
  switch (n.kind) {
    case NodeKind::kImport:
      line(fmt::format("import \"{}\"", n.name));
      break;
    case NodeKind::kClass:
      line(fmt::format("class {}({}){}", n.name, params_text(n.params),
                       n.base_name.empty()
                           ? ""
                           : fmt::format(" extends {}({})", n.base_name, args_text(n.base_args))));
      for (const auto& i : n.block->items) node(out, *i, indent + 1);
      break;
    case NodeKind::kVar: {
      std::string t = type_text(n.type);
      line(fmt::format("{}{} {}", n.discrete ? "discrete" : "var", t.empty() ? "" : " " + t,
                       declarators_text(n.declarators)));
      break;
    }
    case NodeKind::kObject:
      line(fmt::format("object {} {}", n.name, declarators_text(n.declarators)));
      break;
    case NodeKind::kMethod:
      line(fmt::format("method {}({})", n.name, params_text(n.params)));
      for (const auto& i : n.block->items) node(out, *i, indent + 1);
      break;
    case NodeKind::kFunction:
      line(fmt::format("function {}({}) = {}", n.name, params_text(n.params), expr_text(*n.expr)));
      break;
    case NodeKind::kTell:
      line("tell " + expr_text(*n.expr));
      break;
    case NodeKind::kBlock:
      line("block");
      for (const auto& i : n.items) node(out, *i, indent + 1);
      break;
    case NodeKind::kIf:
      line("if " + expr_text(*n.expr));
      child(n.body);
      if (n.else_body) {
        out += pad + "else\n";
        child(n.else_body);
      }
      break;
    case NodeKind::kUnless:
      line("unless " + expr_text(*n.expr));
      child(n.body);
      break;
    case NodeKind::kAlways:
      line("always");
      child(n.body);
      break;
    case NodeKind::kHence:
      line("hence");
      child(n.body);
      break;
    case NodeKind::kWhen:
      line("when " + expr_text(*n.expr));
      child(n.body);
      break;
    case NodeKind::kEvery:
      line("every " + expr_text(*n.expr));
      child(n.body);
      break;
    case NodeKind::kWatching:
      line("watching " + expr_text(*n.expr));
      child(n.body);
      break;
    case NodeKind::kWait:
      line("wait " + expr_text(*n.expr));
      child(n.body);
      break;
    case NodeKind::kNew: {
      std::string t = type_text(n.type);
      line(fmt::format("new{} {}", t.empty() ? "" : " " + t, declarators_text(n.declarators)));
      child(n.body);
      break;
    }
    case NodeKind::kForall:
      line(fmt::format("forall {} in {}..{}", n.name, expr_text(*n.expr), expr_text(*n.expr2)));
      child(n.body);
      break;
  }
}

}  // namespace

std::string dump(const Program& program) {
  std::string out;
  for (const auto& item : program.items) node(out, *item, 0);
  return out;
}

std::string dump(const Expr& e) { return expr_text(e); }

}  // namespace hcc::lang
