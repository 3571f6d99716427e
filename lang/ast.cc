#include "lang/ast.h"

namespace hcc::lang {

const char* to_string(UnaryOp op) {
  switch (op) {
    case UnaryOp::kNeg:
      return "-";
    case UnaryOp::kPlus:
      return "+";
    case UnaryOp::kNot:
      return "!";
  }
  return "?";
}

const char* to_string(BinaryOp op) {
  switch (op) {
    case BinaryOp::kAdd:
      return "+";
    case BinaryOp::kSub:
      return "-";
    case BinaryOp::kMul:
      return "*";
    case BinaryOp::kDiv:
      return "/";
    case BinaryOp::kPow:
      return "^";
    case BinaryOp::kEq:
      return "=";
    case BinaryOp::kNe:
      return "!=";
    case BinaryOp::kLt:
      return "<";
    case BinaryOp::kLe:
      return "<=";
    case BinaryOp::kGt:
      return ">";
    case BinaryOp::kGe:
      return ">=";
    case BinaryOp::kAnd:
      return "&&";
    case BinaryOp::kOr:
      return "||";
  }
  return "?";
}

namespace {

// Moves the children of `e` to `work`, leaving `e` a leaf.
void take_children(Expr& e, std::vector<ExprPtr>& work) {
  for (ExprPtr* c : {&e.a, &e.b, &e.c}) {
    if (*c) work.push_back(std::move(*c));
  }
  for (auto& arg : e.args) {
    if (arg.value) work.push_back(std::move(arg.value));
  }
  e.args.clear();
}

bool has_children(const Expr& e) { return e.a || e.b || e.c || !e.args.empty(); }

void take_children(Node& n, std::vector<NodePtr>& work) {
  for (NodePtr* c : {&n.body, &n.else_body, &n.block}) {
    if (*c) work.push_back(std::move(*c));
  }
  for (auto& item : n.items) {
    if (item) work.push_back(std::move(item));
  }
  n.items.clear();
}

}  // namespace

Expr::~Expr() {
  if (!has_children(*this)) return;
  std::vector<ExprPtr> work;
  take_children(*this, work);
  while (!work.empty()) {
    ExprPtr e = std::move(work.back());
    work.pop_back();
    take_children(*e, work);
  }  // each `e` is a leaf when it is freed here
}

Node::~Node() {
  // Expressions inside free themselves iteratively; only the agent chain is unrolled here.
  if (!body && !else_body && !block && items.empty()) return;
  std::vector<NodePtr> work;
  take_children(*this, work);
  while (!work.empty()) {
    NodePtr n = std::move(work.back());
    work.pop_back();
    take_children(*n, work);
  }
}

bool is_declaration(NodeKind k) {
  switch (k) {
    case NodeKind::kImport:
    case NodeKind::kClass:
    case NodeKind::kVar:
    case NodeKind::kObject:
    case NodeKind::kMethod:
    case NodeKind::kFunction:
      return true;
    default:
      return false;
  }
}

}  // namespace hcc::lang
