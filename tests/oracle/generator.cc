#include "tests/oracle/generator.h"

#include <algorithm>
#include <map>
#include <random>

#include "tests/oracle/known_failures.h"

namespace hcc::oracle {

const std::vector<FeatureInfo>& all_features() {
  static const std::vector<FeatureInfo> v = {
      {kModes, "modes", "rates by asks over a discrete mode"},
      {kIfElse, "ifelse", "rates by if-else (a default) over a mode"},
      {kUnless, "unless", "rates by unless + if over a mode"},
      {kCmpGuard, "cmpguard", "rates by if-else over a comparison"},
      {kWhen, "when", "when watchers"},
      {kEvery, "every", "every watchers (rising edges)"},
      {kWait, "wait", "waits"},
      {kWatching, "watching", "do ... watching (stops a rate, aborts an every)"},
      {kPrint, "print", "print in watcher bodies"},
      {kTimeGuard, "timeguard", "guards on time"},
      {kMultiObj, "multiobj", "several objects of a class, parameter overrides"},
      {kTwoClass, "twoclass", "two classes sharing member names"},
      {kAlg, "alg", "an algebraic variable v = a * time + b"},
      {kNameClash, "nameclash", "v a state in one class, algebraic in the other"},
      {kSawtooth, "sawtooth", "a reset under always if"},
      {kBoolTell, "booltell", "a bool told from a comparison, used as a guard"},
      {kEdgeAfter, "edgeafter", "resets onto a guard's boundary (edges right after an instant)"},
      {kSimultaneous, "simultaneous", "a wait and a root at the same time"},
      {kSelfReset, "selfreset", "a when/every body resets the variable its guard reads"},
      {kModeSwitch, "modeswitch", "a when/every body changes the mode of the rate asks"},
      {kAbortWait, "abortwait", "do wait d do A watching g (an aborted wait)"},
      {kDiscBool, "discbool", "a discrete bool mode: if b then x' = .. else ..; b = true"},
      {kDefaultOrder, "defaultorder",
       "chained defaults (if m == 1 then p = a else p = b; if p >= c then q = ... else ...)"},
      {kExactBoundary, "exactboundary",
       "a guard exactly on its boundary at an instant, not at its own root"},
  };
  return v;
}

bool parse_features(const std::string& text, uint32_t& out, std::string& error) {
  uint32_t all = 0;
  for (const auto& f : all_features()) all |= f.bit;
  uint32_t r = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t comma = text.find(',', pos);
    if (comma == std::string::npos) comma = text.size();
    std::string item = text.substr(pos, comma - pos);
    pos = comma + 1;
    if (item.empty()) continue;
    char sign = '+';
    if (item[0] == '+' || item[0] == '-') {
      sign = item[0];
      item = item.substr(1);
    }
    uint32_t bits = 0;
    if (item == "all") {
      bits = all;
    } else if (item == "ci") {
      bits = ci_features();
    } else if (item == "none") {
      bits = 0;
      r = 0;
    } else {
      for (const auto& f : all_features()) {
        if (item == f.name) bits = f.bit;
      }
      if (!bits) {
        error = "unknown feature '" + item + "'";
        return false;
      }
    }
    if (sign == '+') {
      r |= bits;
    } else {
      r &= ~bits;
    }
  }
  out = r;
  return true;
}

std::string feature_names(uint32_t f) {
  std::string s;
  for (const auto& i : all_features()) {
    if (f & i.bit) s += (s.empty() ? "" : ",") + std::string(i.name);
  }
  return s.empty() ? "none" : s;
}

uint32_t ci_features() {
  uint32_t r = 0;
  for (const auto& f : all_features()) r |= f.bit;
  for (const auto& k : known_failures()) r &= ~k.feature;
  return r;
}

namespace {

class Gen {
 public:
  Gen(uint64_t seed, uint32_t f) : rng_(seed), f_(f) {}

  Model model() {
    Model m;
    bool two = has(kTwoClass) || has(kNameClash);
    int nclasses = two && coin() ? 2 : 1;
    if (has(kNameClash) && nclasses == 2) clash_ = coin();
    for (int ci = 0; ci < nclasses; ++ci) m.classes.push_back(make_class(ci));
    for (int ci = 0; ci < nclasses; ++ci) {
      int nobj = has(kMultiObj) ? pick(1, 3) : 1;
      for (int k = 0; k < nobj; ++k) {
        ObjectDecl o;
        o.cls = ci;
        o.name = std::string(1, static_cast<char>('a' + ci)) + std::to_string(k);
        if (has(kMultiObj) && coin()) o.args.push_back({0, eighths(2, 16)});
        m.objects.push_back(o);
      }
    }
    m.until = 4.0;
    m.dt = 0.08;
    number_conds(m);
    return m;
  }

