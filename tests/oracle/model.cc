#include "tests/oracle/model.h"

#include <fmt/format.h>

#include <algorithm>
#include <random>

namespace hcc::oracle {

namespace {

void number(Cond& c, int& next) { c.id = next++; }

void number_agent(Agent& a, int& next) {
  switch (a.kind) {
    case Agent::kBoolTell:
    case Agent::kAsk:
    case Agent::kIfElse:
    case Agent::kUnless:
    case Agent::kWhen:
    case Agent::kEvery:
    case Agent::kWatching:
      number(a.cond, next);
      break;
    default:
      break;
  }
  for (auto& k : a.kids) number_agent(k, next);
}

std::string num(double v) { return fmt::format("{}", v); }

std::string term_name(const ClassDecl& c, const Term& t) {
  switch (t.kind) {
    case TermKind::kVar:
      return c.vars[static_cast<size_t>(t.id)].name;
    case TermKind::kPrev:
      return "prev(" + c.vars[static_cast<size_t>(t.id)].name + ")";
    case TermKind::kTime:
      return "time";
    case TermKind::kParam:
      return c.params[static_cast<size_t>(t.id)];
  }
  return "?";
}

std::string lin(const ClassDecl& c, const Lin& l) {
  std::string s;
  for (const auto& t : l.terms) {
    double k = t.coef;
    bool neg = k < 0;
    double mag = neg ? -k : k;
    std::string body = mag == 1.0 ? term_name(c, t) : num(mag) + " * " + term_name(c, t);
    if (s.empty()) {
      s = neg ? "-" + body : body;
    } else {
      s += neg ? " - " + body : " + " + body;
    }
  }
  if (s.empty()) return num(l.c);
  if (l.c > 0) s += " + " + num(l.c);
  if (l.c < 0) s += " - " + num(-l.c);
  return s;
}

const char* op_text(CmpOp op) {
  switch (op) {
    case CmpOp::kGe:
      return ">=";
    case CmpOp::kLe:
      return "<=";
    case CmpOp::kGt:
      return ">";
    case CmpOp::kLt:
      return "<";
    case CmpOp::kEq:
      return "==";
  }
  return "?";
}

std::string cond(const ClassDecl& c, const Cond& g) {
  switch (g.kind) {
    case Cond::kCmp:
      return lin(c, g.lhs) + " " + op_text(g.op) + " " + lin(c, g.rhs);
    case Cond::kBool:
      return c.vars[static_cast<size_t>(g.var)].name;
    case Cond::kNotBool:
      return "!" + c.vars[static_cast<size_t>(g.var)].name;
    case Cond::kTrue:
      return "true";
    case Cond::kFalse:
      return "false";
  }
  return "?";
}

std::string agent(const ClassDecl& c, const Agent& a);

// A kid of a combinator: tells bare, everything else in braces (no dangling else, no
// doubt about how far `watching` reaches).
std::string kid(const ClassDecl& c, const Agent& a) {
  if (a.kind == Agent::kDeriv || a.kind == Agent::kAssign || a.kind == Agent::kBoolTell ||
      a.kind == Agent::kBlock || a.kind == Agent::kPrint) {
    return agent(c, a);
  }
  return "{ " + agent(c, a) + " }";
}

std::string agent(const ClassDecl& c, const Agent& a) {
  const std::string v = a.var >= 0 ? c.vars[static_cast<size_t>(a.var)].name : "";
  switch (a.kind) {
    case Agent::kDeriv:
      return v + "' = " + lin(c, a.rhs);
    case Agent::kAssign:
      return v + " = " + lin(c, a.rhs);
    case Agent::kBoolTell:
      if (a.cond.kind == Cond::kTrue || a.cond.kind == Cond::kFalse) {
        return v + " = " + cond(c, a.cond);
      }
      return v + " = (" + cond(c, a.cond) + ")";
    case Agent::kBlock: {
      std::string s = "{ ";
      for (size_t i = 0; i < a.kids.size(); ++i) s += (i ? ", " : "") + agent(c, a.kids[i]);
      return s + " }";
    }
    case Agent::kAsk:
      return "if " + cond(c, a.cond) + " then " + kid(c, a.kids[0]);
    case Agent::kIfElse:
      return "if " + cond(c, a.cond) + " then " + kid(c, a.kids[0]) + " else " + kid(c, a.kids[1]);
    case Agent::kUnless:
      return "unless " + cond(c, a.cond) + " then " + kid(c, a.kids[0]);
    case Agent::kAlways:
      return "always " + kid(c, a.kids[0]);
    case Agent::kWhen:
      return "when " + cond(c, a.cond) + " do " + kid(c, a.kids[0]);
    case Agent::kEvery:
      return "every " + cond(c, a.cond) + " do " + kid(c, a.kids[0]);
    case Agent::kWatching:
      return "do " + kid(c, a.kids[0]) + " watching " + cond(c, a.cond);
    case Agent::kWait:
      return "wait " + num(a.delay) + " do " + kid(c, a.kids[0]);
    case Agent::kPrint: {
      std::string s = "print(\"" + a.text + "\"";
      for (const auto& l : a.args) s += ", " + lin(c, l);
      return s + ")";
    }
  }
  return "?";
}

void shuffle_agent(Agent& a, std::mt19937_64& rng) {
  for (auto& k : a.kids) shuffle_agent(k, rng);
  if (a.kind == Agent::kBlock) std::shuffle(a.kids.begin(), a.kids.end(), rng);
}

}  // namespace

void number_conds(Model& m) {
  for (auto& c : m.classes) {
    int next = 0;
    for (auto& a : c.body) number_agent(a, next);
  }
}

std::string print_model(const Model& m) {
  std::string s;
  for (const auto& c : m.classes) {
    s += "class " + c.name;
    if (!c.params.empty()) {
      s += "(";
      for (size_t i = 0; i < c.params.size(); ++i) {
        s += (i ? ", " : "") + c.params[i] + " = " + num(c.param_defaults[i]);
      }
      s += ")";
    }
    s += " {\n";
    for (const auto& v : c.vars) {
      switch (v.kind) {
        case VarKind::kCont:
        case VarKind::kAlg:
          s += "  var " + v.name;
          break;
        case VarKind::kDiscInt:
          s += "  discrete int " + v.name;
          break;
        case VarKind::kPlainBool:
          s += "  var bool " + v.name;
          break;
        case VarKind::kDiscBool:
          s += "  discrete bool " + v.name;
          break;
      }
      if (v.has_init && v.kind == VarKind::kDiscBool) {
        s += v.init != 0 ? " = true" : " = false";
      } else if (v.has_init) {
        s += " = " + num(v.init);
      }
      s += ";\n";
    }
    for (size_t i = 0; i < c.body.size(); ++i) {
      s += "  " + agent(c, c.body[i]) + (i + 1 < c.body.size() ? ",\n" : "\n");
    }
    s += "}\n";
  }
  for (const auto& o : m.objects) {
    const auto& c = m.classes[static_cast<size_t>(o.cls)];
    s += c.name + " " + o.name;
    if (!o.args.empty()) {
      s += "(";
      for (size_t i = 0; i < o.args.size(); ++i) {
        s += (i ? ", " : "") + c.params[static_cast<size_t>(o.args[i].first)] + " = " +
             num(o.args[i].second);
      }
      s += ")";
    }
    s += ";\n";
  }
  return s;
}

Model shuffled(const Model& m, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Model r = m;
  for (auto& c : r.classes) {
    for (auto& a : c.body) shuffle_agent(a, rng);
    std::shuffle(c.body.begin(), c.body.end(), rng);
  }
  std::shuffle(r.objects.begin(), r.objects.end(), rng);
  std::vector<size_t> order(r.classes.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<ClassDecl> classes;
  std::vector<int> new_index(order.size());
  for (size_t i = 0; i < order.size(); ++i) {
    classes.push_back(r.classes[order[i]]);
    new_index[order[i]] = static_cast<int>(i);
  }
  r.classes = std::move(classes);
  for (auto& o : r.objects) o.cls = new_index[static_cast<size_t>(o.cls)];
  return r;
}

}  // namespace hcc::oracle