 private:
  bool has(uint32_t bit) const { return (f_ & bit) != 0; }
  int pick(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool coin(int percent = 50) { return pick(1, 100) <= percent; }
  double eighths(int lo, int hi) { return pick(lo, hi) / 8.0; }
  // A wait's delay or a time guard's threshold (in eighths of a second). With
  // kSimultaneous, often a whole second: then waits and time guards meet.
  double event_time(int lo, int hi) {
    if (has(kSimultaneous) && coin(60)) return pick((lo + 7) / 8, hi / 8);
    return eighths(lo, hi);
  }
  double rate() {
    static const double r[] = {-2, -1, -0.5, 0.5, 1, 2, 0.25, -0.25};
    return r[pick(0, 7)];
  }

  static Term var(int id, double coef = 1.0) { return {TermKind::kVar, id, coef}; }
  static Lin constant(double c) { return Lin{c, {}}; }
  static Agent tell(Agent::Kind k, int var, Lin rhs) {
    Agent a;
    a.kind = k;
    a.var = var;
    a.rhs = std::move(rhs);
    return a;
  }
  static Agent wrap(Agent::Kind k, Agent body) {
    Agent a;
    a.kind = k;
    a.kids.push_back(std::move(body));
    return a;
  }
  static Agent guarded(Agent::Kind k, Cond c, Agent body) {
    Agent a = wrap(k, std::move(body));
    a.cond = std::move(c);
    return a;
  }
  static Cond cmp(Lin lhs, CmpOp op, Lin rhs) {
    Cond c;
    c.lhs = std::move(lhs);
    c.op = op;
    c.rhs = std::move(rhs);
    return c;
  }
  CmpOp op() {
    static const CmpOp o[] = {CmpOp::kGe, CmpOp::kLe, CmpOp::kGt, CmpOp::kLt};
    return o[pick(0, 3)];
  }
  // A threshold: a dyadic constant, sometimes plus the class parameter k.
  Lin threshold(int lo, int hi) {
    Lin l = constant(eighths(lo, hi));
    if (coin(30)) l.terms.push_back({TermKind::kParam, 0, 1.0});
    return l;
  }

  // A guard on a state, the algebraic v, or time.
  Cond guard() {
    int choice = pick(0, 9);
    guard_var_ = -1;
    if (dbool_ >= 0 && choice == 2 && coin()) {
      Cond c;
      c.kind = coin() ? Cond::kBool : Cond::kNotBool;
      c.var = dbool_;
      return c;
    }
    if (has(kTimeGuard) && choice == 0) {
      return cmp(Lin{0, {{TermKind::kTime, -1, 1.0}}}, coin() ? CmpOp::kGe : CmpOp::kGt,
                 constant(event_time(1, 28)));
    }
    if (alg_ >= 0 && choice == 1) return cmp(Lin{0, {var(alg_)}}, op(), threshold(-8, 40));
    int x = states_[static_cast<size_t>(pick(0, static_cast<int>(states_.size()) - 1))];
    guard_var_ = x;
    Cond c = cmp(Lin{0, {var(x)}}, op(), threshold(-16, 24));
    if (has(kSimultaneous) && rate0_.count(x) && coin()) {
      // A root at a whole second (if nothing changes x before): it meets waits, time
      // guards and other such roots.
      double r = rate0_[x];
      c = cmp(Lin{0, {var(x)}}, r > 0 ? CmpOp::kGe : CmpOp::kLe,
              constant(init_[x] + r * pick(1, 3)));
    }
    thresholds_.push_back({x, c.rhs});
    return c;
  }

  // A body of a watcher or wait: one or two tells on distinct variables, maybe a print.
  // Without kSelfReset the body leaves alone the variable of the guard drawn last.
  // Without kModeSwitch a watcher's body leaves the mode alone (a wait's body may set it).
  Agent body(bool counter, bool watcher = true) {
    int avoid = has(kSelfReset) ? -1 : guard_var_;
    bool mode_ok = !watcher || has(kModeSwitch);
    Agent b;
    b.kind = Agent::kBlock;
    std::vector<int> used;
    int n = pick(1, 2);
    for (int i = 0; i < n; ++i) {
      int what = pick(0, 2);
      if (what == 0 && dbool_ >= 0 && mode_ok && coin()) {
        if (std::find(used.begin(), used.end(), dbool_) != used.end()) continue;
        used.push_back(dbool_);
        Agent t;
        t.kind = Agent::kBoolTell;
        t.var = dbool_;
        t.cond.kind = coin() ? Cond::kTrue : Cond::kFalse;
        b.kids.push_back(t);
      } else if (what == 0 && mode_ >= 0 && mode_ok) {
        if (std::find(used.begin(), used.end(), mode_) != used.end()) continue;
        used.push_back(mode_);
        b.kids.push_back(tell(Agent::kAssign, mode_, constant(pick(0, 2))));
      } else {
        int x = states_[static_cast<size_t>(pick(0, static_cast<int>(states_.size()) - 1))];
        if (x == avoid || std::find(used.begin(), used.end(), x) != used.end()) continue;
        used.push_back(x);
        if (has(kEdgeAfter) && !thresholds_.empty() && coin(40)) {
          const auto& th =
              thresholds_[static_cast<size_t>(pick(0, static_cast<int>(thresholds_.size()) - 1))];
          if (th.first == avoid) continue;
          b.kids.push_back(tell(Agent::kAssign, th.first, th.second));
          used.back() = th.first;
        } else if (coin()) {
          static const double d[] = {-1, -0.5, -0.25, 0.25, 0.5, 1, 1.5, -1.5};
          b.kids.push_back(
              tell(Agent::kAssign, x, Lin{d[pick(0, 7)], {{TermKind::kPrev, x, 1.0}}}));
        } else {
          b.kids.push_back(tell(Agent::kAssign, x, constant(eighths(-8, 16))));
        }
      }
    }
    if (counter && counter_ >= 0) {
      b.kids.push_back(tell(Agent::kAssign, counter_, Lin{1, {{TermKind::kPrev, counter_, 1.0}}}));
    }
    if (has(kPrint) && coin(40)) {
      Agent p;
      p.kind = Agent::kPrint;
      p.text = "p" + std::to_string(print_id_++);
      p.args.push_back(Lin{0, {{TermKind::kTime, -1, 1.0}}});
      p.args.push_back(Lin{0, {var(states_[0])}});
      b.kids.push_back(p);
    }
    if (b.kids.empty()) {
      if (mode_ok) {
        b.kids.push_back(tell(Agent::kAssign, mode_, constant(pick(0, 2))));
      } else {
        Agent p;
        p.kind = Agent::kPrint;
        p.text = "p" + std::to_string(print_id_++);
        p.args.push_back(Lin{0, {{TermKind::kTime, -1, 1.0}}});
        b.kids.push_back(p);
      }
    }
    return b;
  }

  Agent mode_rate(int x, int k) {
    return guarded(Agent::kAsk, cmp(Lin{0, {var(mode_)}}, CmpOp::kEq, constant(k)),
                   tell(Agent::kDeriv, x, constant(rate())));
  }

  void add_rate(ClassDecl& c, int x, size_t index) {
    std::vector<int> kinds = {0};
    if (has(kModes)) kinds.push_back(1);
    if (has(kIfElse)) kinds.push_back(2);
    if (has(kUnless)) kinds.push_back(3);
    if (has(kCmpGuard) && index > 0) kinds.push_back(4);
    if (has(kWatching)) kinds.push_back(5);
    if (dbool_ >= 0) kinds.push_back(6);
    int k = kinds[static_cast<size_t>(pick(0, static_cast<int>(kinds.size()) - 1))];
    auto always = [&](Agent a) { c.body.push_back(wrap(Agent::kAlways, std::move(a))); };
    switch (k) {
      case 0: {
        double r = rate();
        if (has(kSawtooth) && coin(40)) {
          r = r < 0 ? -r : r;
          double a = eighths(2, 12);
          Agent reset =
              coin() ? tell(Agent::kAssign, x, constant(a - eighths(1, 6)))
                     : tell(Agent::kAssign, x, Lin{-eighths(1, 6), {{TermKind::kPrev, x, 1.0}}});
          always(guarded(Agent::kAsk, cmp(Lin{0, {var(x)}}, CmpOp::kGe, constant(a)), reset));
        }
        always(tell(Agent::kDeriv, x, constant(r)));
        rate0_[x] = r;
        break;
      }
      case 1:
        for (int m = 0; m <= 2; ++m) always(mode_rate(x, m));
        break;
      case 2: {
        Agent a = guarded(Agent::kIfElse, cmp(Lin{0, {var(mode_)}}, CmpOp::kEq, constant(1)),
                          tell(Agent::kDeriv, x, constant(rate())));
        a.kids.push_back(tell(Agent::kDeriv, x, constant(rate())));
        always(a);
        break;
      }
      case 3: {
        Cond g = cmp(Lin{0, {var(mode_)}}, CmpOp::kEq, constant(1));
        always(guarded(Agent::kUnless, g, tell(Agent::kDeriv, x, constant(rate()))));
        always(guarded(Agent::kAsk, g, tell(Agent::kDeriv, x, constant(rate()))));
        break;
      }
      case 4: {
        int y = states_[static_cast<size_t>(pick(0, static_cast<int>(index) - 1))];
        Lin lhs{0, {var(y)}};
        if (has(kTimeGuard) && coin(25)) lhs = Lin{0, {{TermKind::kTime, -1, 1.0}}};
        Agent a = guarded(Agent::kIfElse, cmp(lhs, op(), threshold(-8, 24)),
                          tell(Agent::kDeriv, x, constant(rate())));
        a.kids.push_back(tell(Agent::kDeriv, x, constant(rate())));
        always(a);
        break;
      }
      case 6: {
        Cond g;
        g.kind = Cond::kBool;
        g.var = dbool_;
        Agent a = guarded(Agent::kIfElse, g, tell(Agent::kDeriv, x, constant(rate())));
        a.kids.push_back(tell(Agent::kDeriv, x, constant(rate())));
        always(a);
        break;
      }
      case 5: {
        Agent w = guarded(Agent::kWatching, Cond{},
                          wrap(Agent::kAlways, tell(Agent::kDeriv, x, constant(rate()))));
        w.cond = guard();
        c.body.push_back(w);
        break;
      }
    }
  }

  ClassDecl make_class(int ci) {
    ClassDecl c;
    c.name = ci == 0 ? "A" : "B";
    c.params = {"k"};
    c.param_defaults = {eighths(4, 12)};
    states_.clear();
    thresholds_.clear();
    rate0_.clear();
    init_.clear();
    mode_ = counter_ = bool_ = alg_ = dbool_ = -1;
    // Both classes use the names x, y, z: equal member names across classes.
    int ns = pick(1, 3);
    static const char* names[] = {"x", "y", "z"};
    for (int i = 0; i < ns; ++i) {
      c.vars.push_back({names[i], VarKind::kCont, true, eighths(-8, 8)});
      init_[i] = c.vars.back().init;
      states_.push_back(i);
    }
    bool clash_state = clash_ && ci == 0;
    bool clash_alg = clash_ && ci == 1;
    if (clash_state) {
      c.vars.push_back({"v", VarKind::kCont, true, eighths(-8, 8)});
      states_.push_back(static_cast<int>(c.vars.size() - 1));
    }
    c.vars.push_back({"m", VarKind::kDiscInt, true, 0});
    mode_ = static_cast<int>(c.vars.size() - 1);
    if (has(kEvery)) {
      c.vars.push_back({"n", VarKind::kDiscInt, true, 0});
      counter_ = static_cast<int>(c.vars.size() - 1);
    }
    if (clash_alg || (has(kAlg) && !clash_ && coin())) {
      c.vars.push_back({"v", VarKind::kAlg, false, 0});
      alg_ = static_cast<int>(c.vars.size() - 1);
      static const double slope[] = {0.5, 1, 2};
      c.body.push_back(wrap(Agent::kAlways,
                            tell(Agent::kAssign, alg_,
                                 Lin{eighths(-8, 8), {{TermKind::kTime, -1, slope[pick(0, 2)]}}})));
    }
    if (has(kDiscBool)) {
      c.vars.push_back({"b", VarKind::kDiscBool, true, 0});
      dbool_ = static_cast<int>(c.vars.size() - 1);
    }
    if (has(kBoolTell)) {
      c.vars.push_back({"f", VarKind::kPlainBool, false, 0});
      bool_ = static_cast<int>(c.vars.size() - 1);
    }
    for (size_t i = 0; i < states_.size(); ++i) add_rate(c, states_[i], i);
    if (has(kDefaultOrder) && coin(70)) {
      // p's default must fire before q's guard is judged: one order of the defaults is a
      // paradox, the other not.
      c.vars.push_back({"p", VarKind::kAlg, false, 0});
      int p = static_cast<int>(c.vars.size() - 1);
      c.vars.push_back({"q", VarKind::kAlg, false, 0});
      int q = static_cast<int>(c.vars.size() - 1);
      Agent pd = guarded(Agent::kIfElse, cmp(Lin{0, {var(mode_)}}, CmpOp::kEq, constant(1)),
                         tell(Agent::kAssign, p, constant(eighths(-8, 0))));
      pd.kids.push_back(tell(Agent::kAssign, p, constant(eighths(9, 16))));
      Agent qd = guarded(Agent::kIfElse, cmp(Lin{0, {var(p)}}, CmpOp::kGe, constant(0.5)),
                         tell(Agent::kAssign, q, constant(eighths(-8, 8))));
      qd.kids.push_back(tell(Agent::kAssign, q, constant(eighths(9, 24))));
      c.body.push_back(wrap(Agent::kAlways, pd));
      c.body.push_back(wrap(Agent::kAlways, qd));
    }
    if (bool_ >= 0) {
      Agent t;
      t.kind = Agent::kBoolTell;
      t.var = bool_;
      t.cond = cmp(Lin{0, {var(states_[0])}}, CmpOp::kGt, threshold(-8, 16));
      c.body.push_back(wrap(Agent::kAlways, t));
      Cond fb;
      fb.kind = coin(75) ? Cond::kBool : Cond::kNotBool;
      fb.var = bool_;
      guard_var_ = states_[0];
      c.body.push_back(guarded(coin() ? Agent::kWhen : Agent::kEvery, fb, body(false)));
    }
    std::vector<int> kinds;
    if (has(kWhen)) kinds.push_back(0);
    if (has(kEvery)) kinds.push_back(1);
    if (has(kWait)) kinds.push_back(2);
    if (has(kAbortWait)) kinds.push_back(3);
    if (has(kWatching) && has(kEvery)) kinds.push_back(4);
    if (kinds.empty()) return c;
    int ne = pick(1, 4);
    for (int e = 0; e < ne; ++e) {
      switch (kinds[static_cast<size_t>(pick(0, static_cast<int>(kinds.size()) - 1))]) {
        case 0: {
          Cond g = guard();
          c.body.push_back(guarded(Agent::kWhen, g, body(false)));
        } break;
        case 1: {
          Cond g = guard();
          c.body.push_back(guarded(Agent::kEvery, g, body(true)));
        } break;
        case 2: {
          guard_var_ = -1;
          Agent w = wrap(Agent::kWait, body(false, false));
          w.delay = event_time(1, 30);
          if (has(kWhen) && coin(25)) {
            // A wait started by a watcher: its time counts from the firing.
            Agent outer = guarded(Agent::kWhen, guard(), w);
            w.delay = eighths(1, 12);
            outer.kids[0].delay = w.delay;
            c.body.push_back(outer);
          } else {
            c.body.push_back(w);
          }
          break;
        }
        case 3: {
          guard_var_ = -1;
          Agent w = wrap(Agent::kWait, body(false, false));
          w.delay = event_time(1, 30);
          c.body.push_back(guarded(Agent::kWatching, guard(), w));
          break;
        }
        case 4: {
          Cond outer = guard();
          Cond inner = guard();
          Agent ev = guarded(Agent::kEvery, inner, body(true));
          c.body.push_back(guarded(Agent::kWatching, outer, ev));
          break;
        }
      }
    }
    return c;
  }

  std::mt19937_64 rng_;
  uint32_t f_;
  bool clash_ = false;
  std::vector<int> states_;
  std::vector<std::pair<int, Lin>> thresholds_;  // guards on states: var, threshold
  int mode_ = -1, counter_ = -1, bool_ = -1, alg_ = -1, dbool_ = -1;
  int print_id_ = 0;
  int guard_var_ = -1;
  std::map<int, double> rate0_, init_;  // constant-rate states: rate, initial value
};

}  // namespace

Model generate(uint64_t seed, uint32_t f) { return Gen(seed, f).model(); }

}  // namespace hcc::oracle
